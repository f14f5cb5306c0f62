//! car_2r under law (10)+(11) in f32 at 1 kHz on an STM32F4-class Cortex-M4F: SysTick sets the
//! period, each tick runs one control step and integrates the robot model in place of
//! reading encoders and driving motors. The case and the loop are the library's, the ones the
//! emulated runs check against the PC (`./qemu.sh`).
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m::peripheral::{syst::SystClkSource, Peripherals};
use cortex_m_rt::entry;
use firmware::{Car2r, CarLoop};
use nmm::runtime::closed_loop::{Applied, LimitMode};
use nmm::runtime::nalgebra::{U1, U2};
use nmm::runtime::Desired;
use nmm::runtime::Dynamic;

/// Core clock (Hz): 1 kHz control on a 168 MHz part.
const CLOCK_HZ: u32 = 168_000_000;

/// One control step: the function whose size and stack the README reports.
#[inline(never)]
#[no_mangle]
pub fn control_step(
    robot: &mut CarLoop<Dynamic<f32, U2, U2, U1>, f32>,
    model: &Car2r<f32>,
    desired: &Desired<f32, U2>,
) -> Applied<f32, U2, U2, U1, U1> {
    // This image runs the paper's law unlimited: said here, next to the inlined step, so
    // that the limited laws' code is left out.
    robot.mode = LimitMode::None;
    robot.control(model, desired)
}

#[entry]
fn main() -> ! {
    let Some(mut p) = Peripherals::take() else { halt() };
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(CLOCK_HZ / 1000 - 1);
    p.SYST.clear_current();
    p.SYST.enable_counter();

    // The paper's case under law (10)+(11), unlimited.
    let (model, mut robot, line) = firmware::paper::<_, f32>(firmware::dynamic(), false);
    let ran = firmware::run(
        &model,
        &mut robot,
        &line,
        u32::MAX,
        |robot, model, desired| {
            while !p.SYST.has_wrapped() {}
            control_step(robot, model, desired)
        },
        |_, _| {},
    );
    // A failed step commands zero velocities (the loop does); only a failed start ends here.
    let _ = ran;
    halt()
}

/// Stops the core; the robot's drives are expected to stop on a missing command.
fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    halt()
}
