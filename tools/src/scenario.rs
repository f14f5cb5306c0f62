//! Scenario files (`scenarios/*.json`): model, law and gains, filter, trajectory, initial
//! configuration, duration and step. Errors name the file and the field.

use nmm_codegen::model::json::Cursor;
use nmm_codegen::Result;

use crate::registry::{find_in, Dims, Entry};

/// Law (8)'s line search (see `nmm_runtime::StepSize::LineSearch`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSearchSpec {
    /// Factor α shrinks by at each try, in (0, 1).
    pub shrink: f64,
    /// How many α are tried, 1 to 32.
    pub tries: u8,
    /// The horizon H is predicted over, s. Required: over one control period H is all but
    /// linear in α and the search would always keep the largest.
    pub horizon: f64,
    /// Armijo's constant, in (0, 1); 0.5 if not given.
    pub sufficient: f64,
}

/// A control law and its gains (diagonals of the gain matrices).
#[derive(Clone, Debug, PartialEq)]
pub enum LawSpec {
    /// Law (5) with gain F.
    Pseudoinverse {
        /// Diagonal of F.
        gain: Vec<f64>,
    },
    /// Law (8) with gain F and step size α, optionally a line search (shrink factor, tries).
    Gradient {
        /// Diagonal of F.
        gain: Vec<f64>,
        /// Step size α (the largest one with a line search).
        alpha: f64,
        /// The line search, if α is chosen each step.
        line_search: Option<LineSearchSpec>,
        /// Whether the null-space term ascends the bounded manipulability H̃ instead of H.
        bounded: bool,
    },
    /// Law (10)+(11) with F_P, F_D, D_m, D_p.
    Dynamic {
        /// Diagonal of F_P.
        kp: Vec<f64>,
        /// Diagonal of F_D.
        kd: Vec<f64>,
        /// Diagonal of D_m.
        dm: Vec<f64>,
        /// Diagonal of D_p.
        dp: Vec<f64>,
    },
}

impl LawSpec {
    /// The paper's equation number: `(5)`, `(8)` or `(10)`.
    pub fn name(&self) -> &'static str {
        match self {
            LawSpec::Pseudoinverse { .. } => "(5)",
            LawSpec::Gradient { .. } => "(8)",
            LawSpec::Dynamic { .. } => "(10)",
        }
    }
}

/// Regularisation of the pseudoinverses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterSpec {
    /// Numerical filtering (see `nmm_runtime::Regularization::Filtering`).
    Filtering {
        /// σ below which the filter damps.
        epsilon: f64,
        /// Damping at σ = 0.
        lambda_max: f64,
    },
    /// Damped least squares.
    Damped {
        /// The damping factor, positive.
        lambda: f64,
    },
}

/// The desired task trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum TrajectorySpec {
    /// A straight line with a trapezoidal speed profile.
    Line {
        /// Start point.
        start: Vec<f64>,
        /// End point.
        end: Vec<f64>,
        /// Acceleration (and deceleration) time, s.
        accel_time: f64,
        /// Coast time, s.
        coast_time: f64,
    },
    /// A circle in the first two coordinates at a constant rate.
    Circle {
        /// Centre.
        center: Vec<f64>,
        /// Radius.
        radius: f64,
        /// Angular rate, rad/s.
        rate: f64,
        /// Angle at t = 0, rad.
        phase: f64,
    },
    /// A fixed point (regulation).
    Fixed {
        /// The point.
        point: Vec<f64>,
    },
    /// Task points (poses) at given times, C² through them (`nmm_runtime::Waypoints`).
    Waypoints {
        /// Times, s, strictly increasing.
        times: Vec<f64>,
        /// The points, one per time (a geometric pose's rotation as its rotation vector).
        points: Vec<Vec<f64>>,
        /// Whether the trajectory starts and ends at rest (zero velocity and acceleration).
        rest: bool,
    },
}

/// Who respects the model's limits in a run (the closed loop's own setting).
pub use nmm_runtime::closed_loop::LimitMode;

