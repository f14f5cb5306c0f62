//! The simulator: q̇ = (u_m, G_p u_p, u_φ) integrated with RK4 at a fixed step, the control
//! held constant over each step (zero-order hold), every step logged.
//!
//! Rows go to a [`Sink`] as they are made, so a run needs the same memory whatever its
//! duration: `nmm run` streams them to `log.csv`; [`Log`] keeps them in memory (tests).

use nmm_runtime::closed_loop::{Applied, ClosedLoop, Law};
use nmm_runtime::nalgebra::{convert, DefaultAllocator, Dim, OVector, RealField, U1};
use nmm_runtime::{
    Circle, Desired, Dynamic, Fixed, Gradient, Kinematics, Limits, Line, Measure, ModelStorage, PoseLine,
    Pseudoinverse, Regularization, Shape, StepSize, Trajectory, Waypoints,
};

use crate::registry::{WheelInfo, WheelInputs, WheelOutputs};
use crate::scenario::{ControlSpec, FilterSpec, LawSpec, LimitsSpec, Scenario, TrajectorySpec};

/// What computes every motor's command, in f64, at (q, u_p) and the other inputs.
pub type WheelCommandsFn<'a> = &'a dyn Fn(&[f64], &[f64], &WheelInputs) -> Result<WheelOutputs, String>;

/// A model's wheel commands for the log: its wheels, and what computes their commands (in
/// f64) at (q, u_p) and the other inputs.
pub struct Wheels<'a> {
    /// The base's wheels and castors.
    pub info: WheelInfo,
    /// Every motor's command.
    pub commands: WheelCommandsFn<'a>,
}

impl Wheels<'_> {
    /// The log's wheel columns: `<wheel>_angle`, `<wheel>_steering_rate`, `<wheel>_speed`,
    /// `<wheel>_rate` (where the radii are known) per wheel, then per castor its angle,
    /// `<castor>_swivel_rate` and `<castor>_speed`.
    pub fn columns(&self) -> Vec<String> {
        let mut out = Vec::new();
        for w in &self.info.wheels {
            out.extend([format!("{w}_angle"), format!("{w}_steering_rate"), format!("{w}_speed")]);
            if self.info.has_rates {
                out.push(format!("{w}_rate"));
            }
        }
        for (c, a) in self.info.castors.iter().zip(&self.info.castor_angles) {
            out.extend([a.clone(), format!("{c}_swivel_rate"), format!("{c}_speed")]);
        }
        out
    }

    /// Appends the commands at one step to `row`, in the order of [`Wheels::columns`]; NaN
    /// where they cannot be computed. Returns the castors' swivel rates.
    fn log(&self, row: &mut Vec<f64>, q: &[f64], u_p: &[f64], inputs: &WheelInputs) -> Vec<f64> {
        let n = self.columns().len();
        let Ok(c) = (self.commands)(q, u_p, inputs) else {
            row.extend(std::iter::repeat_n(f64::NAN, n));
            return vec![f64::NAN; self.info.castors.len()];
        };
        for i in 0..self.info.wheels.len() {
            row.extend([c.angles[i], c.steering_rates[i], c.speeds[i]]);
            if self.info.has_rates {
                row.push(c.rates.as_ref().map_or(f64::NAN, |r| r[i]));
            }
        }
        for k in 0..self.info.castors.len() {
            row.extend([inputs.psi[k], c.castor_rates[k], c.castor_speeds[k]]);
        }
        c.castor_rates
    }
}

/// Where a simulation's rows go.
pub trait Sink {
    /// Called once, before the first row, with the name of every column.
    fn columns(&mut self, columns: &[String]) -> Result<(), String>;
    /// One logged step; its entries are in the order of the columns.
    fn row(&mut self, row: &[f64]) -> Result<(), String>;
}

/// Every logged step in memory: `columns` names the entries of each row.
#[derive(Clone, Debug, Default)]
pub struct Log {
    /// Column names.
    pub columns: Vec<String>,
    /// One row per logged step.
    pub rows: Vec<Vec<f64>>,
}

impl Sink for Log {
    fn columns(&mut self, columns: &[String]) -> Result<(), String> {
        self.columns = columns.to_vec();
        Ok(())
    }
    fn row(&mut self, row: &[f64]) -> Result<(), String> {
        self.rows.push(row.to_vec());
        Ok(())
    }
}

