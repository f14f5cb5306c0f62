//! The firmware's cases run on an emulated chip (QEMU's mps2-an386, a Cortex-M4F, or with
//! feature `m7` mps2-an500, a Cortex-M7), measured on the chip and written out for the PC.
//!
//! For each case: every step's record goes over semihosting to `<case>.trace` in QEMU's
//! working folder; one line on standard output gives the steps, the failed steps, the
//! instructions per control step (QEMU's `-icount shift=0` makes the virtual clock advance
//! 1 ns per instruction; SysTick counts the 25 MHz core clock, so one tick is 40
//! instructions) and the deepest stack a control step used (the stack below the call painted
//! before each step and the lowest overwritten word found after it). A case over its budget,
//! a failed step, a panic or a fault ends the run with a located line and exit status 1.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::panic::PanicInfo;

use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hio, nr, syscall};
use firmware::{Case, Wire};
use nmm::runtime::closed_loop::{Applied, ClosedLoop, Controller, LimitMode};
use nmm::runtime::nalgebra::{Const, RealField, U1};
use nmm::runtime::{Desired, Kinematics, Trajectory};

/// Instructions per SysTick tick: 40 ns per tick at 25 MHz, 1 ns per instruction.
const INSTRUCTIONS_PER_TICK: u32 = 40;
/// Bytes of stack painted below a control step's caller beyond its budget: a step that
/// reaches the window's last word is over budget, and is reported so.
const WINDOW_MARGIN: usize = 256;
const PAINT: u32 = 0x5AFE_C0DE;

/// One control step of each case, named so that `size.py` can find it: the law's type and
/// the limit mode fixed, so that each holds only its own code.
macro_rules! control_step {
    ($name:ident, $model:ty, $law:ty, $t:ty, $nq:expr, $nt:expr, $nm:expr, $nphi:expr, $mode:expr) => {
        #[inline(never)]
        #[no_mangle]
        fn $name(
            robot: &mut ClosedLoop<$law, $t, Const<$nq>, Const<$nt>, Const<$nm>, U1, Const<$nphi>>,
            model: &$model,
            desired: &Desired<$t, Const<$nt>>,
        ) -> Applied<$t, Const<$nt>, Const<$nm>, U1, Const<$nphi>> {
            robot.mode = $mode;
            robot.control(model, desired)
        }
    };
}

#[cfg(not(feature = "m7"))]
mod steps {
    use super::*;
    use firmware::{Ackermann, Car2r};
    use nmm::models::ackermann_2r;
    use nmm::runtime::nalgebra::SVector;
    use nmm::runtime::{Dynamic, Gradient, Pseudoinverse};
    type P = Pseudoinverse<f32, Const<2>>;
    type G = Gradient<f32, Const<2>>;
    type D = Dynamic<f32, Const<2>, Const<2>, U1>;
    control_step!(car_2r_law5, Car2r<f32>, P, f32, 6, 2, 2, 1, LimitMode::None);
    control_step!(car_2r_law5_limited, Car2r<f32>, P, f32, 6, 2, 2, 1, LimitMode::Law);
    control_step!(car_2r_law8, Car2r<f32>, G, f32, 6, 2, 2, 1, LimitMode::None);
    control_step!(car_2r_law8_limited, Car2r<f32>, G, f32, 6, 2, 2, 1, LimitMode::Law);
    control_step!(car_2r_law10, Car2r<f32>, D, f32, 6, 2, 2, 1, LimitMode::None);
    control_step!(car_2r_law10_limited, Car2r<f32>, D, f32, 6, 2, 2, 1, LimitMode::Law);

    /// The Ackermann car's control step and every motor's command from it: what a motor
    /// driver is sent each period.
    #[inline(never)]
    #[no_mangle]
    fn ackermann_2r_law10_limited(
        robot: &mut ClosedLoop<D, f32, Const<6>, Const<2>, Const<2>, U1, Const<1>>,
        model: &Ackermann<f32>,
        desired: &Desired<f32, Const<2>>,
    ) -> Applied<f32, Const<2>, Const<2>, U1, Const<1>> {
        robot.mode = LimitMode::Law;
        let applied = robot.control(model, desired);
        let c = &applied.command;
        let zeros = SVector::zeros();
        let motors = ackermann_2r::wheel_commands(&robot.q, &c.u_p, &c.u_phi, &zeros, &SVector::zeros(), &model.params);
        core::hint::black_box(motors);
        applied
    }