/// One variable's limits given in a scenario, over the model's.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LimitOverride {
    /// An arm joint, steering angle or driving input.
    pub name: String,
    /// New range.
    pub position: Option<(f64, f64)>,
    /// New speed bound.
    pub velocity: Option<f64>,
    /// New acceleration bound.
    pub acceleration: Option<f64>,
}

/// The limits of a run.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LimitsSpec {
    /// Who respects them.
    pub mode: LimitMode,
    /// Changes to the model's limits, by variable.
    pub overrides: Vec<LimitOverride>,
}

/// What a scenario needs to know about its model.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInfo {
    /// Dimensions.
    pub dims: Dims,
    /// Names of q in order.
    pub configuration: Vec<String>,
    /// Names of u in order.
    pub inputs: Vec<String>,
    /// For a geometric pose task, the first of its three rotation rows.
    pub rotation: Option<usize>,
}

fn limits(c: Cursor<'_>, info: &ModelInfo) -> Result<LimitsSpec> {
    let mode = |m: Cursor<'_>| match m.str()? {
        "none" => Ok(LimitMode::None),
        "actuators" => Ok(LimitMode::Actuators),
        "law" => Ok(LimitMode::Law),
        other => Err(m.error(format!("unknown limits mode `{other}` (known: none, actuators, law)"))),
    };
    if c.value.is_string() {
        return Ok(LimitsSpec { mode: mode(c)?, overrides: Vec::new() });
    }
    c.only(&["mode", "overrides"])?;
    let d = info.dims;
    let arm = &info.configuration[..d.nm];
    let steering = &info.configuration[d.nm + d.np..];
    let drive = &info.inputs[d.nm..d.nm + d.mp];
    let overrides = c
        .optional("overrides", |o| {
            o.members(|name, v| {
                let allowed: &[&str] = if arm.iter().any(|n| n == name) {
                    &["position", "velocity", "acceleration"]
                } else if steering.iter().any(|n| n == name) {
                    &["position", "velocity"]
                } else if drive.iter().any(|n| n == name) {
                    &["velocity", "acceleration"]
                } else {
                    return Err(
                        v.error(format!("`{name}` is not an arm joint, steering angle or driving input of the model"))
                    );
                };
                v.only(allowed)?;
                let position = v.optional("position", |p| {
                    let pair = numbers(p, 2)?;
                    if pair[0] < pair[1] {
                        Ok((pair[0], pair[1]))
                    } else {
                        Err(p.error("the range is empty"))
                    }
                })?;
                Ok(LimitOverride {
                    name: name.to_string(),
                    position,
                    velocity: v.optional("velocity", positive)?,
                    acceleration: v.optional("acceleration", positive)?,
                })
            })
        })?
        .unwrap_or_default();
    Ok(LimitsSpec { mode: c.field("mode", mode)?, overrides })
}

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name of the run: a plain file name (the folder `nmm run` writes into).
    pub name: String,
    /// A built-in model's name, or the path of a model file as written in the scenario.
    pub model: String,
    /// Free text.
    pub description: String,
    /// The law and its gains.
    pub law: LawSpec,
    /// Regularisation of the pseudoinverse.
    pub filter: FilterSpec,
    /// The desired task trajectory.
    pub trajectory: TrajectorySpec,
    /// q(0).
    pub initial: Vec<f64>,
    /// Simulated time (s).
    pub duration: f64,
    /// Control and integration step (s).
    pub step: f64,
    /// Whether failed steps are expected (a test of failure handling): then they do not make
    /// `nmm run` exit non-zero.
    pub expect_failures: bool,
    /// Who respects the model's limits, and changes to them.
    pub limits: LimitsSpec,
}

/// Largest gain a scenario accepts: beyond it the commands of any law exceed every actuator
/// by orders of magnitude (1e300 made every step of law (10) fail).
pub const MAX_GAIN: f64 = 1e6;
/// Longest scenario name.
pub const MAX_NAME: usize = 100;

/// Whether `model` names a model file rather than a built-in model.
pub fn is_model_file(model: &str) -> bool {
    model.ends_with(".json") || model.contains('/') || model.contains(std::path::MAIN_SEPARATOR)
}

