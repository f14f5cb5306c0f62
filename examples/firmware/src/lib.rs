//! What the firmware runs, shared by the chip and the PC: the cases (model, law, limits,
//! trajectory), the loop that steps them, and the layout of each step's record. The emulated
//! firmware (`src/bin/emulated.rs`) writes the records it made on the chip; `host/` runs
//! [`run`] on the same cases on the PC and compares the two, value by value.
#![no_std]
#![forbid(unsafe_code)]

use nmm::models::{ackermann_2r, car_2r, justin_7dof};
use nmm::runtime::closed_loop::{Applied, ClosedLoop, Controller, LimitMode};
use nmm::runtime::nalgebra::{convert, Const, RealField, SVector, U1, U2, U3, U7};
use nmm::runtime::{
    Desired, Dynamic, Gradient, Kinematics, Line, Measure, Pseudoinverse, Regularization, StepSize, Trajectory,
};

/// The control period (s): 1 kHz.
pub const PERIOD: f64 = 1e-3;
/// Control steps of a 30 s run at 1 kHz: t = 0, 1 ms, …, 30 s.
pub const STEPS: u32 = 30_001;

/// One of the paper's laws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaperLaw {
    /// Law (5), gain 0.5.
    Pseudoinverse,
    /// Law (8), gain 0.5, α = 1.
    Gradient,
    /// Law (10)+(11), K_p = 1, K_d = 2, D = I.
    Dynamic,
}

/// A run on the chip: which model, law and limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Case {
    /// Name of the case (and of its trace file).
    pub name: &'static str,
    /// The model: `car_2r` (f32, Cortex-M4F) or `justin_7dof` (f64, Cortex-M7).
    pub model: &'static str,
    /// The law.
    pub law: PaperLaw,
    /// Whether the law runs with the model file's limits (`step_limited`, SNS) or unlimited.
    pub limited: bool,
    /// Most instructions one control step may take on the chip (10 % over the measured worst).
    pub instruction_budget: u32,
    /// Most stack one control step may use on the chip, in bytes (10 % over the measured).
    pub stack_budget: u32,
}

/// The Cortex-M4F cases: the paper's case study (car_2r, its line, 30 s at 1 kHz, f32)
/// under each law, unlimited and within the model's limits, and a four-wheel Ackermann car
/// (ackermann_2r) on the same line under law (10) within its wheels' limits, whose control
/// step also computes every motor's command.
pub const M4F: [Case; 7] = [
    case("car_2r_law5", "car_2r", PaperLaw::Pseudoinverse, false, 1_540, 510),
    case("car_2r_law5_limited", "car_2r", PaperLaw::Pseudoinverse, true, 4_664, 3_740),
    case("car_2r_law8", "car_2r", PaperLaw::Gradient, false, 1_584, 915),
    case("car_2r_law8_limited", "car_2r", PaperLaw::Gradient, true, 3_256, 3_968),
    case("car_2r_law10", "car_2r", PaperLaw::Dynamic, false, 1_496, 589),
    case("car_2r_law10_limited", "car_2r", PaperLaw::Dynamic, true, 3_696, 3_784),
    case("ackermann_2r_law10_limited", "ackermann_2r", PaperLaw::Dynamic, true, 5_588, 3_758),
];

/// The Cortex-M7 case: justin_7dof (7 joints, two steered wheels, a spatial line), law (10)
/// within its limits, f64.
pub const M7: [Case; 1] = [case("justin_7dof_law10_limited", "justin_7dof", PaperLaw::Dynamic, true, 28_380, 10_380)];

const fn case(
    name: &'static str,
    model: &'static str,
    law: PaperLaw,
    limited: bool,
    instruction_budget: u32,
    stack_budget: u32,
) -> Case {
    Case { name, model, law, limited, instruction_budget, stack_budget }
}

/// car_2r as its model file has it.
pub type Car2r<T> = car_2r::Model<T>;
/// The paper's car_2r under law `L`: q = (θ₁, θ₂, x, y, θ, φ).
pub type CarLoop<L, T> =
    ClosedLoop<L, T, Const<{ car_2r::NQ }>, Const<{ car_2r::NT }>, Const<{ car_2r::NM }>, U1, Const<{ car_2r::NPHI }>>;