    /// Runs every Cortex-M4F case; false if one failed.
    pub fn all(clock: &Clock) -> bool {
        let mut ok = true;
        for case in &firmware::M4F {
            ok &= match (case.name, case.limited) {
                ("car_2r_law5", false) => paper(case, clock, firmware::pseudoinverse(), car_2r_law5),
                ("car_2r_law5_limited", true) => paper(case, clock, firmware::pseudoinverse(), car_2r_law5_limited),
                ("car_2r_law8", false) => paper(case, clock, firmware::gradient(), car_2r_law8),
                ("car_2r_law8_limited", true) => paper(case, clock, firmware::gradient(), car_2r_law8_limited),
                ("car_2r_law10", false) => paper(case, clock, firmware::dynamic(), car_2r_law10),
                ("car_2r_law10_limited", true) => paper(case, clock, firmware::dynamic(), car_2r_law10_limited),
                ("ackermann_2r_law10_limited", true) => {
                    let (model, mut robot, line) = firmware::ackermann::<D, f32>(firmware::dynamic(), true);
                    measure(case, clock, &model, &mut robot, &line, ackermann_2r_law10_limited)
                }
                _ => fail(case.name, "no control step for this case"),
            };
        }
        ok
    }

    fn paper<L: Controller<f32, Const<2>, Const<2>, U1>>(
        case: &Case,
        clock: &Clock,
        law: L,
        step: StepFn<L, f32, Car2r<f32>, 6, 2, 2, 1>,
    ) -> bool {
        let (model, mut robot, line) = firmware::paper::<L, f32>(law, case.limited);
        measure(case, clock, &model, &mut robot, &line, step)
    }
}

#[cfg(feature = "m7")]
mod steps {
    use super::*;
    use firmware::Justin;
    use nmm::runtime::Dynamic;
    type D = Dynamic<f64, Const<3>, Const<7>, U1>;
    control_step!(justin_7dof_law10_limited, Justin<f64>, D, f64, 12, 3, 7, 2, LimitMode::Law);

    /// Runs the Cortex-M7 case; false if it failed.
    pub fn all(clock: &Clock) -> bool {
        let case = &firmware::M7[0];
        let (model, mut robot, line) = firmware::justin::<D, f64>(firmware::dynamic(), case.limited);
        let step: StepFn<D, f64, Justin<f64>, 12, 3, 7, 2> = justin_7dof_law10_limited;
        measure(case, clock, &model, &mut robot, &line, step)
    }
}

/// A case's control step: the robot, the model and the desired values in, what was applied out.
type StepFn<L, T, M, const NQ: usize, const NT: usize, const NM: usize, const NPHI: usize> =
    fn(
        &mut ClosedLoop<L, T, Const<NQ>, Const<NT>, Const<NM>, U1, Const<NPHI>>,
        &M,
        &Desired<T, Const<NT>>,
    ) -> Applied<T, Const<NT>, Const<NM>, U1, Const<NPHI>>;

/// The SysTick counter, free-running over its 24 bits.
pub struct Clock;

impl Clock {
    fn now(&self) -> u32 {
        SYST::get_current()
    }
    /// Instructions from `start` to `end` (the counter counts down).
    fn instructions(&self, start: u32, end: u32) -> u32 {
        (start.wrapping_sub(end) & 0x00FF_FFFF) * INSTRUCTIONS_PER_TICK
    }
}

/// Runs `case` with `step` as its control step: measures each step, writes each record,
/// prints the case's line; false if a step failed or a budget was exceeded.
fn measure<L, T, M, Tr, const NQ: usize, const NT: usize, const NM: usize, const NP: usize, const NPHI: usize>(
    case: &Case,
    clock: &Clock,
    model: &M,
    robot: &mut ClosedLoop<L, T, Const<NQ>, Const<NT>, Const<NM>, U1, Const<NPHI>>,
    trajectory: &Tr,
    step: StepFn<L, T, M, NQ, NT, NM, NPHI>,
) -> bool
where
    L: Controller<T, Const<NT>, Const<NM>, U1>,
    T: RealField + Copy + Wire,
    M: Kinematics<T, Const<NQ>, Const<NT>, Const<NM>, Const<NP>, Const<NPHI>, U1>
        + firmware::Motors<T, NQ, NT, NM, NPHI>,
    Tr: Trajectory<T, Const<NT>>,
{
    let Some(mut trace) = Trace::create(case.name) else { return fail(case.name, "cannot open the trace file") };
    let (mut worst, mut total, mut deepest, mut overflow) = (0u32, 0u64, 0usize, false);
    let mut bottom = 0usize;
    let failed = firmware::run(
        model,
        robot,
        trajectory,
        firmware::STEPS,
        |robot, model, desired| {
            let sp = cortex_m::register::msp::read() as usize;
            if bottom == 0 {
                bottom = (sp - case.stack_budget as usize - WINDOW_MARGIN) & !3;
                paint(bottom, sp);
            }
            // What ran since the last step (the plant, the trace) may have used the window.
            paint(lowest_used(bottom, sp), sp);
            let start = clock.now();
            let applied = step(robot, model, desired);
            let end = clock.now();
            let low = lowest_used(bottom, sp);
            overflow |= low == bottom;
            deepest = deepest.max(sp - low);
            let n = clock.instructions(start, end);
            worst = worst.max(n);
            total += u64::from(n);
            applied
        },
        |q, applied| firmware::record(model, q, applied, |_, x| trace.put(x)),
    );
    let written = trace.close();
    let mean = total / u64::from(firmware::STEPS);
    let mut out = Out;
    let _ = writeln!(
        out,
        "case {} steps {} failed {} instructions_mean {} instructions_max {} stack_max {} trace {}",
        case.name,
        firmware::STEPS,
        failed.map_or(-1, i64::from),
        mean,
        worst,
        deepest,
        if written { "ok" } else { "failed" }
    );
    match failed {
        None => fail(case.name, "law (10) could not be initialised"),
        Some(n) if n > 0 => fail(case.name, "a control step failed"),
        _ if !written => fail(case.name, "the trace could not be written"),
        _ if overflow => fail(case.name, "a control step used the whole painted window (its budget and 256 bytes)"),
        _ if worst > case.instruction_budget => fail(case.name, "over its instruction budget"),
        _ if deepest > case.stack_budget as usize => fail(case.name, "over its stack budget"),
        _ => true,
    }
}