impl Log {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

/// The first `n` numbers of `xs` as a vector of dimension `n` (NaN past the end).
fn vector<T: RealField + Copy, N: Dim>(xs: &[f64], n: N) -> OVector<T, N>
where
    DefaultAllocator: nmm_runtime::nalgebra::allocator::Allocator<N>,
{
    OVector::from_fn_generic(n, U1, |i, _| convert(xs.get(i).copied().unwrap_or(f64::NAN)))
}

fn f64_of<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

/// Runs `scenario` on `model` in the scalar type `T`, every row to `sink`; the names of q, u
/// and t head the columns. Dimensions were
/// checked when the scenario was loaded.
///
/// A step whose law fails (a non-finite input or command) applies zero velocities, as a robot
/// would be stopped; its row logs those zeros as the inputs, the true task and error at that
/// configuration, NaN for what the failed inversion did not produce, and 1 in `failed`.
///
/// The wheels' commands are logged last (see [`Wheels::columns`]), in f64; the castors' angles
/// start at 0 (aligned with the body axis) and are integrated beside q, and u̇_p (read by wheels
/// that follow the motion) is the backward difference of the commanded u_p.
#[allow(clippy::too_many_arguments)]
pub fn simulate<T, M, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
    model: &M,
    scenario: &Scenario,
    configuration: &[&str],
    inputs: &[&str],
    task: &[&str],
    wheels: &Wheels<'_>,
    sink: &mut dyn Sink,
) -> Result<(), String>
where
    T: RealField + Copy,
    M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
    DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
{
    let dt: T = convert(scenario.step);
    let shape = model.shape();
    let nt = shape.nt;
    let law = law_of::<T, _, _, _, _, _, _>(&scenario.law, &scenario.filter, &shape);
    let trajectory: Box<dyn Trajectory<T, NT>> = match &scenario.trajectory {
        TrajectorySpec::Line { start, end, accel_time, coast_time } => {
            let line = Line {
                start: vector(start, nt),
                end: vector(end, nt),
                accel_time: convert(*accel_time),
                coast_time: convert(*coast_time),
            };
            match model.rotation() {
                // The same profile over (Δp, ψ), ψ = log(R_1 R_0ᵀ): slerp in the rotation rows.
                Some(k) => Box::new(PoseLine::new(line.start, line.end, k, line.accel_time, line.coast_time)),
                None => Box::new(line),
            }
        }
        TrajectorySpec::Waypoints { times, points, rest } => {
            let times: Vec<T> = times.iter().map(|&t| convert(t)).collect();
            let points: Vec<OVector<T, NT>> = points.iter().map(|p| vector(p, nt)).collect();
            let w = Waypoints::new(&times, &points, *rest, model.rotation())
                .map_err(|e| format!("{}: trajectory: {e}", scenario.name))?;
            Box::new(w)
        }
        TrajectorySpec::Circle { center, radius, rate, phase } => Box::new(Circle {
            center: vector(center, nt),
            radius: convert(*radius),
            rate: convert(*rate),
            phase: convert(*phase),
        }),
        TrajectorySpec::Fixed { point } => Box::new(Fixed { point: vector(point, nt) }),
    };
    let limits = limits_of::<T, _, NQ, NT, NM, NP, NPHI, MP>(model, &scenario.limits, configuration, inputs);
    let dynamic = matches!(law, Law::Dynamic(_));
    let mut robot = ClosedLoop::with_limits(law, limits, scenario.limits.mode, dt, vector(&scenario.initial, shape.nq));
    robot.initialize(model, &trajectory.at(T::zero()).t_dot).map_err(|e| format!("initialisation failed: {e:?}"))?;

    let mut columns = vec!["t".to_string()];
    columns.extend(configuration.iter().map(|s| s.to_string()));
    columns.extend(inputs.iter().map(|s| s.to_string()));
    columns.extend(task.iter().map(|s| format!("{s}_d")));
    columns.extend(task.iter().map(|s| s.to_string()));
    columns.extend(task.iter().map(|s| format!("e_{s}")));
    columns
        .extend(["e_norm", "H", "sigma_min", "filtered", "failed", "saturated", "clamped", "scale"].map(String::from));
    if dynamic {
        columns.push("sqrt_det_aat".into());
    }
    let gradient = matches!(robot.law, Law::Gradient(_));
    if gradient {
        columns.push("alpha".into());
    }
    // A spatial pose task (either form) also logs ‖p_d − p‖ and the angle of R_d Rᵀ.
    let pose = crate::summary::PoseColumns::find(&columns);
    if pose.is_some() {
        columns.extend(["e_position", "e_orientation"].map(String::from));
    }
    columns.extend(wheels.columns());
    sink.columns(&columns)?;
    let mut psi = vec![0.0; wheels.info.castors.len()];
    let mut last_u_p: Option<Vec<f64>> = None;
    let mut row = Vec::with_capacity(columns.len());

    let steps = (scenario.duration / scenario.step).round() as usize;
    for k in 0..=steps {
        let time: T = convert(k as f64 * scenario.step);
        let desired: Desired<T, NT> = trajectory.at(time);
        let Applied { command: cmd, failed, clamped } = robot.control(model, &desired);
        let q = &robot.q;
        let h = model.h(q);
        row.clear();
        row.push(f64_of(time));
        row.extend(q.iter().map(|&x| f64_of(x)));
        row.extend(cmd.u_m.iter().chain(cmd.u_p.iter()).chain(cmd.u_phi.iter()).map(|&x| f64_of(x)));
        row.extend(desired.t.iter().map(|&x| f64_of(x)));
        row.extend(cmd.task.iter().map(|&x| f64_of(x)));
        row.extend(cmd.error.iter().map(|&x| f64_of(x)));
        row.push(f64_of(cmd.error.norm()));
        row.push(f64_of(h));
        row.push(if failed { f64::NAN } else { f64_of(cmd.inversion.sigma_min()) });
        row.push(if cmd.inversion.filtered { 1.0 } else { 0.0 });
        row.push(if failed { 1.0 } else { 0.0 });
        row.push(f64::from(cmd.saturation.count()));
        row.push(f64::from(clamped));
        row.push(if failed { f64::NAN } else { f64_of(cmd.saturation.scale) });
        if dynamic {
            row.push(if failed { f64::NAN } else { f64_of(cmd.inversion.sqrt_det()) });
        }
        if gradient {
            row.push(if failed { f64::NAN } else { f64_of(cmd.step_size) });
        }
        if let Some(pose) = &pose {
            let (position, orientation) = pose.errors(&row);
            row.extend([position, orientation]);
        }
        let swivel = if wheels.info.wheels.is_empty() && psi.is_empty() {
            Vec::new()
        } else {
            let qf: Vec<f64> = q.iter().map(|&x| f64_of(x)).collect();
            let u_p: Vec<f64> = cmd.u_p.iter().map(|&x| f64_of(x)).collect();
            let u_p_dot = match &last_u_p {
                Some(prev) => u_p.iter().zip(prev).map(|(a, b)| (a - b) / scenario.step).collect(),
                None => vec![0.0; u_p.len()],
            };
            let w = WheelInputs { u_phi: cmd.u_phi.iter().map(|&x| f64_of(x)).collect(), u_p_dot, psi: psi.clone() };
            let swivel = wheels.log(&mut row, &qf, &u_p, &w);
            last_u_p = Some(u_p);
            swivel
        };
        sink.row(&row)?;
        for (a, r) in psi.iter_mut().zip(&swivel) {
            *a += scenario.step * r;
        }
        if k == steps {
            break;
        }
        robot.advance(model, &Applied { command: cmd, failed, clamped });
    }
    Ok(())
}

