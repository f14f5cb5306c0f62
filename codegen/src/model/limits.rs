//! `limits`: the ranges and bounds of a robot's joints and motors, by variable name.
//!
//! ```json
//! "limits": {
//!   "theta1": { "position": [-2.6, 2.6], "velocity": 1.5, "acceleration": 3.0 },
//!   "phi":    { "position": [-1.37, 1.37], "velocity": 2.0 },
//!   "v":      { "velocity": 1.0, "acceleration": 1.0 }
//! }
//! ```
//!
//! Arm joints take a range, a speed and an acceleration bound; steering angles a range and a
//! rate bound; driving inputs a speed and an acceleration bound. Anything absent is
//! unlimited.

use super::json::Cursor;
use super::load::Loader;
use crate::error::Result;

/// The limits of one variable; `None` is unlimited.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VarLimits {
    /// Lower end of the range (arm joints, steering angles).
    pub min: Option<f64>,
    /// Upper end of the range.
    pub max: Option<f64>,
    /// Speed bound: |q̇| (arm joints, steering angles) or |u_p| (driving inputs).
    pub velocity: Option<f64>,
    /// Acceleration bound (arm joints, driving inputs), for law (10).
    pub acceleration: Option<f64>,
}

/// The limits of every input, in the order of q_m, u_p and φ.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Limits {
    /// One per arm joint.
    pub arm: Vec<VarLimits>,
    /// One per driving input.
    pub drive: Vec<VarLimits>,
    /// One per steering angle.
    pub steering: Vec<VarLimits>,
    /// The physical wheels' limits (`limits.<wheel>`) and the bounds on the inputs they were
    /// turned into, one line each, for the generated documentation.
    pub wheels: Vec<String>,
}

impl Limits {
    /// Whether any limit is set.
    pub fn any(&self) -> bool {
        self.arm.iter().chain(&self.drive).chain(&self.steering).any(|l| *l != VarLimits::default())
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

impl Loader<'_> {
    /// The limits before the model file's `limits`: a URDF's for its arm joints, none else.
    pub(super) fn limits_none(&self) -> Limits {
        let mut arm = vec![VarLimits::default(); self.arm.len()];
        for (slot, urdf) in arm.iter_mut().zip(&self.urdf_limits) {
            *slot = *urdf;
        }
        Limits {
            arm,
            drive: vec![VarLimits::default(); self.drive_inputs.len()],
            steering: vec![VarLimits::default(); self.steering.len()],
            wheels: Vec::new(),
        }
    }

    /// Reads `limits` over [`Loader::limits_none`]: each bound given replaces the URDF's;
    /// every variable must already be declared.
    pub(super) fn limits(&mut self, c: Cursor<'_>) -> Result<Limits> {
        let mut out = self.limits_none();
        let arm: Vec<String> = self.arm.iter().map(|v| v.name.clone()).collect();
        let drive: Vec<String> = self.drive_inputs.iter().map(|v| v.name.clone()).collect();
        let steering: Vec<String> = self.steering.iter().map(|v| v.name.clone()).collect();
        let wheels: Vec<String> = self.wheels.iter().map(|w| w.name.clone()).collect();
        let mut wheel_limits = Vec::new();
        c.members(|name, v| {
            let find = |list: &[String]| list.iter().position(|n| n == name);
            if let Some(k) = find(&wheels) {
                v.only(&["position", "velocity", "rate"])?;
                let position = v.optional("position", range)?;
                let velocity = v.optional("velocity", positive)?;
                let rate = v.optional("rate", positive)?;
                wheel_limits.push((k, v.path(), position, velocity, rate));
                return Ok(());
            }
            let (slot, allowed): (&mut VarLimits, &[&str]) = if let Some(i) = find(&arm) {
                (&mut out.arm[i], &["position", "velocity", "acceleration"])
            } else if let Some(i) = find(&steering) {
                (&mut out.steering[i], &["position", "velocity"])
            } else if let Some(i) = find(&drive) {
                (&mut out.drive[i], &["velocity", "acceleration"])
            } else {
                let known: Vec<&str> =
                    arm.iter().chain(&steering).chain(&drive).chain(&wheels).map(String::as_str).collect();
                return Err(v.error(format!(
                    "`{}` is not an arm joint, steering angle, driving input or wheel (known: {})",
                    super::load::quoted(name),
                    known.join(", ")
                )));
            };
            v.only(allowed)?;
            if let Some((lo, hi)) = v.optional("position", range)? {
                (slot.min, slot.max) = (Some(lo), Some(hi));
            }
            if let Some(velocity) = v.optional("velocity", positive)? {
                slot.velocity = Some(velocity);
            }
            if let Some(acceleration) = v.optional("acceleration", positive)? {
                slot.acceleration = Some(acceleration);
            }
            Ok(())
        })?;
        // Positions first: they narrow the steering box the other bounds are taken over.
        for first in [true, false] {
            for (k, path, position, velocity, rate) in &wheel_limits {
                let at =
                    |m: String| crate::error::Error { file: self.file.to_string(), path: path.clone(), message: m };
                let (position, velocity, rate) = if first { (*position, None, None) } else { (None, *velocity, *rate) };
                self.wheel_limit(&mut out, *k, position, velocity, rate).map_err(at)?;
            }
        }
        Ok(out)
    }
}

/// `[min, max]` with min < max.
fn range(p: Cursor<'_>) -> Result<(f64, f64)> {
    let pair = p.each(|x| x.number())?;
    match pair[..] {
        [lo, hi] if lo < hi => Ok((lo, hi)),
        [lo, hi] => Err(p.error(format!("the range is empty: min {lo} is not below max {hi}"))),
        _ => Err(p.error(format!("expected [min, max], found {} numbers", pair.len()))),
    }
}
