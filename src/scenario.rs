//! Scenario files (`scenarios/*.json`): model, law and gains, filter, trajectory, initial
//! configuration, duration and step. Errors name the file and the field.

use nmm_codegen::model::json::Cursor;
use nmm_codegen::Result;

use crate::registry::{find, Dims};

/// A control law and its gains (diagonals of the gain matrices).
#[derive(Clone, Debug, PartialEq)]
pub enum LawSpec {
    /// Law (5) with gain F.
    Pseudoinverse { gain: Vec<f64> },
    /// Law (8) with gain F and step size α, optionally a line search (shrink factor, tries).
    Gradient { gain: Vec<f64>, alpha: f64, line_search: Option<(f64, u8)> },
    /// Law (10)+(11) with F_P, F_D, D_m, D_p.
    Dynamic { kp: Vec<f64>, kd: Vec<f64>, dm: Vec<f64>, dp: Vec<f64> },
}

impl LawSpec {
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
    Filtering { epsilon: f64, lambda_max: f64 },
    Damped { lambda: f64 },
}

#[derive(Clone, Debug, PartialEq)]
pub enum TrajectorySpec {
    Line { start: Vec<f64>, end: Vec<f64>, accel_time: f64, coast_time: f64 },
    Circle { center: Vec<f64>, radius: f64, rate: f64, phase: f64 },
    Fixed { point: Vec<f64> },
}

/// A validated scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub name: String,
    pub model: String,
    pub description: String,
    pub law: LawSpec,
    pub filter: FilterSpec,
    pub trajectory: TrajectorySpec,
    pub initial: Vec<f64>,
    pub duration: f64,
    pub step: f64,
}

fn positive(c: Cursor<'_>) -> Result<f64> {
    let v = c.number()?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(c.error(format!("must be positive, found {v}")))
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
    if v.iter().all(|&g| g > 0.0) {
        Ok(v)
    } else {
        Err(c.error("gains must be positive"))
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
            c.only(&["kind", "gain", "alpha", "line_search"])?;
            let line_search = c.optional("line_search", |l| {
                l.only(&["shrink", "tries"])?;
                let shrink = l.field("shrink", positive)?;
                let tries = l.field("tries", |t| {
                    let n = t.number()?;
                    if (1.0..=32.0).contains(&n) && n.fract() == 0.0 {
                        Ok(n as u8)
                    } else {
                        Err(t.error("must be a whole number from 1 to 32"))
                    }
                })?;
                Ok((shrink, tries))
            })?;
            Ok(LawSpec::Gradient {
                gain: c.field("gain", |g| gain(g, d.nt))?,
                alpha: c.field("alpha", positive)?,
                line_search,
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
            Ok(FilterSpec::Damped { lambda: c.field("lambda", nonnegative)? })
        }
        other => c.field("kind", |k| Err(k.error(format!("unknown filter `{other}` (known: filtering, damped)")))),
    }
}

fn trajectory(c: Cursor<'_>, nt: usize) -> Result<TrajectorySpec> {
    match c.field("kind", |k| k.str().map(str::to_string))?.as_str() {
        "line" => {
            c.only(&["kind", "start", "end", "accel_time", "coast_time", "peak_speed", "acceleration"])?;
            let start = c.field("start", |v| numbers(v, nt))?;
            let end = c.field("end", |v| numbers(v, nt))?;
            let (accel_time, coast_time) = if c.object()?.contains_key("peak_speed") {
                let v = c.field("peak_speed", positive)?;
                let a = c.field("acceleration", positive)?;
                let length = start.iter().zip(&end).map(|(a, b)| (b - a) * (b - a)).sum::<f64>().sqrt();
                nmm_runtime::trapezoid_phases(length, v, a)
            } else {
                (c.field("accel_time", positive)?, c.field("coast_time", nonnegative)?)
            };
            Ok(TrajectorySpec::Line { start, end, accel_time, coast_time })
        }
        "circle" => {
            c.only(&["kind", "center", "radius", "rate", "phase"])?;
            Ok(TrajectorySpec::Circle {
                center: c.field("center", |v| numbers(v, nt))?,
                radius: c.field("radius", positive)?,
                rate: c.field("rate", |r| r.number())?,
                phase: c.optional("phase", |p| p.number())?.unwrap_or(0.0),
            })
        }
        "fixed" => {
            c.only(&["kind", "point"])?;
            Ok(TrajectorySpec::Fixed { point: c.field("point", |v| numbers(v, nt))? })
        }
        other => {
            c.field("kind", |k| Err(k.error(format!("unknown trajectory `{other}` (known: line, circle, fixed)"))))
        }
    }
}

/// Parses and validates the scenario in `text`, read from `file`.
pub fn parse(file: &str, text: &str) -> Result<Scenario> {
    let doc: serde_json::Value = serde_json::from_str(text).map_err(|e| nmm_codegen::Error {
        file: file.to_string(),
        path: String::new(),
        message: format!("invalid JSON: {e}"),
    })?;
    let c = Cursor::root(file, &doc);
    c.only(&["name", "description", "note", "model", "law", "filter", "trajectory", "initial", "duration", "step"])?;
    let stem = std::path::Path::new(file).file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let name = c.optional("name", |n| n.str().map(str::to_string))?.unwrap_or(stem);
    let model = c.field("model", |m| {
        let name = m.str()?;
        find(name).map(|_| name.to_string()).ok_or_else(|| {
            let known: Vec<&str> = crate::models::REGISTRY.iter().map(|e| e.name).collect();
            m.error(format!("unknown model `{name}` (known: {})", known.join(", ")))
        })
    })?;
    let dims = find(&model).map(|e| e.dims).ok_or_else(|| c.error("unknown model"))?;
    let law = c.field("law", |l| law(l, dims))?;
    let filter = c.field("filter", filter)?;
    let trajectory = c.field("trajectory", |t| trajectory(t, dims.nt))?;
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
    Ok(Scenario { name, model, description, law, filter, trajectory, initial, duration, step })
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