/// The law a scenario names, in the scalar type `T`, at a model's sizes.
fn law_of<T: RealField + Copy, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
    law: &LawSpec,
    filter: &FilterSpec,
    shape: &Shape<NQ, NT, NM, NP, NPHI, MP>,
) -> Law<T, NT, NM, MP>
where
    DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
{
    let (nt, nm, mp) = (shape.nt, shape.nm, shape.mp);
    let regularization = match *filter {
        FilterSpec::Filtering { epsilon, lambda_max } => {
            Regularization::Filtering { epsilon: convert(epsilon), lambda_max: convert(lambda_max) }
        }
        FilterSpec::Damped { lambda } => Regularization::Damped { lambda: convert(lambda) },
    };
    match law {
        LawSpec::Pseudoinverse { gain } => Law::Pseudoinverse(Pseudoinverse { gain: vector(gain, nt), regularization }),
        LawSpec::Gradient { gain, alpha, line_search, bounded } => {
            let step = match line_search {
                None => StepSize::Constant(convert(*alpha)),
                Some(l) => StepSize::LineSearch {
                    max: convert(*alpha),
                    shrink: convert(l.shrink),
                    tries: l.tries,
                    horizon: convert(l.horizon),
                    sufficient: convert(l.sufficient),
                },
            };
            let measure = if *bounded { Measure::Bounded } else { Measure::Manipulability };
            Law::Gradient(Gradient { gain: vector(gain, nt), step, regularization, measure })
        }
        LawSpec::Dynamic { kp, kd, dm, dp } => Law::Dynamic(Dynamic {
            kp: vector(kp, nt),
            kd: vector(kd, nt),
            dm: vector(dm, nm),
            dp: vector(dp, mp),
            regularization,
            u_m: OVector::zeros_generic(nm, U1),
            u_p: OVector::zeros_generic(mp, U1),
        }),
    }
}

