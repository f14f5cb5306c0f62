//! `"arm": { "kind": "urdf" }`: a serial chain of a URDF file as the arm.
//!
//! ```json
//! "arm": {
//!   "kind": "urdf",
//!   "urdf": "urdf/panda/panda.urdf",
//!   "root": "panda_link0",
//!   "tip": "panda_hand_tcp",
//!   "mount": [0.1, 0, 0.3],
//!   "mount_rpy": [0, 0, 0],
//!   "tool": [0, 0, 0.05],
//!   "tool_rpy": [0, 0, 0],
//!   "joints": { "panda_joint1": { "name": "q1", "input": "u1" } }
//! }
//! ```
//!
//! The URDF path is relative to the model file. Every moving joint between `root` and `tip`
//! (revolute, continuous, prismatic) becomes an arm joint named after the URDF joint unless
//! `joints` renames it; fixed joints fold into constants. The chain's root link sits at
//! `mount` and `mount_rpy` in the base frame, and the end effector at `tool`, `tool_rpy` in
//! the tip link's frame. Each joint applies its `<origin>` (xyz, then R = Rz Ry Rx of rpy)
//! and then its motion about or along its axis, as URDF defines.

use std::path::{Path, PathBuf};

use super::arm::{EndEffector, JointMotion, Pose};
use super::json::Cursor;
use super::load::{check_name, Frame, Loader, PARAMS};
use super::urdf::{self, Chain, Motion};
use crate::error::Result;
use crate::expr::{Graph, Id, SymKind};

/// The fields of a `urdf` arm.
pub(super) const FIELDS: &[&str] = &["kind", "urdf", "root", "tip", "mount", "mount_rpy", "tool", "tool_rpy", "joints"];