/// The line search's horizon, s: from a microsecond to a thousand seconds.
pub const MIN_HORIZON: f64 = 1e-6;
/// See [`MIN_HORIZON`].
pub const MAX_HORIZON: f64 = 1e3;
/// The largest angle a pose's `rpy` or `rotation_vector` may give, rad.
pub const MAX_ANGLE: f64 = 1e6;
/// The latest waypoint time, s (11.6 days).
pub const MAX_WAYPOINT_TIME: f64 = 1e6;
/// The shortest gap between waypoints, s (and at least 1e-6 of the later time).
pub const MIN_WAYPOINT_GAP: f64 = 1e-3;

/// A scenario name must be a plain file name: it becomes the folder a run writes into.
fn run_name(name: &str) -> std::result::Result<(), String> {
    let plain = !name.is_empty()
        && name.len() <= MAX_NAME
        && !name.starts_with('.')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if name == "index.html" {
        // `--out` holds the runs' index under that name: the run would be written, then the
        // index could not be.
        return Err("`index.html` names the index of the runs' folder: name the scenario otherwise".to_string());
    }
    if plain {
        Ok(())
    } else {
        Err(format!(
            "`{}` is not a plain name: 1–{MAX_NAME} letters, digits, `_`, `-` or `.`, not starting with `.` (it names the output folder)",
            name.chars().take(MAX_NAME).collect::<String>()
        ))
    }
}

fn positive(c: Cursor<'_>) -> Result<f64> {
    let v = c.number()?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(c.error(format!("must be positive, found {v}")))
    }
}

/// A number strictly between 0 and 1.
fn fraction(c: Cursor<'_>, what: &str) -> Result<f64> {
    let v = c.number()?;
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(c.error(format!("{what} must be between 0 and 1 (exclusive), found {v}")))
    }
}

fn nonnegative(c: Cursor<'_>) -> Result<f64> {
    let v = c.number()?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(c.error(format!("must not be negative, found {v}")))
    }
}

fn numbers(c: Cursor<'_>, n: usize) -> Result<Vec<f64>> {
    let v = c.each(|x| x.number())?;
    if v.len() == n {
        Ok(v)
    } else {
        Err(c.error(format!("expected {n} numbers, found {}", v.len())))
    }
}

/// A positive gain: one number for every entry, or one number per entry.
fn gain(c: Cursor<'_>, n: usize) -> Result<Vec<f64>> {
    let v = if c.value.is_number() { vec![c.number()?; n] } else { numbers(c, n)? };
    if !v.iter().all(|&g| g > 0.0) {
        Err(c.error("gains must be positive"))
    } else if !v.iter().all(|&g| g <= MAX_GAIN) {
        Err(c.error(format!("gains must be at most {MAX_GAIN:e}")))
    } else {
        Ok(v)
    }
}

/// Laws (5) and (8) invert J̄ (μ_m + μ_p columns), law (10) inverts A (μ_u columns): a task
/// with more coordinates cannot be tracked, only approximated in least squares.
fn task_fits(kind: &str, d: Dims) -> std::result::Result<(), String> {
    let (columns, what) = if kind == "dynamic" { (d.nu(), "μ_u") } else { (d.nm + d.mp, "μ_m + μ_p") };
    if d.nt > columns {
        return Err(format!(
            "law `{kind}` needs σ_t ≤ {what}, but the model has σ_t = {} task coordinates and {what} = {columns}",
            d.nt
        ));
    }
    Ok(())
}