/// One step of a law stepped by hand, in f64.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The inputs to apply, u = (u_m, u_p, u_φ), as the actuators deliver them where the
    /// limits are the actuators'; zero after a failed step.
    pub u: Vec<f64>,
    /// The task t = f(q) at the given configuration.
    pub task: Vec<f64>,
    /// The task error (t_d − t; the rotation vector of R_d Rᵀ for a geometric pose).
    pub error: Vec<f64>,
    /// Whether the law's step failed (a non-finite input or command): the robot is stopped.
    pub failed: bool,
    /// The smallest singular value the inversion saw (NaN after a failed step).
    pub sigma_min: f64,
    /// Whether the singularity filter acted.
    pub filtered: bool,
    /// How many inputs the limited law saturated.
    pub saturated: u32,
    /// How many inputs the actuators clamped.
    pub clamped: u32,
    /// The task scale of the limited law (1 otherwise; NaN after a failed step).
    pub scale: f64,
}

/// A law stepped by hand at configurations the caller measures (a robot's encoders, or
/// another simulator): one [`Step`] per call, the law's state (law (10)'s integrated inputs)
/// kept between calls. Law (10) starts from the least-squares inputs for the first call's ṫ_d.
pub trait Stepper: Send {
    /// One control period of `dt` seconds at configuration `q`, towards the desired t_d, ṫ_d
    /// and ẗ_d; lengths were checked by the caller ([`check_step`]).
    fn step(&mut self, q: &[f64], t: &[f64], t_dot: &[f64], t_ddot: &[f64], dt: f64) -> Step;
}

/// Refuses a hand step's inputs of the wrong length or not finite, in one line.
pub fn check_step(d: crate::registry::Dims, q: &[f64], desired: [&[f64]; 3], dt: f64) -> Result<(), String> {
    if q.len() != d.nq {
        return Err(format!("`q` needs {} numbers, got {}", d.nq, q.len()));
    }
    for (what, v) in ["t", "t_dot", "t_ddot"].iter().zip(desired) {
        if v.len() != d.nt {
            return Err(format!("`{what}` needs {} numbers, got {}", d.nt, v.len()));
        }
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(format!("`dt` must be a positive number of seconds, got {dt}"));
    }
    Ok(())
}

/// A model under a law; `NP` only names the model's Kinematics.
struct Hand<M, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>
where
    DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
{
    model: M,
    #[allow(clippy::type_complexity)]
    robot: ClosedLoop<Law<f64, NT, NM, MP>, f64, NQ, NT, NM, MP, NPHI>,
    started: bool,
    pose: core::marker::PhantomData<NP>,
}