impl Loader<'_> {
    /// Reads the URDF chain and declares its moving joints (first in q) and their inputs.
    pub(super) fn urdf_joints(&mut self, c: Cursor<'_>) -> Result<()> {
        c.only(FIELDS)?;
        let relative = c.field("urdf", |u| u.str().map(str::to_string))?;
        let path: PathBuf = Path::new(self.file).parent().unwrap_or(Path::new("")).join(&relative);
        let shown = path.display().to_string();
        let text = urdf::read(&path).map_err(|m| c.error_at("urdf", format!("{shown}: {m}")))?;
        self.sources.push(path);
        let root = c.field("root", |r| r.str().map(str::to_string))?;
        let tip = c.field("tip", |t| t.str().map(str::to_string))?;
        let chain = urdf::chain(&shown, &text, &root, &tip).map_err(|(field, m)| c.error_at(field, m))?;

        let moving: Vec<&str> =
            chain.joints.iter().filter(|j| j.motion != Motion::Fixed).map(|j| j.name.as_str()).collect();
        if moving.is_empty() {
            return Err(c.error_at(
                "tip",
                format!("{shown}: no revolute, continuous or prismatic joint between \"{root}\" and \"{tip}\""),
            ));
        }
        // Renames: `joints` maps URDF joint names to { name, input }.
        let mut renames: Vec<(Option<String>, Option<String>)> = vec![(None, None); moving.len()];
        c.optional("joints", |j| {
            j.members(|urdf_name, entry| {
                let Some(i) = moving.iter().position(|m| *m == urdf_name) else {
                    return Err(entry.error(format!(
                        "\"{}\" is not a moving joint of the chain (these are: {})",
                        super::load::quoted(urdf_name),
                        moving.join(", ")
                    )));
                };
                entry.only(&["name", "input"])?;
                renames[i] = (
                    entry.optional("name", super::load::identifier)?,
                    entry.optional("input", super::load::identifier)?,
                );
                Ok(())
            })
        })?;
        for (urdf_name, (name, input)) in moving.iter().zip(renames) {
            let name = match name {
                Some(n) => n,
                None => {
                    let n = urdf::identifier(urdf_name);
                    check_name(&n).map_err(|m| {
                        c.error(format!(
                            "URDF joint \"{}\": {m}; rename it in `joints`",
                            super::load::quoted(urdf_name)
                        ))
                    })?;
                    n
                }
            };
            // As for every arm, a default input `<name>_dot` is not checked against the
            // reserved names: `c_dot` cannot collide with a generated constant `c_<digits>`.
            let input = input.unwrap_or(format!("{name}_dot"));
            let index = self.arm.len();
            let var = self.declare(c, &name, SymKind::Config(index), super::load::Role::Arm)?;
            self.arm.push(var);
            let var = self.declare(c, &input, SymKind::ArmInput(index), super::load::Role::Input)?;
            self.arm_inputs.push(var);
            self.arm_units.push(
                if chain.joints.iter().any(|j| j.name == *urdf_name && j.motion == Motion::Prismatic) {
                    "m"
                } else {
                    "rad"
                },
            );
        }
        self.urdf = Some(chain);
        Ok(())
    }

    /// The end effector of the URDF chain read by [`Loader::urdf_joints`].
    pub(super) fn urdf_arm(&mut self, c: Cursor<'_>, frame: &Frame) -> Result<EndEffector> {
        let mut triple =
            |key: &str, what: &str| -> Result<Option<[Id; 3]>> { c.optional(key, |m| self.exprs(m, PARAMS, what)) };
        let mount = triple("mount", "the mount point [x, y, z] of the root link in the base frame")?;
        let mount_rpy = triple("mount_rpy", "[roll, pitch, yaw] of the root link in the base frame")?;
        let tool = triple("tool", "the tool point [x, y, z] in the tip link's frame")?;
        let tool_rpy = triple("tool_rpy", "[roll, pitch, yaw] of the tool in the tip link's frame")?;
        let Some(Chain { joints }) = self.urdf.take() else {
            return Err(c.error("internal error: the URDF chain was not read"));
        };

        // From the world through the base pose and the mount down the chain; runs of constant
        // transforms (origins, fixed joints) are multiplied out numerically and applied once,
        // before each moving joint. (Composing the chain in the root frame and placing it in
        // the world last costs more: every derivative column then passes through the mount
        // and base rotation, 20 % more operations in J_m and b on the Panda.)
        let g = &mut self.graph;
        let mut pose = Pose::mounted(g, frame, mount, mount_rpy);
        let mut points = vec![pose.origin];
        let mut pending = Rigid::IDENTITY;
        let mut variables = self.arm.iter().map(|v| v.node);
        let mut motions = Vec::new();
        for joint in &joints {
            pending = pending.then(&Rigid::origin(joint.xyz, joint.rpy));
            if !pending.finite() {
                return Err(c.error_at(
                    "urdf",
                    format!(
                        "URDF joint `{}`: its <origin> with the fixed ones before it is not finite (an offset near 1e308 overflows)",
                        joint.name
                    ),
                ));
            }
            if joint.motion == Motion::Fixed {
                continue;
            }
            let Some(q) = variables.next() else {
                return Err(c.error("internal error: fewer arm joints than moving URDF joints"));
            };
            pose = pending.applied_to(g, pose);
            pending = Rigid::IDENTITY;
            // The joint's axis is the same before and after moving along it.
            let axis = pose.world_axis(g, joint.axis);
            motions.push(JointMotion { axis, origin: pose.origin, revolute: joint.motion == Motion::Revolute });
            pose = match joint.motion {
                Motion::Revolute => pose.rotate_about(g, joint.axis, q),
                _ => pose.translate_along(g, joint.axis, q),
            };
            points.push(pose.origin);
        }
        // The tip link's frame, then the tool.
        pose = pending.applied_to(g, pose);
        let last = pose.origin;
        if let Some(t) = tool {
            pose = pose.offset(g, t);
        }
        if let Some(rpy) = tool_rpy {
            pose = pose.rpy(g, rpy);
        }
        if points.last() != Some(&last) {
            points.push(last);
        }
        if pose.origin != last {
            points.push(pose.origin);
        }
        self.sketch.set_spatial_links(&points);
        self.urdf_limits = joints
            .iter()
            .filter(|j| j.motion != Motion::Fixed)
            .map(|j| super::limits::VarLimits {
                min: j.range.map(|r| r.0),
                max: j.range.map(|r| r.1),
                velocity: j.velocity,
                acceleration: None,
            })
            .collect();
        Ok(EndEffector::spatial(&pose, motions, frame))
    }
}