fn law(c: Cursor<'_>, d: Dims) -> Result<LawSpec> {
    let kind = c.field("kind", |k| k.str().map(str::to_string))?;
    task_fits(&kind, d).map_err(|m| c.error(m))?;
    match kind.as_str() {
        "pseudoinverse" => {
            c.only(&["kind", "gain"])?;
            Ok(LawSpec::Pseudoinverse { gain: c.field("gain", |g| gain(g, d.nt))? })
        }
        "gradient" => {
            c.only(&["kind", "gain", "alpha", "line_search", "measure"])?;
            let line_search = c.optional("line_search", |l| {
                l.only(&["shrink", "tries", "horizon", "sufficient"])?;
                let shrink = l.field("shrink", |v| fraction(v, "shrink"))?;
                let horizon = l.field("horizon", |h| {
                    // Outside these the prediction is the step itself or meaningless: the run
                    // would be that of a constant α with no word said.
                    let v = positive(h)?;
                    if (MIN_HORIZON..=MAX_HORIZON).contains(&v) {
                        Ok(v)
                    } else {
                        Err(h.error(format!("must be between {MIN_HORIZON:e} s and {MAX_HORIZON:e} s, is {v:e}")))
                    }
                })?;
                let sufficient = l.optional("sufficient", |v| fraction(v, "sufficient"))?.unwrap_or(0.5);
                let tries = l.field("tries", |t| {
                    let n = t.number()?;
                    if (1.0..=32.0).contains(&n) && n.fract() == 0.0 {
                        Ok(n as u8)
                    } else {
                        Err(t.error("must be a whole number from 1 to 32"))
                    }
                })?;
                Ok(LineSearchSpec { shrink, tries, horizon, sufficient })
            })?;
            let bounded = c
                .optional("measure", |m| match m.str()? {
                    "manipulability" => Ok(false),
                    "bounded" => Ok(true),
                    other => Err(m.error(format!("unknown measure `{other}` (known: manipulability, bounded)"))),
                })?
                .unwrap_or(false);
            Ok(LawSpec::Gradient {
                gain: c.field("gain", |g| gain(g, d.nt))?,
                alpha: c.field("alpha", positive)?,
                line_search,
                bounded,
            })
        }
        "dynamic" => {
            c.only(&["kind", "kp", "kd", "dm", "dp"])?;
            Ok(LawSpec::Dynamic {
                kp: c.field("kp", |g| gain(g, d.nt))?,
                kd: c.field("kd", |g| gain(g, d.nt))?,
                dm: c.field("dm", |g| gain(g, d.nm))?,
                dp: c.field("dp", |g| gain(g, d.mp))?,
            })
        }
        other => {
            c.field(
                "kind",
                |k| Err(k.error(format!("unknown law `{other}` (known: pseudoinverse, gradient, dynamic)"))),
            )
        }
    }
}

fn filter(c: Cursor<'_>) -> Result<FilterSpec> {
    match c.field("kind", |k| k.str().map(str::to_string))?.as_str() {
        "filtering" => {
            c.only(&["kind", "epsilon", "lambda_max"])?;
            Ok(FilterSpec::Filtering {
                epsilon: c.field("epsilon", positive)?,
                lambda_max: c.field("lambda_max", positive)?,
            })
        }
        "damped" => {
            c.only(&["kind", "lambda"])?;
            // λ = 0 is no regularisation at all: the inputs blow up at the first singularity.
            Ok(FilterSpec::Damped { lambda: c.field("lambda", positive)? })
        }
        other => c.field("kind", |k| Err(k.error(format!("unknown filter `{other}` (known: filtering, damped)")))),
    }
}