/// ackermann_2r as its model file has it: q = (θ₁, θ₂, x, y, θ, φ), like car_2r's.
pub type Ackermann<T> = ackermann_2r::Model<T>;
/// justin_7dof as its model file has it.
pub type Justin<T> = justin_7dof::Model<T>;
/// justin_7dof under law `L`.
pub type JustinLoop<L, T> = ClosedLoop<
    L,
    T,
    Const<{ justin_7dof::NQ }>,
    Const<{ justin_7dof::NT }>,
    Const<{ justin_7dof::NM }>,
    U1,
    Const<{ justin_7dof::NPHI }>,
>;

fn filtering<T: RealField + Copy>() -> Regularization<T> {
    Regularization::Filtering { epsilon: convert(0.2), lambda_max: convert(0.2) }
}

/// Law (5) as the paper's case runs it: gain 0.5, filtering ε = λ_max = 0.2.
pub fn pseudoinverse<T: RealField + Copy, const NT: usize>() -> Pseudoinverse<T, Const<NT>> {
    Pseudoinverse { gain: SVector::repeat(convert(0.5)), regularization: filtering() }
}

/// Law (8) as the paper's case runs it: gain 0.5, α = 1, on H.
pub fn gradient<T: RealField + Copy, const NT: usize>() -> Gradient<T, Const<NT>> {
    Gradient {
        gain: SVector::repeat(convert(0.5)),
        step: StepSize::Constant(T::one()),
        regularization: filtering(),
        measure: Measure::Manipulability,
    }
}

/// Law (10)+(11) as the paper's case runs it: K_p = 1, K_d = 2, D = I.
pub fn dynamic<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize>(
) -> Dynamic<T, Const<NT>, Const<NM>, Const<MP>> {
    Dynamic {
        kp: SVector::repeat(T::one()),
        kd: SVector::repeat(convert(2.0)),
        dm: SVector::repeat(T::one()),
        dp: SVector::repeat(T::one()),
        regularization: filtering(),
        u_m: SVector::zeros(),
        u_p: SVector::zeros(),
    }
}

fn mode(limited: bool) -> LimitMode {
    if limited {
        LimitMode::Law
    } else {
        LimitMode::None
    }
}

/// The paper's case study: car_2r at q = 0 under `law` (within the model file's limits if
/// `limited`), and its line from (1, −1) to (−2, 4.2) (11 s accelerating, 4 s coasting,
/// 11 s braking).
pub fn paper<L: Controller<T, U2, U2, U1>, T: RealField + Copy>(
    law: L,
    limited: bool,
) -> (Car2r<T>, CarLoop<L, T>, Line<T, U2>) {
    let model = Car2r::<T>::default();
    let robot = ClosedLoop::new(law, mode(limited), &model, convert(PERIOD), SVector::zeros());
    (model, robot, paper_line())
}

/// The paper's line from (1, −1) to (−2, 4.2): 11 s accelerating, 4 s coasting, 11 s braking.
pub fn paper_line<T: RealField + Copy>() -> Line<T, U2> {
    Line {
        start: SVector::from([T::one(), -T::one()]),
        end: SVector::from([convert(-2.0), convert(4.2)]),
        accel_time: convert(11.0),
        coast_time: convert(4.0),
    }
}

/// ackermann_2r at q = 0 under `law` within its wheels' limits if `limited`, on the paper's
/// line.
pub fn ackermann<L: Controller<T, U2, U2, U1>, T: RealField + Copy>(
    law: L,
    limited: bool,
) -> (Ackermann<T>, CarLoop<L, T>, Line<T, U2>) {
    let model = Ackermann::<T>::default();
    let robot = ClosedLoop::new(law, mode(limited), &model, convert(PERIOD), SVector::zeros());
    (model, robot, paper_line())
}

