//! `limits.<wheel>`: a physical wheel's steering range, steering rate and rolling rate, turned
//! into bounds on the model's own variables, which the limited laws and the simulator enforce.
//!
//! - `position` [a, b] of an independently steered wheel is its steering angle's range; of a
//!   coordinated wheel on a base with one steering angle φ, the interval of φ around 0 on which
//!   a ≤ β(φ) ≤ b (the dependent angles are monotone there), found by a scan and bisection.
//! - `velocity` (rad/s) of a steered wheel: |β̇| = |∂β/∂φ| |u_φ| ≤ v, so |u_φ| ≤ v / max |∂β/∂φ|
//!   over the steering box.
//! - `rate` (rad/s) of a built wheel with a radius: |s / r| ≤ R with s = Σ_j a_j(φ) u_p,j, so each
//!   |u_p,j| ≤ R r / Σ_j max |a_j| over the steering box.
//!
//! The last two hold at every configuration of the box, so they are sufficient, and as tight as
//! a constant bound can be for one steering angle and one drive input (the car's case); with
//! more inputs they are conservative.

use super::limits::{Limits, VarLimits};
use super::load::Loader;
use super::robot::{WheelAngle, WheelKind};
use crate::expr::{Id, SymKind};

/// Grid points per steering angle where a bound is the maximum over the box.
const GRID: usize = 401;