impl<M, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim> Stepper for Hand<M, NQ, NT, NM, NP, NPHI, MP>
where
    M: Kinematics<f64, NQ, NT, NM, NP, NPHI, MP> + Send,
    DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    ClosedLoop<Law<f64, NT, NM, MP>, f64, NQ, NT, NM, MP, NPHI>: Send,
{
    fn step(&mut self, q: &[f64], t: &[f64], t_dot: &[f64], t_ddot: &[f64], dt: f64) -> Step {
        let hand = self;
        let shape = hand.model.shape();
        hand.robot.q = vector(q, shape.nq);
        hand.robot.period = dt;
        let nt = shape.nt;
        let desired = Desired { t: vector(t, nt), t_dot: vector(t_dot, nt), t_ddot: vector(t_ddot, nt) };
        // A failed initialisation (non-finite ṫ_d) leaves law (10) at rest; its step then fails too.
        if !hand.started {
            hand.started = hand.robot.initialize(&hand.model, &desired.t_dot).is_ok();
        }
        let Applied { command: c, failed, clamped } = hand.robot.control(&hand.model, &desired);
        let nan_if_failed = |x: f64| if failed { f64::NAN } else { x };
        Step {
            u: c.u_m.iter().chain(c.u_p.iter()).chain(c.u_phi.iter()).copied().collect(),
            task: c.task.iter().copied().collect(),
            error: c.error.iter().copied().collect(),
            failed,
            sigma_min: nan_if_failed(c.inversion.sigma_min()),
            filtered: c.inversion.filtered,
            saturated: c.saturation.count(),
            clamped,
            scale: nan_if_failed(c.saturation.scale),
        }
    }
}

/// A [`Stepper`] running `spec`'s law on `model` (whose variables are named `configuration`
/// and `inputs`, for the limits' overrides).
pub fn stepper<M, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
    model: M,
    spec: &ControlSpec,
    configuration: &[&str],
    inputs: &[&str],
) -> Box<dyn Stepper>
where
    M: Kinematics<f64, NQ, NT, NM, NP, NPHI, MP> + Send + 'static,
    DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
    ClosedLoop<Law<f64, NT, NM, MP>, f64, NQ, NT, NM, MP, NPHI>: Send,
{
    let shape = model.shape();
    let law = law_of::<f64, _, _, _, _, _, _>(&spec.law, &spec.filter, &shape);
    let limits = limits_of::<f64, _, NQ, NT, NM, NP, NPHI, MP>(&model, &spec.limits, configuration, inputs);
    let robot = ClosedLoop::with_limits(law, limits, spec.limits.mode, 1e-3, OVector::zeros_generic(shape.nq, U1));
    Box::new(Hand::<M, NQ, NT, NM, NP, NPHI, MP> { model, robot, started: false, pose: core::marker::PhantomData })
}

/// The model's limits with the scenario's overrides applied (by variable name).
fn limits_of<T, M, NQ: Dim, NT: Dim, NM: Dim, NP: Dim, NPHI: Dim, MP: Dim>(
    model: &M,
    spec: &LimitsSpec,
    configuration: &[&str],
    inputs: &[&str],
) -> Limits<T, NM, MP, NPHI>
where
    T: RealField + Copy,
    M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
    DefaultAllocator: ModelStorage<NQ, NT, NM, NP, NPHI, MP>,
{
    let mut l = model.limits();
    let shape = model.shape();
    let (nm, np, mp) = (shape.nm.value(), shape.np.value(), shape.mp.value());
    for o in &spec.overrides {
        let c = |x: f64| convert::<f64, T>(x);
        if let Some(i) = configuration[..nm].iter().position(|n| *n == o.name) {
            if let Some((lo, hi)) = o.position {
                (l.arm_min[i], l.arm_max[i]) = (c(lo), c(hi));
            }
            o.velocity.inspect(|&v| l.arm_velocity[i] = c(v));
            o.acceleration.inspect(|&a| l.arm_acceleration[i] = c(a));
        } else if let Some(i) = configuration[nm + np..].iter().position(|n| *n == o.name) {
            if let Some((lo, hi)) = o.position {
                (l.steering_min[i], l.steering_max[i]) = (c(lo), c(hi));
            }
            o.velocity.inspect(|&v| l.steering_rate[i] = c(v));
        } else if let Some(i) = inputs[nm..nm + mp].iter().position(|n| *n == o.name) {
            o.velocity.inspect(|&v| l.drive_velocity[i] = c(v));
            o.acceleration.inspect(|&a| l.drive_acceleration[i] = c(a));
        }
    }
    l
}

/// One RK4 step of q̇ = (u_m, G_p(q) u_p, u_φ) with the command held (zero-order hold): the
/// closed loop's plant.
pub use nmm_runtime::closed_loop::rk4 as advance;

/// Runs a scenario on any model and keeps every row in memory.
pub fn run(model: &dyn crate::registry::Model, s: &Scenario, scalar: crate::registry::Scalar) -> Result<Log, String> {
    let mut log = Log::default();
    model.simulate(s, scalar, &mut log)?;
    Ok(log)
}