/// justin_7dof from its scenario's start, arm bent, under `law`, and its spatial line (2.5 m
/// at 0.15 m/s, 0.03 m/s²).
pub fn justin<L: Controller<T, U3, U7, U1>, T: RealField + Copy>(
    law: L,
    limited: bool,
) -> (Justin<T>, JustinLoop<L, T>, Line<T, U3>) {
    let model = Justin::<T>::default();
    let mut q = SVector::zeros();
    (q[1], q[3], q[5]) = (convert(-0.6), convert(1.2), convert(-0.6));
    let robot = ClosedLoop::new(law, mode(limited), &model, convert(PERIOD), q);
    let line = Line::from_speed(
        SVector::from([convert(0.658344), T::zero(), convert(1.194009)]),
        SVector::from([convert(2.658344), convert(1.5), convert(0.894009)]),
        convert(0.15),
        convert(0.03),
    );
    (model, robot, line)
}

/// Runs `$body` with `$model`, `$robot` and `$line` bound to the car_2r case `$case` in the
/// scalar `$t`, its law a concrete type (so that an image holds only the laws it runs).
#[macro_export]
macro_rules! with_car_case {
    ($case:expr, $t:ty, |$model:ident, $robot:ident, $line:ident| $body:expr) => {
        match $case.law {
            $crate::PaperLaw::Pseudoinverse => {
                let ($model, mut $robot, $line) = $crate::paper::<_, $t>($crate::pseudoinverse(), $case.limited);
                $body
            }
            $crate::PaperLaw::Gradient => {
                let ($model, mut $robot, $line) = $crate::paper::<_, $t>($crate::gradient(), $case.limited);
                $body
            }
            $crate::PaperLaw::Dynamic => {
                let ($model, mut $robot, $line) = $crate::paper::<_, $t>($crate::dynamic(), $case.limited);
                $body
            }
        }
    };
}

/// Runs `steps` control steps of `robot` along `trajectory`: at each, the desired values at
/// k·period, `control` (which calls [`ClosedLoop::control`], and on the chip measures it),
/// `record` with the configuration the step saw and what it applied, then the robot moves
/// over one period (not after the last step). Returns the number of failed steps, or `None`
/// if law (10) could not be initialised.
pub fn run<
    L,
    T,
    M,
    Tr,
    const NQ: usize,
    const NT: usize,
    const NM: usize,
    const NP: usize,
    const MP: usize,
    const NPHI: usize,
>(
    model: &M,
    robot: &mut ClosedLoop<L, T, Const<NQ>, Const<NT>, Const<NM>, Const<MP>, Const<NPHI>>,
    trajectory: &Tr,
    steps: u32,
    mut control: impl FnMut(
        &mut ClosedLoop<L, T, Const<NQ>, Const<NT>, Const<NM>, Const<MP>, Const<NPHI>>,
        &M,
        &Desired<T, Const<NT>>,
    ) -> Applied<T, Const<NT>, Const<NM>, Const<MP>, Const<NPHI>>,
    mut record: impl FnMut(&SVector<T, NQ>, &Applied<T, Const<NT>, Const<NM>, Const<MP>, Const<NPHI>>),
) -> Option<u32>
where
    L: Controller<T, Const<NT>, Const<NM>, Const<MP>>,
    T: RealField + Copy,
    M: Kinematics<T, Const<NQ>, Const<NT>, Const<NM>, Const<NP>, Const<NPHI>, Const<MP>>,
    Tr: Trajectory<T, Const<NT>>,
{
    let period = robot.period;
    robot.initialize(model, &trajectory.at(T::zero()).t_dot).ok()?;
    let mut failed = 0;
    for k in 0..steps {
        let desired = trajectory.at(convert::<f64, T>(f64::from(k)) * period);
        let applied = control(robot, model, &desired);
        failed += u32::from(applied.failed);
        record(&robot.q, &applied);
        if k + 1 < steps {
            robot.advance(model, &applied);
        }
    }
    Some(failed)
}

/// What one step's record holds, in order: the configuration q, the applied inputs
/// (u_m, u_p, u_φ), the task error e, 1 if the step failed (else 0), then every motor's
/// command ([`Motors`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Configuration q before the step.
    Configuration,
    /// Inputs applied.
    Input,
    /// Task error e = t_d − t.
    Error,
    /// Whether the step failed.
    Failed,
    /// A motor's command: each wheel's angle, rim speed, rotation rate (where the model
    /// gives the radii) and steering rate, in the model's `WHEELS` order.
    Motor,
}

