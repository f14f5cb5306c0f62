//! Tasks t = f(q_m, p): the built-in geometric kinds over the end effector, and `custom`.
//!
//! Orientation in `spatial_pose` comes in two forms (`"orientation"`):
//! - `"geometric"`: t = (x, y, z, r_x, r_y, r_z) with r the rotation vector of the end
//!   effector's rotation R (R = exp(\[r\]×)), and ṫ = (ṗ, ω) with ω its angular velocity in
//!   world axes. The angular rows of J_m and J_p are read off the chain (each revolute joint's
//!   world axis, and the vertical for the base heading), A and b follow from ω = J_ω ū like
//!   every other row, and the laws' error is log(R_d Rᵀ) (nmm-runtime's `so3`). Smooth for
//!   every orientation.
//! - `"euler_zyx"`, the default: yaw, pitch, roll (Z-Y-X Euler angles): R = Rz(yaw) Ry(pitch)
//!   Rx(roll). The representation is singular at pitch = ±π/2, where yaw and roll are not
//!   defined; there the task is not smooth and a controller must stay away from it. It is the
//!   default so that the task coordinates of existing model and scenario files keep their
//!   meaning.

use super::arm::EndEffector;
use super::json::{closest, Cursor};
use super::load::{identifier, Loader, CONFIGURATION, MAX_TASK};
use super::robot::{Orientation, Output};
use crate::error::Result;
use crate::expr::{Func, Id};

/// The known task kinds, for messages.
const TASKS: &str = "planar_position, planar_pose, spatial_position, spatial_pose, custom";

