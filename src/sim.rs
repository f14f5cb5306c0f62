//! The simulator: q̇ = (u_m, G_p u_p, u_φ) integrated with RK4 at a fixed step, the control
//! held constant over each step (zero-order hold), every step logged.
//!
//! Rows go to a [`Sink`] as they are made, so a run needs the same memory whatever its
//! duration: `nmm run` streams them to `log.csv`; [`Log`] keeps them in memory (tests).

use nmm_runtime::nalgebra::{convert, RealField, SVector};
use nmm_runtime::{
    Circle, Command, Desired, Dynamic, Fixed, Gradient, Inputs, Kinematics, Limits, Line, Measure, Pseudoinverse,
    Regularization, StepSize, Trajectory,
};

use crate::scenario::{LawSpec, LimitMode, LimitsSpec, Scenario, TrajectorySpec};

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

fn vector<T: RealField + Copy, const N: usize>(xs: &[f64]) -> SVector<T, N> {
    SVector::from_fn(|i, _| convert(xs[i]))
}

fn f64_of<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

enum Law<T: RealField + Copy, const NT: usize, const NM: usize, const MP: usize> {
    Pseudoinverse(Pseudoinverse<T, NT>),
    Gradient(Gradient<T, NT>),
    Dynamic(Dynamic<T, NT, NM, MP>),
}

/// Runs `scenario` on `model` in the scalar type `T`, every row to `sink`; the names of q, u
/// and t head the columns. Dimensions were
/// checked when the scenario was loaded.
///
/// A step whose law fails (a non-finite input or command) applies zero velocities, as a robot
/// would be stopped; its row logs those zeros as the inputs, the true task and error at that
/// configuration, NaN for what the failed inversion did not produce, and 1 in `failed`.
pub fn simulate<
    T,
    M,
    const NQ: usize,
    const NT: usize,
    const NM: usize,
    const NP: usize,
    const NPHI: usize,
    const MP: usize,
>(
    model: &M,
    scenario: &Scenario,
    configuration: &[&str],
    inputs: &[&str],
    task: &[&str],
    sink: &mut dyn Sink,
) -> Result<(), String>
where
    T: RealField + Copy,
    M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
{
    let regularization = match scenario.filter {
        crate::scenario::FilterSpec::Filtering { epsilon, lambda_max } => {
            Regularization::Filtering { epsilon: convert(epsilon), lambda_max: convert(lambda_max) }
        }
        crate::scenario::FilterSpec::Damped { lambda } => Regularization::Damped { lambda: convert(lambda) },
    };
    let dt: T = convert(scenario.step);
    let mut law: Law<T, NT, NM, MP> = match &scenario.law {
        LawSpec::Pseudoinverse { gain } => Law::Pseudoinverse(Pseudoinverse { gain: vector(gain), regularization }),
        LawSpec::Gradient { gain, alpha, line_search, bounded } => {
            let step = match line_search {
                None => StepSize::Constant(convert(*alpha)),
                Some((shrink, tries)) => {
                    StepSize::LineSearch { max: convert(*alpha), shrink: convert(*shrink), tries: *tries, dt }
                }
            };
            let measure = if *bounded { Measure::Bounded } else { Measure::Manipulability };
            Law::Gradient(Gradient { gain: vector(gain), step, regularization, measure })
        }
        LawSpec::Dynamic { kp, kd, dm, dp } => Law::Dynamic(Dynamic {
            kp: vector(kp),
            kd: vector(kd),
            dm: vector(dm),
            dp: vector(dp),
            regularization,
            u_m: SVector::zeros(),
            u_p: SVector::zeros(),
        }),
    };
    let trajectory: Box<dyn Trajectory<T, NT>> = match &scenario.trajectory {
        TrajectorySpec::Line { start, end, accel_time, coast_time } => Box::new(Line {
            start: vector(start),
            end: vector(end),
            accel_time: convert(*accel_time),
            coast_time: convert(*coast_time),
        }),
        TrajectorySpec::Circle { center, radius, rate, phase } => Box::new(Circle {
            center: vector(center),
            radius: convert(*radius),
            rate: convert(*rate),
            phase: convert(*phase),
        }),
        TrajectorySpec::Fixed { point } => Box::new(Fixed { point: vector(point) }),
    };
    let limits = limits_of::<T, _, NQ, NT, NM, NP, NPHI, MP>(model, &scenario.limits, configuration, inputs);
    let mode = scenario.limits.mode;
    let mut q: SVector<T, NQ> = vector(&scenario.initial);
    if let Law::Dynamic(d) = &mut law {
        d.initialize(model, &q, &trajectory.at(T::zero()).t_dot)
            .map_err(|e| format!("initialisation failed: {e:?}"))?;
    }

    let mut columns = vec!["t".to_string()];
    columns.extend(configuration.iter().map(|s| s.to_string()));
    columns.extend(inputs.iter().map(|s| s.to_string()));
    columns.extend(task.iter().map(|s| format!("{s}_d")));
    columns.extend(task.iter().map(|s| s.to_string()));
    columns.extend(task.iter().map(|s| format!("e_{s}")));
    columns
        .extend(["e_norm", "H", "sigma_min", "filtered", "failed", "saturated", "clamped", "scale"].map(String::from));
    let dynamic = matches!(law, Law::Dynamic(_));
    if dynamic {
        columns.push("sqrt_det_aat".into());
    }
    sink.columns(&columns)?;
    let mut row = Vec::with_capacity(columns.len());

    let steps = (scenario.duration / scenario.step).round() as usize;
    for k in 0..=steps {
        let time: T = convert(k as f64 * scenario.step);
        let desired: Desired<T, NT> = trajectory.at(time);
        let result = match (&mut law, mode) {
            (Law::Pseudoinverse(l), LimitMode::Law) => l.step_limited(model, &q, &desired, &limits, dt),
            (Law::Gradient(l), LimitMode::Law) => l.step_limited(model, &q, &desired, &limits, dt),
            (Law::Dynamic(l), LimitMode::Law) => l.step_limited(model, &q, &desired, dt, &limits),
            (Law::Pseudoinverse(l), _) => l.step(model, &q, &desired),
            (Law::Gradient(l), _) => l.step(model, &q, &desired),
            (Law::Dynamic(l), _) => l.step(model, &q, &desired, dt),
        };
        let failed = result.is_err();
        let cmd: Command<T, NT, NM, MP, NPHI> = result.unwrap_or_else(|_| {
            let task = model.task(&q);
            Command { task, error: desired.t - task, ..Command::stop() }
        });
        // A limited robot delivers what its actuators can, whatever the law commanded.
        let mut cmd = cmd;
        let mut clamped = 0u32;
        if mode != LimitMode::None {
            let q_m = SVector::<T, NM>::from_fn(|i, _| q[i]);
            let phi = SVector::<T, NPHI>::from_fn(|i, _| q[NM + NP + i]);
            let asked = Inputs { m: cmd.u_m, p: cmd.u_p, phi: cmd.u_phi };
            let got = limits.actuate(&q_m, &phi, &asked, dt);
            clamped = (0..NM + MP + NPHI).filter(|&i| got.get(i) != asked.get(i)).count() as u32;
            (cmd.u_m, cmd.u_p, cmd.u_phi) = (got.m, got.p, got.phi);
        }
        let h = model.h(&q);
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
        sink.row(&row)?;
        if k == steps {
            break;
        }
        q = advance(model, &q, &cmd, dt);
    }
    Ok(())
}