/// Every motor's command of a model at a step (the generated `wheel_commands` at the
/// configuration the step saw and the inputs it applied), for the step's record.
pub trait Motors<T: RealField + Copy, const NQ: usize, const NT: usize, const NM: usize, const NPHI: usize> {
    /// Calls `put` with each wheel's angle, rim speed, rotation rate (if known) and steering
    /// rate, wheel by wheel.
    fn motors(
        &self,
        q: &SVector<T, NQ>,
        applied: &Applied<T, Const<NT>, Const<NM>, U1, Const<NPHI>>,
        put: &mut dyn FnMut(Quantity, T),
    );
}

macro_rules! motors {
    ($m:ident) => {
        impl<T: RealField + Copy> Motors<T, { $m::NQ }, { $m::NT }, { $m::NM }, { $m::NPHI }> for $m::Model<T> {
            fn motors(
                &self,
                q: &SVector<T, { $m::NQ }>,
                applied: &Applied<T, Const<{ $m::NT }>, Const<{ $m::NM }>, U1, Const<{ $m::NPHI }>>,
                put: &mut dyn FnMut(Quantity, T),
            ) {
                let c = &applied.command;
                // Law (10)'s u̇_p is not part of the record; no wheel of these bases reads it.
                let w = $m::wheel_commands(q, &c.u_p, &c.u_phi, &SVector::zeros(), &SVector::zeros(), &self.params);
                for i in 0..$m::NWHEELS {
                    put(Quantity::Motor, w.angles[i]);
                    put(Quantity::Motor, w.speeds[i]);
                    if let Some(r) = &w.rates {
                        put(Quantity::Motor, r[i]);
                    }
                    put(Quantity::Motor, w.steering_rates[i]);
                }
            }
        }
    };
}
motors!(car_2r);
motors!(justin_7dof);
motors!(ackermann_2r);

/// Calls `put` with every value of a step's record, in the record's order.
pub fn record<
    T: RealField + Copy,
    M: Motors<T, NQ, NT, NM, NPHI>,
    const NQ: usize,
    const NT: usize,
    const NM: usize,
    const NPHI: usize,
>(
    model: &M,
    q: &SVector<T, NQ>,
    applied: &Applied<T, Const<NT>, Const<NM>, U1, Const<NPHI>>,
    mut put: impl FnMut(Quantity, T),
) {
    for_each_value(q, applied, &mut put);
    model.motors(q, applied, &mut put);
}

/// Calls `put` with the record's values before the motors' commands, in order.
pub fn for_each_value<
    T: RealField + Copy,
    const NQ: usize,
    const NT: usize,
    const NM: usize,
    const MP: usize,
    const NPHI: usize,
>(
    q: &SVector<T, NQ>,
    applied: &Applied<T, Const<NT>, Const<NM>, Const<MP>, Const<NPHI>>,
    mut put: impl FnMut(Quantity, T),
) {
    let c = &applied.command;
    q.iter().for_each(|&x| put(Quantity::Configuration, x));
    c.u_m.iter().chain(c.u_p.iter()).chain(c.u_phi.iter()).for_each(|&x| put(Quantity::Input, x));
    c.error.iter().for_each(|&x| put(Quantity::Error, x));
    put(Quantity::Failed, if applied.failed { T::one() } else { T::zero() });
}

/// A scalar as the trace stores it: little-endian IEEE bits.
pub trait Wire: RealField + Copy {
    /// Bytes per value.
    const BYTES: usize;
    /// Writes the value's bits into `out[..BYTES]`.
    fn put(self, out: &mut [u8]);
}

impl Wire for f32 {
    const BYTES: usize = 4;
    fn put(self, out: &mut [u8]) {
        out[..4].copy_from_slice(&self.to_le_bytes());
    }
}

impl Wire for f64 {
    const BYTES: usize = 8;
    fn put(self, out: &mut [u8]) {
        out[..8].copy_from_slice(&self.to_le_bytes());
    }
}