/// A task point: `nt` numbers (for a geometric pose, the position and the rotation vector),
/// or for a geometric pose an object with `position` and one of `rpy` ([roll, pitch, yaw],
/// R = Rz(yaw) Ry(pitch) Rx(roll)), `quaternion` ([w, x, y, z], unit), `matrix` (3 rows,
/// orthonormal, determinant 1) or `rotation_vector`.
fn task_point(c: Cursor<'_>, nt: usize, rotation: Option<usize>) -> Result<Vec<f64>> {
    let Some(k) = rotation.filter(|_| c.value.is_object()) else {
        return numbers(c, nt);
    };
    use nmm_runtime::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
    c.only(&["position", "rpy", "quaternion", "matrix", "rotation_vector"])?;
    let position = c.field("position", |p| numbers(p, k))?;
    let given: Vec<&str> = ["rpy", "quaternion", "matrix", "rotation_vector"]
        .into_iter()
        .filter(|key| c.object().is_ok_and(|o| o.contains_key(*key)))
        .collect();
    if given.len() != 1 {
        return Err(c.error(format!(
            "a pose needs exactly one of `rpy`, `quaternion`, `matrix`, `rotation_vector` for its orientation, found {}",
            if given.is_empty() { "none".to_string() } else { given.join(", ") }
        )));
    }
    let r: Vector3<f64> = match given[0] {
        "rpy" => c.field("rpy", |v| {
            let a = numbers(v, 3)?;
            if let Some(x) = a.iter().find(|x| x.abs() > MAX_ANGLE) {
                return Err(v.error(format!("an angle of {x:e} rad: at most {MAX_ANGLE:e} in magnitude")));
            }
            let axis = |i: usize, angle: f64| {
                nmm_runtime::so3::exp(&(Vector3::from_fn(|j, _| if i == j { 1.0 } else { 0.0 }) * angle))
            };
            Ok(nmm_runtime::so3::log(&(axis(2, a[2]) * axis(1, a[1]) * axis(0, a[0]))))
        })?,
        "quaternion" => c.field("quaternion", |v| {
            let q = numbers(v, 4)?;
            let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-6 {
                return Err(v.error(format!("a quaternion [w, x, y, z] must have unit norm, has {norm}")));
            }
            let unit = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
            let m = unit.to_rotation_matrix().into_inner();
            Ok(nmm_runtime::so3::log(&m))
        })?,
        "matrix" => c.field("matrix", |v| {
            let rows = v.each(|row| numbers(row, 3))?;
            if rows.len() != 3 {
                return Err(v.error(format!("a rotation matrix has 3 rows, found {}", rows.len())));
            }
            let m = Matrix3::from_fn(|i, j| rows[i][j]);
            let off = (m * m.transpose() - Matrix3::identity()).abs().max();
            if off > 1e-6 || m.determinant() < 0.0 {
                return Err(v.error(format!(
                    "a rotation matrix must be orthonormal with determinant 1 (|R Rᵀ − I| is {off:.1e}, det R is {:.6})",
                    m.determinant()
                )));
            }
            Ok(nmm_runtime::so3::log(&m))
        })?,
        _ => c.field("rotation_vector", |v| {
            let r = numbers(v, 3)?;
            let r = Vector3::new(r[0], r[1], r[2]);
            // Scaled, so that the norm of (1e200, 0, 0) is 1e200, not ∞.
            let big = r.amax();
            let norm = if big > 0.0 { big * (r / big).norm() } else { 0.0 };
            if norm > MAX_ANGLE {
                return Err(v.error(format!("a rotation vector of norm {norm:e} rad: at most {MAX_ANGLE:e}")));
            }
            Ok(r)
        })?,
    };
    let mut point = position;
    point.extend(r.iter());
    point.extend(std::iter::repeat_n(0.0, nt.saturating_sub(point.len())));
    Ok(point)
}