impl Loader<'_> {
    /// Applies one wheel's limits to `out`; the error is the message (the caller locates it).
    pub(super) fn wheel_limit(
        &mut self,
        out: &mut Limits,
        k: usize,
        position: Option<(f64, f64)>,
        velocity: Option<f64>,
        rate: Option<f64>,
    ) -> std::result::Result<(), String> {
        let wheel = self.wheels[k].clone();
        let name = wheel.name.clone();
        let independent = match wheel.angle {
            WheelAngle::Fixed(a) => self.steering.iter().position(|v| v.node == a),
            WheelAngle::Follows(_) => None,
        };
        let steered = matches!(wheel.kind, WheelKind::Independent | WheelKind::Coordinated);
        if (position.is_some() || velocity.is_some()) && !steered {
            return Err(format!(
                "wheel `{name}` is {}: only independently steered and coordinated wheels take a `position` or `velocity` limit",
                match wheel.kind {
                    WheelKind::FollowsMotion => "turned along the commanded motion (its angle is not a state)",
                    _ => "not steered",
                }
            ));
        }
        let coordinated = wheel.kind == WheelKind::Coordinated;
        if coordinated && self.steering.len() != 1 && (position.is_some() || velocity.is_some()) {
            return Err(format!("wheel `{name}` is coordinated on a base with {} steering angles: its range is not an interval of one angle; limit the steering angles instead", self.steering.len()));
        }
        if let Some((a, b)) = position {
            let (lo, hi) = match independent {
                Some(_) => (a, b),
                None => self.coordinated_range(&wheel.angle, out.steering[0], a, b, &name)?,
            };
            let j = independent.unwrap_or(0);
            let slot = &mut out.steering[j];
            slot.min = Some(slot.min.map_or(lo, |m| m.max(lo)));
            slot.max = Some(slot.max.map_or(hi, |m| m.min(hi)));
            if slot.min >= slot.max {
                return Err(format!("wheel `{name}`'s range [{a}, {b}] leaves `{}` no range", self.steering[j].name));
            }
            out.wheels.push(format!(
                "{name}: position [{a}, {b}] → {} in [{:.6}, {:.6}]",
                self.steering[j].name,
                slot.min.unwrap_or(lo),
                slot.max.unwrap_or(hi)
            ));
        }
        let boxes = self.steering_box(out)?;
        if let Some(v) = velocity {
            let j = independent.unwrap_or(0);
            let bound = match independent {
                Some(_) => v,
                None => {
                    let boxes = boxes.as_ref().ok_or_else(|| needs_box(&name, "velocity"))?;
                    let worst =
                        self.max_over(boxes, |l, phi| l.eval_at(wheel.steering_rate, phi, &[1.0], &[0.0; 8]).abs());
                    v / worst
                }
            };
            let slot = &mut out.steering[j];
            slot.velocity = Some(slot.velocity.map_or(bound, |m| m.min(bound)));
            out.wheels.push(format!("{name}: velocity {v} rad/s → |{}| ≤ {bound:.6} rad/s", self.steer_inputs[j].name));
        }
        if let Some(r) = rate {
            let radius = wheel
                .radius
                .ok_or_else(|| format!("wheel `{name}` has no `radius`: a rolling `rate` limit needs one"))?;
            let radius = self.param_value(radius);
            let boxes = match boxes {
                Some(b) => b,
                None if self.steering.is_empty() => Vec::new(),
                None => return Err(needs_box(&name, "rate")),
            };
            // Σ_j max |a_j|: the rim speed per unit of each drive input.
            let per_unit: Vec<Id> = match &wheel.angle {
                WheelAngle::Fixed(_) => wheel.speed.clone(),
                WheelAngle::Follows(v) => v
                    .iter()
                    .map(|&(x, y)| {
                        let g = &mut self.graph;
                        let (xx, yy) = (g.powi(x, 2), g.powi(y, 2));
                        let n = g.add(xx, yy);
                        g.call(crate::expr::Func::Sqrt, n)
                    })
                    .collect(),
            };
            let sum: f64 =
                per_unit.iter().map(|&a| self.max_over(&boxes, |l, phi| l.eval_at(a, phi, &[], &[]).abs())).sum();
            let bound = r * radius / sum;
            for (slot, input) in out.drive.iter_mut().zip(&self.drive_inputs) {
                slot.velocity = Some(slot.velocity.map_or(bound, |m| m.min(bound)));
                out.wheels.push(format!("{name}: rate {r} rad/s → |{}| ≤ {bound:.6}", input.name));
            }
        }
        Ok(())
    }

    /// The interval of φ around 0 where a coordinated wheel's angle stays in [a, b].
    fn coordinated_range(
        &self,
        angle: &WheelAngle,
        current: VarLimits,
        a: f64,
        b: f64,
        name: &str,
    ) -> std::result::Result<(f64, f64), String> {
        let WheelAngle::Fixed(beta) = *angle else {
            return Err(format!("wheel `{name}`'s angle is not a function of the steering angle"));
        };
        let inside = |phi: f64| {
            let v = self.eval_at(beta, &[phi], &[], &[]);
            v.is_finite() && a <= v && v <= b
        };
        if !inside(0.0) {
            return Err(format!(
                "wheel `{name}`'s range [{a}, {b}] does not hold its angle at zero steering ({})",
                self.eval_at(beta, &[0.0], &[], &[])
            ));
        }
        let edge = |towards: f64| {
            let end = match (towards > 0.0, current.max, current.min) {
                (true, Some(m), _) => m,
                (false, _, Some(m)) => m,
                (true, ..) => std::f64::consts::PI,
                (false, ..) => -std::f64::consts::PI,
            };
            let step = 1e-3 * towards;
            let mut last = 0.0;
            while (last + step - end) * towards < 0.0 {
                if !inside(last + step) {
                    // Bisection between the last angle inside and the first outside.
                    let (mut good, mut bad) = (last, last + step);
                    for _ in 0..60 {
                        let mid = 0.5 * (good + bad);
                        if inside(mid) {
                            good = mid;
                        } else {
                            bad = mid;
                        }
                    }
                    return good;
                }
                last += step;
            }
            end
        };
        Ok((edge(-1.0), edge(1.0)))
    }

    /// The steering angles' position box, if every angle has one.
    fn steering_box(&self, out: &Limits) -> std::result::Result<Option<Vec<(f64, f64)>>, String> {
        Ok(out.steering.iter().map(|v| Some((v.min?, v.max?))).collect())
    }

    /// The maximum of `f` over a grid of the box (one point without steering angles).
    fn max_over(&self, boxes: &[(f64, f64)], f: impl Fn(&Self, &[f64]) -> f64) -> f64 {
        let n = if boxes.len() > 1 { 41 } else { GRID };
        let points = n.pow(boxes.len() as u32);
        (0..points)
            .map(|k| {
                let phi: Vec<f64> = boxes
                    .iter()
                    .enumerate()
                    .map(|(j, (a, b))| a + (b - a) * ((k / n.pow(j as u32)) % n) as f64 / (n - 1) as f64)
                    .collect();
                f(self, &phi)
            })
            .fold(0.0, f64::max)
    }

    /// An expression at the model's parameter values, steering angles `phi`, steering rates
    /// `u_phi` and drive inputs `u_p` (0 for every other variable).
    fn eval_at(&self, id: Id, phi: &[f64], u_phi: &[f64], u_p: &[f64]) -> f64 {
        let values = self.param_values();
        let first = self.arm.len() + self.pose.len();
        let g = &self.graph;
        crate::expr::eval::eval(g, &[id], &|s| match g.symbol(s).kind {
            SymKind::Param(i) => values[i],
            SymKind::Config(i) if i >= first => phi.get(i - first).copied().unwrap_or(0.0),
            SymKind::SteerInput(i) => u_phi.get(i).copied().unwrap_or(0.0),
            SymKind::DriveInput(i) => u_p.get(i).copied().unwrap_or(0.0),
            _ => 0.0,
        })[0]
    }
}

fn needs_box(name: &str, what: &str) -> String {
    format!("wheel `{name}`'s `{what}` limit is taken over the steering angles' range: give every steering angle a `position` limit (or the wheel one)")
}