/// Fills [bottom, top) with the paint pattern.
#[inline(always)]
fn paint(bottom: usize, top: usize) {
    let mut p = bottom;
    while p < top {
        // SAFETY: [bottom, top) lies below the caller's stack pointer, inside RAM (a window of a
        // few KB in a 4 MB stack area), where no live data is: only frames of calls that
        // have returned.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// The lowest word of [bottom, top) that no longer holds the pattern (`top` if none).
#[inline(always)]
fn lowest_used(bottom: usize, top: usize) -> usize {
    let mut p = bottom;
    // SAFETY: reads of the painted window, as in `paint`.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    p
}

/// A file on the host, written in blocks through semihosting.
struct Trace {
    handle: usize,
    buffer: [u8; 4096],
    len: usize,
    ok: bool,
}

impl Trace {
    /// `<name>.trace` in QEMU's working folder, truncated.
    fn create(name: &str) -> Option<Trace> {
        let mut path = [0u8; 96];
        let n = name.len() + ".trace".len();
        if n >= path.len() {
            return None;
        }
        path[..name.len()].copy_from_slice(name.as_bytes());
        path[name.len()..n].copy_from_slice(b".trace");
        // SAFETY: SYS_OPEN reads `n` bytes of the NUL-terminated path we own.
        let handle = unsafe { syscall!(OPEN, path.as_ptr(), nr::open::W_TRUNC_BINARY, n) } as isize;
        (handle >= 0).then_some(Trace { handle: handle as usize, buffer: [0; 4096], len: 0, ok: true })
    }

    fn put<T: Wire>(&mut self, x: T) {
        if self.len + T::BYTES > self.buffer.len() {
            self.flush();
        }
        x.put(&mut self.buffer[self.len..]);
        self.len += T::BYTES;
    }

    fn flush(&mut self) {
        // SAFETY: SYS_WRITE reads `len` bytes of our buffer; it returns the bytes not written.
        let left = unsafe { syscall!(WRITE, self.handle, self.buffer.as_ptr(), self.len) };
        self.ok &= left == 0;
        self.len = 0;
    }

    /// Writes what is buffered and closes the file; whether every write succeeded.
    fn close(mut self) -> bool {
        self.flush();
        // SAFETY: SYS_CLOSE of the handle SYS_OPEN gave.
        let closed = unsafe { syscall!(CLOSE, self.handle) } == 0;
        self.ok & closed
    }
}

/// The host's standard output.
struct Out;

impl Write for Out {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        hio::hstdout().and_then(|mut h| h.write_all(s.as_bytes())).map_err(|_| core::fmt::Error)
    }
}

fn fail(case: &str, why: &str) -> bool {
    let _ = writeln!(Out, "FAILED {case}: {why}");
    false
}

#[entry]
fn main() -> ! {
    let Some(mut p) = cortex_m::Peripherals::take() else { exit(false) };
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(0x00FF_FFFF);
    p.SYST.clear_current();
    p.SYST.enable_counter();
    let clock = Clock;

    // The clock against a loop of known length: delay(n) runs n + 1 times `subs; bne`.
    let start = clock.now();
    cortex_m::asm::delay(999_999);
    let measured = clock.instructions(start, clock.now());
    let _ = writeln!(Out, "calibration: 2000000 instructions counted as {measured}");
    let calibrated = measured.abs_diff(2_000_000) <= 2 * INSTRUCTIONS_PER_TICK;
    if !calibrated {
        fail("calibration", "the instruction count is off: run QEMU with -icount shift=0");
    }
    let ok = steps::all(&clock);
    exit(ok && calibrated)
}

fn exit(ok: bool) -> ! {
    debug::exit(if ok { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    let _ = writeln!(Out, "FAILED panic: {info}");
    exit(false)
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    let _ = writeln!(Out, "FAILED hard fault at pc {:#010x} (lr {:#010x})", frame.pc(), frame.lr());
    exit(false)
}