impl Loader<'_> {
    pub(super) fn task(
        &mut self,
        c: Cursor<'_>,
        end_effector: Option<&EndEffector>,
    ) -> Result<(String, Vec<Output>, Option<Orientation>)> {
        let kind = c.field("kind", |k| k.str().map(str::to_string))?;
        let mut orientation = None;
        let outputs = match kind.as_str() {
            "planar_position" | "planar_pose" | "spatial_position" | "spatial_pose" => {
                c.only(&["kind", "orientation"])?;
                let Some(ee) = end_effector else {
                    return Err(c.error(format!("task `{kind}` needs an arm of kind `planar`, `dh` or `urdf`")));
                };
                let geometric = c.optional("orientation", |o| match (o.str()?, kind.as_str()) {
                    ("euler_zyx", "spatial_pose") => Ok(false),
                    ("geometric", "spatial_pose") => Ok(true),
                    (other, "spatial_pose") => {
                        Err(o.error(format!("unknown orientation `{other}` (expected `geometric` or `euler_zyx`)")))
                    }
                    _ => Err(o.error(format!("`orientation` applies to `spatial_pose` only, not to `{kind}`"))),
                })?;
                let outputs = self.geometric_task(c, &kind, ee)?;
                if kind.starts_with("spatial") && ee.joints.len() == self.arm.len() {
                    let p = ee.position;
                    let columns = ee.joints.iter().map(|j| j.columns(&mut self.graph, p).0).collect();
                    self.position_columns = Some(columns);
                }
                if geometric == Some(true) {
                    let (outputs, o) = self.rotation_task(outputs, ee);
                    orientation = Some(o);
                    outputs
                } else {
                    outputs
                }
            }
            "custom" => {
                c.only(&["kind", "outputs"])?;
                let outputs = c.field("outputs", |o| {
                    o.each(|out| {
                        out.only(&["name", "expr"])?;
                        let name = out.field("name", identifier)?;
                        let expr = out.field("expr", |e| self.expr(e, CONFIGURATION))?;
                        Ok((Output { name, expr }, out.path()))
                    })
                })?;
                if outputs.is_empty() {
                    return c.field("outputs", |o| Err(o.error("a task needs at least one output")));
                }
                for (i, (out, _)) in outputs.iter().enumerate() {
                    if outputs[..i].iter().any(|(o, _)| o.name == out.name) {
                        return c
                            .field("outputs", |o| Err(o.error(format!("task output `{}` is named twice", out.name))));
                    }
                }
                outputs.into_iter().map(|(o, _)| o).collect()
            }
            other => {
                return c.field("kind", |k| {
                    let hint = closest(other, &TASKS.split(", ").collect::<Vec<_>>())
                        .map_or(String::new(), |s| format!("; did you mean `{s}`?"));
                    Err(k.error(format!("unknown task kind `{other}` (known: {TASKS}){hint}")))
                });
            }
        };
        if outputs.len() > MAX_TASK {
            return Err(c.error(format!("{} task coordinates; at most {MAX_TASK} are supported", outputs.len())));
        }
        // Eq. (3): the task may not depend on the steering angles.
        for out in &outputs {
            let steering: Vec<&str> = self.steering.iter().map(|v| v.name.as_str()).collect();
            if self.graph.depends_on(&[out.expr], |s| steering.contains(&s.name.as_str())) {
                return Err(c.error(format!(
                    "task output `{}` depends on a steering angle; the method needs t = f(q_m, p) (paper eq. (3))",
                    out.name
                )));
            }
        }
        Ok((kind, outputs, orientation))
    }

    /// The geometric form of a `spatial_pose` built as Euler angles: the position rows, then
    /// three placeholder rows for the rotation vector, with the rotation and ω's columns.
    fn rotation_task(&mut self, euler: Vec<Output>, ee: &EndEffector) -> (Vec<Output>, Orientation) {
        let g = &mut self.graph;
        let zero = g.zero();
        let mut outputs: Vec<Output> = euler.into_iter().take(3).collect();
        for name in ["rx_ee", "ry_ee", "rz_ee"] {
            outputs.push(Output { name: name.to_string(), expr: zero });
        }
        // Arm joints: their world axes; pose variables: the vertical times ∂heading/∂p_k;
        // steering angles: nothing (eq. (3)).
        let mut angular: Vec<[Id; 3]> = ee.joints.iter().map(|j| if j.revolute { j.axis } else { [zero; 3] }).collect();
        for p in &self.pose {
            let sym = match g.node(p.node) {
                crate::expr::Node::Sym(s) => *s,
                _ => unreachable!("pose variables are symbols"),
            };
            let rate = crate::expr::diff::partial(g, &[ee.base_heading], sym)[0];
            angular.push([zero, zero, rate]);
        }
        angular.extend(self.steering.iter().map(|_| [zero; 3]));
        let rotation = ee.rotation.unwrap_or([[zero; 3]; 3]);
        (outputs, Orientation { row: 3, rotation, angular })
    }

    fn geometric_task(&mut self, c: Cursor<'_>, kind: &str, ee: &EndEffector) -> Result<Vec<Output>> {
        let g = &mut self.graph;
        let [x, y, z] = ee.position;
        let out = |name: &str, expr| Output { name: name.to_string(), expr };
        let mut outputs = vec![out("x_ee", x), out("y_ee", y)];
        match (kind, ee.rotation) {
            ("planar_position", _) => {}
            ("planar_pose", _) => {
                let heading = match (ee.heading, ee.rotation) {
                    (Some(h), _) => h,
                    // The heading of the end effector's x axis in the plane.
                    (None, Some(r)) => g.atan2(r[1][0], r[0][0]),
                    (None, None) => unreachable!("an end effector has a heading or a rotation"),
                };
                outputs.push(out("heading_ee", heading));
            }
            (_, None) => {
                return Err(c.error(format!(
                    "task `{kind}` needs a spatial arm (kind `dh` or `urdf`); a planar arm stays in the plane"
                )));
            }
            ("spatial_position", Some(_)) => outputs.push(out("z_ee", z)),
            (_, Some(r)) => {
                outputs.push(out("z_ee", z));
                let yaw = g.atan2(r[1][0], r[0][0]);
                let (a, b) = (g.powi(r[0][0], 2), g.powi(r[1][0], 2));
                let s = g.add(a, b);
                let cos_pitch = g.call(Func::Sqrt, s);
                let minus = g.neg(r[2][0]);
                let pitch = g.atan2(minus, cos_pitch);
                let roll = g.atan2(r[2][1], r[2][2]);
                outputs.extend([out("yaw_ee", yaw), out("pitch_ee", pitch), out("roll_ee", roll)]);
            }
        }
        Ok(outputs)
    }
}