/// A constant rigid transform, in f64: rotation (rows) and translation.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rigid {
    rotation: [[f64; 3]; 3],
    translation: [f64; 3],
}

impl Rigid {
    const IDENTITY: Rigid =
        Rigid { rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], translation: [0.0; 3] };

    /// A URDF `<origin>`: translation `xyz`, rotation Rz(yaw) Ry(pitch) Rx(roll). Exact
    /// multiples of π/2 give exact 0 and ±1.
    fn origin(xyz: [f64; 3], [roll, pitch, yaw]: [f64; 3]) -> Rigid {
        let (cr, sr) = cos_sin(roll);
        let (cp, sp) = cos_sin(pitch);
        let (cy, sy) = cos_sin(yaw);
        let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
        let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
        let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
        Rigid { rotation: product(&product(&rz, &ry), &rx), translation: xyz }
    }

    fn finite(&self) -> bool {
        self.rotation.iter().flatten().chain(&self.translation).all(|v| v.is_finite())
    }

    /// This transform followed by `inner` (given in this one's frame): this ∘ inner.
    fn then(&self, inner: &Rigid) -> Rigid {
        let r = &self.rotation;
        let moved: [f64; 3] = std::array::from_fn(|i| (0..3).map(|k| r[i][k] * inner.translation[k]).sum());
        Rigid {
            rotation: product(r, &inner.rotation),
            translation: std::array::from_fn(|i| self.translation[i] + moved[i]),
        }
    }

    /// `pose` ∘ this, as expressions: one constant matrix product, nothing for the identity;
    /// a rotation about one of the frame's axes as a turn, which [`Pose::rotate`] adds to a
    /// joint's turn about the same axis before it.
    fn applied_to(&self, g: &mut Graph, pose: Pose) -> Pose {
        if *self == Rigid::IDENTITY {
            return pose;
        }
        let constant = |g: &mut Graph, v: f64| g.constant(v);
        let origin = self.translation.map(|v| constant(g, v));
        if self.rotation == Rigid::IDENTITY.rotation {
            return pose.moved_to(g, origin);
        }
        if let Some((k, angle)) = self.coordinate_turn() {
            let angle = constant(g, angle);
            return pose.moved_to(g, origin).rotate(g, k, angle);
        }
        let axes = std::array::from_fn(|j| std::array::from_fn(|i| constant(g, self.rotation[i][j])));
        pose.compose(g, &Pose::new(axes, origin))
    }

    /// (k, γ) where the rotation is one by γ about axis k, exactly: 1 on the diagonal at k and
    /// 0 elsewhere in row and column k (γ from the other four entries, which are cos γ and
    /// ±sin γ to the last digit of the products that made them).
    fn coordinate_turn(&self) -> Option<(usize, f64)> {
        let r = &self.rotation;
        let k = (0..3).find(|&k| r[k][k] == 1.0 && (0..3).all(|i| i == k || (r[k][i] == 0.0 && r[i][k] == 0.0)))?;
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        Some((k, r[j][i].atan2(r[i][i])))
    }
}

fn product(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

/// cos and sin, exactly 0 and ±1 at multiples of π/2 (as [`super::arm::cos_sin`]).
fn cos_sin(angle: f64) -> (f64, f64) {
    if let Some(k) = super::arm::quarter_turns(angle) {
        return match k.rem_euclid(4) {
            0 => (1.0, 0.0),
            1 => (0.0, 1.0),
            2 => (-1.0, 0.0),
            _ => (0.0, -1.0),
        };
    }
    (angle.cos(), angle.sin())
}