/// The length a line's speed profile covers: for a geometric pose, the position's distance
/// and the angle between the two orientations, weighted alike (1 m as 1 rad).
fn line_length(start: &[f64], end: &[f64], rotation: Option<usize>) -> f64 {
    let mut delta: Vec<f64> = start.iter().zip(end).map(|(a, b)| b - a).collect();
    if let Some(k) = rotation.filter(|k| k + 3 <= start.len()) {
        let v = |x: &[f64]| nmm_runtime::nalgebra::Vector3::new(x[k], x[k + 1], x[k + 2]);
        let e = nmm_runtime::so3::error(&v(end), &v(start));
        delta[k..k + 3].copy_from_slice(e.as_slice());
    }
    delta.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn trajectory(c: Cursor<'_>, nt: usize, rotation: Option<usize>) -> Result<TrajectorySpec> {
    let point = |v: Cursor<'_>| task_point(v, nt, rotation);
    match c.field("kind", |k| k.str().map(str::to_string))?.as_str() {
        "line" => {
            c.only(&["kind", "start", "end", "accel_time", "coast_time", "peak_speed", "acceleration"])?;
            let start = c.field("start", point)?;
            let end = c.field("end", point)?;
            let (accel_time, coast_time) = if c.object()?.contains_key("peak_speed") {
                let v = c.field("peak_speed", positive)?;
                let a = c.field("acceleration", positive)?;
                nmm_runtime::trapezoid_phases(line_length(&start, &end, rotation), v, a)
            } else {
                (c.field("accel_time", positive)?, c.field("coast_time", nonnegative)?)
            };
            Ok(TrajectorySpec::Line { start, end, accel_time, coast_time })
        }
        "circle" => {
            c.only(&["kind", "center", "radius", "rate", "phase"])?;
            Ok(TrajectorySpec::Circle {
                center: c.field("center", point)?,
                radius: c.field("radius", positive)?,
                rate: c.field("rate", |r| r.number())?,
                phase: c.optional("phase", |p| p.number())?.unwrap_or(0.0),
            })
        }
        "fixed" => {
            c.only(&["kind", "point"])?;
            Ok(TrajectorySpec::Fixed { point: c.field("point", point)? })
        }
        "waypoints" => {
            c.only(&["kind", "points", "rest"])?;
            let rest = c.optional("rest", |r| r.bool())?.unwrap_or(true);
            let list = c.field("points", |p| {
                p.each(|w| {
                    w.only(&["time", "point"])?;
                    Ok((w.field("time", |t| t.number())?, w.field("point", point)?))
                })
            })?;
            let (times, points): (Vec<f64>, Vec<Vec<f64>>) = list.into_iter().unzip();
            if points.len() < 2 || points.len() > nmm_runtime::MAX_WAYPOINTS {
                return c.field("points", |p| {
                    Err(p.error(format!(
                        "{} waypoints; 2 to {} are supported",
                        points.len(),
                        nmm_runtime::MAX_WAYPOINTS
                    )))
                });
            }
            if times.windows(2).any(|w| w[1] <= w[0]) || times[0] < 0.0 {
                return c.field("points", |p| {
                    Err(p.error("waypoint times must start at 0 or later and strictly increase"))
                });
            }
            // Bounds that keep the spline finite, its speeds physical and its times distinct
            // in f32 (whose spacing at 1e6 s is 0.0625 s).
            if let Some(i) = times.iter().position(|t| *t > MAX_WAYPOINT_TIME) {
                return c.field("points", |p| {
                    Err(p.error(format!("waypoint {i}'s time {:e} s is beyond {MAX_WAYPOINT_TIME:e} s", times[i])))
                });
            }
            for (i, w) in times.windows(2).enumerate() {
                let least = MIN_WAYPOINT_GAP.max(1e-6 * w[1]);
                if w[1] - w[0] < least {
                    return c.field("points", |p| {
                        Err(p.error(format!(
                            "waypoints {i} and {} are {:e} s apart: at least {least:e} s (1 ms, and 1e-6 of the time)",
                            i + 1,
                            w[1] - w[0]
                        )))
                    });
                }
            }
            Ok(TrajectorySpec::Waypoints { times, points, rest })
        }
        other => c.field("kind", |k| {
            Err(k.error(format!("unknown trajectory `{other}` (known: line, circle, fixed, waypoints)")))
        }),
    }
}

/// Parses and validates the scenario in `text`, read from `file`, on a model of `registry`
/// (nmm's built-in models: `nmm::scenario::parse`).
pub fn parse_in(registry: &'static [Entry], file: &str, text: &str) -> Result<Scenario> {
    parse_with(file, text, &|name| {
        find_in(registry, name)
            .map(|e| ModelInfo {
                dims: e.dims,
                configuration: e.configuration.iter().map(|s| s.to_string()).collect(),
                inputs: e.inputs.iter().map(|s| s.to_string()).collect(),
                rotation: e.rotation,
            })
            .ok_or_else(|| {
                let known: Vec<&str> = registry.iter().map(|e| e.name).collect();
                format!("unknown model `{name}` (known: {})", known.join(", "))
            })
    })
}

/// A law with its filter and limits, without a trajectory or a run: what a law stepped by
/// hand needs (see [`crate::sim::Stepper`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ControlSpec {
    /// The law and its gains.
    pub law: LawSpec,
    /// Regularisation of its pseudoinverses.
    pub filter: FilterSpec,
    /// The limits and who respects them.
    pub limits: LimitsSpec,
}

