//! car_2r under law (10)+(11) in f32 at 1 kHz: SysTick sets the period, each tick runs one
//! control step and integrates the robot model in place of reading encoders and driving motors.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m::peripheral::{syst::SystClkSource, Peripherals};
use cortex_m_rt::entry;
use nmm::models::car_2r;
use nmm::runtime::nalgebra::SVector;
use nmm::runtime::{Command, ControlError, Desired, Dynamic, Kinematics, Line, Regularization, Trajectory};

/// Core clock (Hz) and control period: 1 kHz on a 168 MHz part.
const CLOCK_HZ: u32 = 168_000_000;
const DT: f32 = 1e-3;

type Step = Result<Command<f32, 2, 2, 1, 1>, ControlError>;

/// One control step: the function whose size and stack the README reports.
#[inline(never)]
#[no_mangle]
pub fn control_step(
    law: &mut Dynamic<f32, 2, 2, 1>,
    robot: &car_2r::Model<f32>,
    q: &SVector<f32, 6>,
    desired: &Desired<f32, 2>,
) -> Step {
    law.step(robot, q, desired, DT)
}

#[entry]
fn main() -> ! {
    let Some(mut p) = Peripherals::take() else { halt() };
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(CLOCK_HZ / 1000 - 1);
    p.SYST.clear_current();
    p.SYST.enable_counter();

    let robot = car_2r::Model::<f32>::default();
    let line =
        Line { start: SVector::from([1.0, -1.0]), end: SVector::from([-2.0, 4.2]), accel_time: 11.0, coast_time: 4.0 };
    let mut law = Dynamic {
        kp: SVector::repeat(1.0),
        kd: SVector::repeat(2.0),
        dm: SVector::repeat(1.0),
        dp: SVector::repeat(1.0),
        regularization: Regularization::Filtering { epsilon: 0.2, lambda_max: 0.2 },
        u_m: SVector::zeros(),
        u_p: SVector::zeros(),
    };
    let mut q = SVector::<f32, 6>::zeros();
    if law.initialize(&robot, &q, &line.at(0.0).t_dot).is_err() {
        halt();
    }
    let mut k: u32 = 0;
    loop {
        while !p.SYST.has_wrapped() {}
        let cmd = match control_step(&mut law, &robot, &q, &line.at(k as f32 * DT)) {
            Ok(cmd) => cmd,
            // A failed step commands zero velocities, as the law's documentation asks.
            Err(_) => Command::stop(),
        };
        q += robot.configuration_rate(&q, &cmd.u_m, &cmd.u_p, &cmd.u_phi) * DT;
        k = k.wrapping_add(1);
    }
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