/// The model's limits with the scenario's overrides applied (by variable name).
fn limits_of<
    T,
    M,
    const NQ: usize,
    const NT: usize,
    const NM: usize,
    const NP: usize,
    const NPHI: usize,
    const MP: usize,
>(
    model: &M,
    spec: &LimitsSpec,
    configuration: &[&str],
    inputs: &[&str],
) -> Limits<T, NM, MP, NPHI>
where
    T: RealField + Copy,
    M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
{
    let mut l = model.limits();
    for o in &spec.overrides {
        let c = |x: f64| convert::<f64, T>(x);
        if let Some(i) = configuration[..NM].iter().position(|n| *n == o.name) {
            if let Some((lo, hi)) = o.position {
                (l.arm_min[i], l.arm_max[i]) = (c(lo), c(hi));
            }
            o.velocity.inspect(|&v| l.arm_velocity[i] = c(v));
            o.acceleration.inspect(|&a| l.arm_acceleration[i] = c(a));
        } else if let Some(i) = configuration[NM + NP..].iter().position(|n| *n == o.name) {
            if let Some((lo, hi)) = o.position {
                (l.steering_min[i], l.steering_max[i]) = (c(lo), c(hi));
            }
            o.velocity.inspect(|&v| l.steering_rate[i] = c(v));
        } else if let Some(i) = inputs[NM..NM + MP].iter().position(|n| *n == o.name) {
            o.velocity.inspect(|&v| l.drive_velocity[i] = c(v));
            o.acceleration.inspect(|&a| l.drive_acceleration[i] = c(a));
        }
    }
    l
}

/// One RK4 step of q̇ = (u_m, G_p(q) u_p, u_φ) with the command held (zero-order hold).
pub fn advance<
    T,
    M,
    const NQ: usize,
    const NT: usize,
    const NM: usize,
    const NP: usize,
    const NPHI: usize,
    const MP: usize,
>(
    model: &M,
    q: &SVector<T, NQ>,
    c: &Command<T, NT, NM, MP, NPHI>,
    dt: T,
) -> SVector<T, NQ>
where
    T: RealField + Copy,
    M: Kinematics<T, NQ, NT, NM, NP, NPHI, MP>,
{
    let half: T = convert(0.5);
    let sixth: T = convert(1.0 / 6.0);
    let two: T = convert(2.0);
    let f = |q: &SVector<T, NQ>| model.configuration_rate(q, &c.u_m, &c.u_p, &c.u_phi);
    let k1 = f(q);
    let k2 = f(&(q + k1 * (dt * half)));
    let k3 = f(&(q + k2 * (dt * half)));
    let k4 = f(&(q + k3 * dt));
    q + (k1 + k2 * two + k3 * two + k4) * (dt * sixth)
}

/// Runs a scenario on any model and keeps every row in memory.
pub fn run(model: &dyn crate::registry::Model, s: &Scenario, scalar: crate::registry::Scalar) -> Result<Log, String> {
    let mut log = Log::default();
    model.simulate(s, scalar, &mut log)?;
    Ok(log)
}