/// Parses `{"law": …, "filter": …, "limits": …}` in `text`, read from `file`, for a model
/// described by `info`, with the fields and messages of a scenario file.
pub fn parse_control(file: &str, text: &str, info: &ModelInfo) -> Result<ControlSpec> {
    let doc = nmm_codegen::model::json::parse_document(file, text)?;
    let c = Cursor::root(file, &doc);
    c.only(&["law", "filter", "limits"])?;
    Ok(ControlSpec {
        law: c.field("law", |l| law(l, info.dims))?,
        filter: c.field("filter", filter)?,
        limits: c.optional("limits", |l| limits(l, info))?.unwrap_or_default(),
    })
}

/// [`parse_in`] with what the scenario needs of the model named by its `model` given by
/// `model_of` (which may load a model file).
pub fn parse_with(
    file: &str,
    text: &str,
    model_of: &dyn Fn(&str) -> std::result::Result<ModelInfo, String>,
) -> Result<Scenario> {
    let doc = nmm_codegen::model::json::parse_document(file, text)?;
    let c = Cursor::root(file, &doc);
    c.only(&[
        "name",
        "description",
        "note",
        "model",
        "law",
        "filter",
        "trajectory",
        "initial",
        "duration",
        "step",
        "expect_failures",
        "limits",
    ])?;
    let stem = std::path::Path::new(file).file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let name = match c.optional("name", |n| {
        let name = n.str()?;
        run_name(name).map_err(|m| n.error(m))?;
        Ok(name.to_string())
    })? {
        Some(name) => name,
        None => {
            run_name(&stem).map_err(|m| c.error(format!("the file name gives the run's name: {m}; give a `name`")))?;
            stem
        }
    };
    let (model, info) = c.field("model", |m| {
        let name = m.str()?;
        let info = model_of(name).map_err(|e| m.error(e))?;
        Ok((name.to_string(), info))
    })?;
    let dims = info.dims;
    let law = c.field("law", |l| law(l, dims))?;
    let filter = c.field("filter", filter)?;
    let trajectory = c.field("trajectory", |t| trajectory(t, dims.nt, info.rotation))?;
    let initial = c.optional("initial", |i| numbers(i, dims.nq))?.unwrap_or(vec![0.0; dims.nq]);
    let duration = c.field("duration", positive)?;
    let step = c.field("step", positive)?;
    if step > duration {
        return c.field("step", |s| Err(s.error("the step is longer than the duration")));
    }
    if duration / step > 1e8 {
        return c.field("step", |s| Err(s.error("more than 1e8 steps")));
    }
    let description = c.optional("description", |d| d.str().map(str::to_string))?.unwrap_or_default();
    let expect_failures = c.optional("expect_failures", |e| e.bool())?.unwrap_or(false);
    let limits = c.optional("limits", |l| limits(l, &info))?.unwrap_or_default();
    Ok(Scenario { name, model, description, law, filter, trajectory, initial, duration, step, expect_failures, limits })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_task_larger_than_the_inputs_is_refused_per_law() {
        // A 3R arm on a car with the spatial pose task: σ_t = 6, μ_m + μ_p = 4, μ_u = 5.
        let d = Dims { nq: 7, nm: 3, np: 3, nphi: 1, mp: 1, nt: 6 };
        let e = task_fits("gradient", d).unwrap_err();
        assert_eq!(
            e,
            "law `gradient` needs σ_t ≤ μ_m + μ_p, but the model has σ_t = 6 task coordinates and μ_m + μ_p = 4"
        );
        assert!(task_fits("dynamic", d).unwrap_err().contains("μ_u = 5"));
        // σ_t = 5 fits law (10) only.
        let d = Dims { nt: 5, ..d };
        assert!(task_fits("pseudoinverse", d).is_err() && task_fits("dynamic", d).is_ok());
    }
}
