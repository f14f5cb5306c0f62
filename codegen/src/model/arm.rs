//! Arms: the geometry of the end effector over q_m and the base pose.
//!
//! `planar` chains turn about the vertical in the plane of the base; `dh` chains are spatial
//! serial chains of revolute and prismatic joints in Denavit–Hartenberg parameters (standard
//! or modified), mounted at a pose on the base. The base frame sits on the ground plane at
//! (x, y, 0), turned by the heading about the vertical.

use super::json::Cursor;
use super::load::{Frame, Loader, PARAMS};
use crate::error::Result;
use crate::expr::{Func, Graph, Id};

/// The end effector in the world, as expressions of q.
pub(super) struct EndEffector {
    pub position: [Id; 3],
    /// World rotation matrix (rows), for spatial arms.
    pub rotation: Option<[[Id; 3]; 3]>,
    /// Heading in the plane, for planar arms: the sum of the angles (no atan2 needed).
    pub heading: Option<Id>,
    /// For spatial arms, each arm joint's axis and a point on it in the world: the geometric
    /// Jacobian's columns read off the chain instead of differentiated.
    pub joints: Vec<JointMotion>,
    /// The base frame's heading, whose rate turns the whole arm about the vertical.
    pub base_heading: Id,
}

/// One joint of a spatial chain, in the world.
#[derive(Clone, Copy, Debug)]
pub struct JointMotion {
    /// The joint's unit axis.
    pub axis: [Id; 3],
    /// A point on the axis (the joint frame's origin).
    pub origin: [Id; 3],
    /// Revolute (turns about the axis) or prismatic (slides along it).
    pub revolute: bool,
}

impl JointMotion {
    /// Its column of the geometric Jacobian at the end effector `p`: (linear, angular) =
    /// (a × (p − o), a) for a revolute joint, (a, 0) for a prismatic one.
    pub fn columns(&self, g: &mut Graph, p: [Id; 3]) -> ([Id; 3], [Id; 3]) {
        if !self.revolute {
            return (self.axis, [g.zero(); 3]);
        }
        let r: [Id; 3] = std::array::from_fn(|i| g.sub(p[i], self.origin[i]));
        let a = self.axis;
        let linear = std::array::from_fn(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let (x, y) = (g.mul(a[j], r[k]), g.mul(a[k], r[j]));
            g.sub(x, y)
        });
        (linear, a)
    }
}

impl EndEffector {
    /// The end effector of a spatial chain at `pose`, with its joints in the world.
    pub(super) fn spatial(pose: &Pose, joints: Vec<JointMotion>, frame: &Frame) -> EndEffector {
        // Rows of R from its columns.
        let rotation = std::array::from_fn(|i| std::array::from_fn(|j| pose.axes[j][i]));
        EndEffector {
            position: pose.origin,
            rotation: Some(rotation),
            heading: None,
            joints,
            base_heading: frame.heading,
        }
    }
}

impl Pose {
    /// The axis `axis` (components in this frame) in the parent's axes.
    pub fn world_axis(&self, g: &mut Graph, axis: [f64; 3]) -> [Id; 3] {
        let a = axis.map(|x| g.constant(x));
        self.vector(g, a)
    }
}

/// A frame in the world: the columns of its rotation and its origin.
#[derive(Clone, Copy)]
pub(super) struct Pose {
    pub axes: [[Id; 3]; 3],
    pub origin: [Id; 3],
    /// The last turn about one of the frame's own axes, while the axes are still its result.
    turn: Option<Turn>,
}

/// A turn by `angle` about the frame's own axis `axis`, which took the axes from `before` to
/// `after`. A turn about the same axis next (a base's heading and an arm's first joint about
/// the vertical, a joint and the fixed yaw of the tool after it) turns `before` by the sum of
/// the two angles instead: one sine–cosine pair and no product of two rotations (6 operations
/// for the Panda's heading and first joint, 17 for its last joint and the hand's −π/4).
#[derive(Clone, Copy)]
struct Turn {
    axis: usize,
    angle: Id,
    before: [[Id; 3]; 3],
    after: [[Id; 3]; 3],
}

/// A constant angle as the one in (−π, π] with its cos and sin: added to a variable one, a
/// constant as large as 1e17 (an f64 without fraction) would round the variable away.
fn principal(g: &mut Graph, angle: Id) -> Id {
    match g.as_const(angle) {
        Some(a) if a.abs() > std::f64::consts::PI => g.constant(a.sin().atan2(a.cos())),
        _ => angle,
    }
}

/// Whether `angle` is a constant multiple of π/2, whose rotation costs no operation (its cos
/// and sin are 0 and ±1), so that adding it to another angle would only cost.
fn quarter_turn(g: &Graph, angle: Id) -> bool {
    g.as_const(angle).and_then(quarter_turns).is_some()
}

/// Largest number of quarter turns an angle may have to be snapped to one: beyond it an f64
/// has no fraction left to compare (at 2^10 quarter turns its spacing is 2e-13 of a turn).
pub const MAX_QUARTER_TURNS: f64 = 1024.0;

/// `Some(k)` if `angle` is k·π/2 within 1e-12 of a quarter turn and |k| ≤
/// [`MAX_QUARTER_TURNS`]; a larger angle is applied as written.
pub(super) fn quarter_turns(angle: f64) -> Option<i64> {
    let quarter = angle / std::f64::consts::FRAC_PI_2;
    (quarter.abs() <= MAX_QUARTER_TURNS && (quarter - quarter.round()).abs() < 1e-12).then(|| quarter.round() as i64)
}

/// cos and sin of an angle; at constant multiples of π/2 exactly 0 and ±1, so that a twist
/// α = π/2 written in decimals leaves no 6e-17 terms in the generated code.
pub(super) fn cos_sin(g: &mut Graph, angle: Id) -> (Id, Id) {
    if let Some(v) = g.as_const(angle) {
        if let Some(k) = quarter_turns(v) {
            let (c, s) = match k.rem_euclid(4) {
                0 => (1.0, 0.0),
                1 => (0.0, 1.0),
                2 => (-1.0, 0.0),
                _ => (0.0, -1.0),
            };
            return (g.constant(c), g.constant(s));
        }
    }
    (g.call(Func::Cos, angle), g.call(Func::Sin, angle))
}

fn combine(g: &mut Graph, a: [Id; 3], ka: Id, b: [Id; 3], kb: Id) -> [Id; 3] {
    std::array::from_fn(|i| {
        let (x, y) = (g.mul(a[i], ka), g.mul(b[i], kb));
        g.add(x, y)
    })
}

impl Pose {
    /// The base frame in the world: at (x, y, 0) on the ground, turned by the heading.
    pub fn base(g: &mut Graph, frame: &Frame) -> Pose {
        let (zero, one) = (g.zero(), g.one());
        let world = Pose::new([[one, zero, zero], [zero, one, zero], [zero, zero, one]], [frame.x, frame.y, zero]);
        world.rotate(g, 2, frame.heading)
    }

    /// A chain's mount in the world: the base frame, then `mount` [x, y, z] and `rpy`
    /// [roll, pitch, yaw] in it.
    pub fn mounted(g: &mut Graph, frame: &Frame, mount: Option<[Id; 3]>, rpy: Option<[Id; 3]>) -> Pose {
        let mut pose = Pose::base(g, frame);
        if let Some(m) = mount {
            pose = pose.offset(g, m);
        }
        if let Some(rpy) = rpy {
            pose = pose.rpy(g, rpy);
        }
        pose
    }

    /// The frame with these axes (columns) and origin.
    pub fn new(axes: [[Id; 3]; 3], origin: [Id; 3]) -> Pose {
        Pose { axes, origin, turn: None }
    }

    /// `inner`, a frame given in this frame's axes, in this frame's parent: this ∘ inner.
    pub fn compose(&self, g: &mut Graph, inner: &Pose) -> Pose {
        let axes = inner.axes.map(|column| self.vector(g, column));
        Pose { axes, origin: self.point(g, inner.origin), turn: self.turn }
    }

    /// This frame moved to its point `p`, its axes as they are.
    pub fn moved_to(self, g: &mut Graph, p: [Id; 3]) -> Pose {
        Pose { origin: self.point(g, p), ..self }
    }

    /// The point `p` of this frame in its parent.
    pub fn point(&self, g: &mut Graph, p: [Id; 3]) -> [Id; 3] {
        let v = self.vector(g, p);
        std::array::from_fn(|e| g.add(self.origin[e], v[e]))
    }

    /// A vector with components `v` in this frame's axes, in the parent's: Σ_i v_i axis_i.
    fn vector(&self, g: &mut Graph, v: [Id; 3]) -> [Id; 3] {
        std::array::from_fn(|e| {
            let mut acc = g.zero();
            for (axis, &vi) in self.axes.iter().zip(&v) {
                let term = g.mul(axis[e], vi);
                acc = g.add(acc, term);
            }
            acc
        })
    }

    /// Rotation about the frame's own axis `k` (0 = x, 1 = y, 2 = z); right after another
    /// turn about the same axis, one turn by the sum of the two angles ([`Turn`]).
    pub fn rotate(self, g: &mut Graph, k: usize, angle: Id) -> Pose {
        if let Some(turn) = self.turn.filter(|t| t.axis == k && t.after == self.axes && !quarter_turn(g, angle)) {
            let sum = {
                let (a, b) = (principal(g, turn.angle), principal(g, angle));
                g.add(a, b)
            };
            let (c, s) = cos_sin(g, sum);
            let mut pose = Pose { axes: turn.before, ..self }.rotate_cs(g, k, c, s);
            pose.turn = Some(Turn { angle: sum, after: pose.axes, ..turn });
            return pose;
        }
        let (c, s) = cos_sin(g, angle);
        let before = self.axes;
        let mut pose = self.rotate_cs(g, k, c, s);
        // A turn by a whole number of turns leaves the axes, and the turn before, as they were.
        if pose.axes != before {
            pose.turn = (!quarter_turn(g, angle)).then_some(Turn { axis: k, angle, before, after: pose.axes });
        }
        pose
    }

    fn rotate_cs(mut self, g: &mut Graph, k: usize, c: Id, s: Id) -> Pose {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let ms = g.neg(s);
        let (ai, aj) = (self.axes[i], self.axes[j]);
        self.axes[i] = combine(g, ai, c, aj, s);
        self.axes[j] = combine(g, ai, ms, aj, c);
        self
    }

    /// R = Rz(yaw) Ry(pitch) Rx(roll) in the frame's own axes (URDF's and our mounts' rpy).
    pub fn rpy(self, g: &mut Graph, [roll, pitch, yaw]: [Id; 3]) -> Pose {
        self.rotate(g, 2, yaw).rotate(g, 1, pitch).rotate(g, 0, roll)
    }

    /// Rotation by `angle` about the unit vector `axis` of the frame. About ±x, ±y, ±z it is
    /// [`Pose::rotate`]; otherwise Rodrigues' R = c I + s \[a\]× + (1 − c) a aᵀ.
    pub fn rotate_about(mut self, g: &mut Graph, axis: [f64; 3], angle: Id) -> Pose {
        if let Some((k, sign)) = coordinate_axis(axis) {
            let angle = if sign < 0.0 { g.neg(angle) } else { angle };
            return self.rotate(g, k, angle);
        }
        let (c, s) = cos_sin(g, angle);
        let one = g.one();
        let omc = g.sub(one, c);
        let a = axis;
        let cross = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
        let r: [[Id; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let (outer, skew) = (g.constant(a[i] * a[j]), g.constant(cross[i][j]));
                let (t1, t2) = (g.mul(omc, outer), g.mul(s, skew));
                let sum = g.add(t1, t2);
                if i == j {
                    g.add(c, sum)
                } else {
                    sum
                }
            })
        });
        let old = self.axes;
        self.turn = None;
        for (j, column) in self.axes.iter_mut().enumerate() {
            *column = std::array::from_fn(|e| {
                let mut acc = g.zero();
                for (i, row) in r.iter().enumerate() {
                    let term = g.mul(old[i][e], row[j]);
                    acc = g.add(acc, term);
                }
                acc
            });
        }
        self
    }

    /// Translation along the frame's own axis `k`.
    pub fn translate(mut self, g: &mut Graph, k: usize, distance: Id) -> Pose {
        for i in 0..3 {
            let d = g.mul(self.axes[k][i], distance);
            self.origin[i] = g.add(self.origin[i], d);
        }
        self
    }

    /// Translation by `distance` along the unit vector `axis` of the frame.
    pub fn translate_along(self, g: &mut Graph, axis: [f64; 3], distance: Id) -> Pose {
        let mut pose = self;
        for (k, &a) in axis.iter().enumerate() {
            if a != 0.0 {
                let ka = g.constant(a);
                let d = g.mul(ka, distance);
                pose = pose.translate(g, k, d);
            }
        }
        pose
    }

    /// Translation by constant offsets along the frame's own axes.
    pub fn offset(self, g: &mut Graph, xyz: [Id; 3]) -> Pose {
        let mut pose = self;
        for (k, &d) in xyz.iter().enumerate() {
            pose = pose.translate(g, k, d);
        }
        pose
    }
}

/// (k, ±1) when `axis` is ±e_k exactly.
fn coordinate_axis(axis: [f64; 3]) -> Option<(usize, f64)> {
    let k = axis.iter().position(|&a| a == 1.0 || a == -1.0)?;
    let others_zero = (0..3).filter(|&i| i != k).all(|i| axis[i] == 0.0);
    others_zero.then_some((k, axis[k]))
}

impl Loader<'_> {
    /// The end effector of a `planar`, `dh` or `urdf` arm (none for `custom`).
    pub(super) fn arm_geometry(&mut self, c: Cursor<'_>, frame: Option<&Frame>) -> Result<Option<EndEffector>> {
        let kind = c.field("kind", |k| k.str().map(str::to_string))?;
        if kind == "custom" {
            return Ok(None);
        }
        let Some(frame) = frame else {
            return Err(
                c.error(format!("a {kind} arm needs a base with a body frame (custom bases: give `base.frame`)"))
            );
        };
        if kind == "dh" {
            return self.dh_arm(c, frame).map(Some);
        }
        if kind == "urdf" {
            return self.urdf_arm(c, frame).map(Some);
        }
        self.planar_arm(c, frame).map(Some)
    }

    fn planar_arm(&mut self, c: Cursor<'_>, frame: &Frame) -> Result<EndEffector> {
        let mount = c.optional("mount", |m| self.exprs(m, PARAMS, "the mount point [x, y] in the base frame"))?;
        let mount = mount.unwrap_or_else(|| [self.graph.zero(), self.graph.zero()]);
        let mount_angle = c.optional("mount_angle", |a| self.expr(a, PARAMS))?.unwrap_or_else(|| self.graph.zero());
        let lengths = c.field("joints", |j| {
            j.each(|joint| {
                joint.field("length", |l| {
                    let id = self.expr(l, PARAMS)?;
                    let v = self.param_value(id);
                    if v >= 0.0 {
                        Ok(id)
                    } else {
                        Err(l.error(format!(
                            "a link length must not be negative, is {v} at the model's parameter values"
                        )))
                    }
                })
            })
        })?;

        // Point in the base frame: mount + Σ ℓ_k (cos α_k, sin α_k), α_k = mount angle + θ_1 + … + θ_k.
        let g = &mut self.graph;
        let (ct, st) = (g.call(Func::Cos, frame.heading), g.call(Func::Sin, frame.heading));
        // A point of the base frame in the world plane: (x, y) + R(θ) (px, py).
        let world = |g: &mut Graph, px: Id, py: Id| {
            let (a, b) = (g.mul(ct, px), g.mul(st, py));
            let rx = g.sub(a, b);
            let (a, b) = (g.mul(st, px), g.mul(ct, py));
            let ry = g.add(a, b);
            [g.add(frame.x, rx), g.add(frame.y, ry)]
        };
        let mut angle = mount_angle;
        let mut links_xy = Vec::with_capacity(lengths.len());
        for (joint, &length) in self.arm.iter().zip(&lengths) {
            angle = g.add(angle, joint.node);
            let (ca, sa) = (g.call(Func::Cos, angle), g.call(Func::Sin, angle));
            links_xy.push((g.mul(length, ca), g.mul(length, sa)));
        }
        // The joints, for drawing: prefix sums from the mount.
        let (mut px, mut py) = (mount[0], mount[1]);
        let mut links = vec![world(g, px, py)];
        for &(dx, dy) in &links_xy {
            px = g.add(px, dx);
            py = g.add(py, dy);
            links.push(world(g, px, py));
        }
        // The end effector as suffix sums from the tip, ℓ_k (cos α_k, sin α_k) + S_(k+1): every
        // α_k depends on θ_1 … θ_k, so ∂/∂θ_k keeps exactly the suffix S_k, and the suffixes of
        // all k are shared. Summed from the mount instead, each ∂/∂θ_k rebuilds its own
        // partial sum and J_m grows as n².
        let (mut sx, mut sy) = (g.zero(), g.zero());
        for &(dx, dy) in links_xy.iter().rev() {
            sx = g.add(dx, sx);
            sy = g.add(dy, sy);
        }
        let (ex, ey) = (g.add(mount[0], sx), g.add(mount[1], sy));
        let [x, y] = world(g, ex, ey);
        let heading = g.add(frame.heading, angle);
        self.sketch.links = links;
        Ok(EndEffector {
            position: [x, y, g.zero()],
            rotation: None,
            heading: Some(heading),
            joints: Vec::new(),
            base_heading: frame.heading,
        })
    }

    /// A Denavit–Hartenberg chain. Standard: A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i);
    /// modified (Craig): A_i = Rx(α_i) Tx(a_i) Rz(θ_i) Tz(d_i). A revolute joint adds its
    /// variable to θ_i, a prismatic one to d_i. The mount is `[x, y, z]` in the base frame
    /// and `mount_rpy` = (roll, pitch, yaw): R = Rz(yaw) Ry(pitch) Rx(roll); the end effector
    /// is at `tool` = [x, y, z] in the last frame.
    fn dh_arm(&mut self, c: Cursor<'_>, frame: &Frame) -> Result<EndEffector> {
        let modified = c.optional("convention", |k| match k.str()? {
            "standard" => Ok(false),
            "modified" => Ok(true),
            other => Err(k.error(format!("unknown convention `{other}` (expected `standard` or `modified`)"))),
        })?;
        let modified = modified.unwrap_or(false);
        let mount: Option<[Id; 3]> =
            c.optional("mount", |m| self.exprs(m, PARAMS, "the mount point [x, y, z] in the base frame"))?;
        let rpy = c.optional("mount_rpy", |m| self.exprs(m, PARAMS, "[roll, pitch, yaw] of the mount"))?;
        let tool =
            c.optional("tool", |m| self.exprs(m, PARAMS, "the tool point [x, y, z] in the last joint's frame"))?;
        let tool = tool.unwrap_or_else(|| [self.graph.zero(); 3]);
        struct Row {
            prismatic: bool,
            a: Id,
            alpha: Id,
            d: Id,
            theta: Id,
        }
        let rows = c.field("joints", |j| {
            j.each(|joint| {
                let prismatic = joint
                    .optional("type", |t| match t.str()? {
                        "revolute" => Ok(false),
                        "prismatic" => Ok(true),
                        other => {
                            Err(t.error(format!("unknown joint type `{other}` (expected `revolute` or `prismatic`)")))
                        }
                    })?
                    .unwrap_or(false);
                let mut value = |key: &str| -> Result<Id> {
                    Ok(joint.optional(key, |v| self.expr(v, PARAMS))?.unwrap_or_else(|| self.graph.zero()))
                };
                Ok(Row { prismatic, a: value("a")?, alpha: value("alpha")?, d: value("d")?, theta: value("theta")? })
            })
        })?;

        let g = &mut self.graph;
        let mut pose = Pose::mounted(g, frame, mount, rpy);
        let planar = |p: &Pose| p.origin;
        let mut links = vec![planar(&pose)];
        let mut motions = Vec::with_capacity(rows.len());
        for (row, joint) in rows.iter().zip(&self.arm) {
            // The joint turns about (or slides along) the z axis of the frame where θ_i and
            // d_i apply.
            let z_axis = |p: &Pose| JointMotion { axis: p.axes[2], origin: p.origin, revolute: !row.prismatic };
            if !modified {
                motions.push(z_axis(&pose));
            }
            let (theta, d) = if row.prismatic {
                (row.theta, g.add(row.d, joint.node))
            } else {
                (g.add(row.theta, joint.node), row.d)
            };
            pose = if modified {
                let turned = pose.rotate(g, 0, row.alpha).translate(g, 0, row.a);
                motions.push(z_axis(&turned));
                turned.rotate(g, 2, theta).translate(g, 2, d)
            } else {
                pose.rotate(g, 2, theta).translate(g, 2, d).translate(g, 0, row.a).rotate(g, 0, row.alpha)
            };
            links.push(planar(&pose));
        }
        // The end effector sits at `tool` in the last frame (default its origin).
        for (k, &d) in tool.iter().enumerate() {
            pose = pose.translate(g, k, d);
        }
        if tool.iter().any(|&d| g.as_const(d) != Some(0.0)) {
            links.push(planar(&pose));
        }
        self.sketch.set_spatial_links(&links);
        Ok(EndEffector::spatial(&pose, motions, frame))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{Node, Sym, SymKind};

    /// The calls of sin and cos in the axes of `pose`, by their angles' nodes.
    fn angles(g: &Graph, pose: &Pose) -> Vec<Id> {
        let roots: Vec<Id> = pose.axes.iter().flatten().copied().collect();
        let mut angles: Vec<Id> = g
            .cone(&roots)
            .into_iter()
            .filter_map(|id| match *g.node(id) {
                Node::Call(Func::Sin | Func::Cos, a) => Some(a),
                _ => None,
            })
            .collect();
        angles.sort_by_key(|a| a.index());
        angles.dedup();
        angles
    }

    fn world(g: &mut Graph) -> Pose {
        let (zero, one) = (g.zero(), g.one());
        Pose::new([[one, zero, zero], [zero, one, zero], [zero, zero, one]], [zero; 3])
    }

    #[test]
    fn two_turns_about_one_axis_are_one_turn_by_the_sum() {
        let mut g = Graph::new();
        let (a, b) = (g.declare("a", SymKind::Config(0)), g.declare("b", SymKind::Config(1)));
        let d = g.constant(0.25);
        let w = world(&mut g);
        // A translation between them moves the origin, not the axes: still one turn.
        let pose = w.rotate(&mut g, 2, a).translate(&mut g, 0, d).rotate(&mut g, 2, b);
        let sum = g.add(a, b);
        assert_eq!(angles(&g, &pose), vec![sum]);
        // A quarter turn about another axis in between keeps them apart.
        let quarter = g.constant(std::f64::consts::FRAC_PI_2);
        let w = world(&mut g);
        let apart = w.rotate(&mut g, 2, a).rotate(&mut g, 0, quarter).rotate(&mut g, 2, b);
        assert_eq!(angles(&g, &apart), vec![a, b]);
        // A quarter turn about the same axis costs nothing and is not added to the angle.
        let w = world(&mut g);
        let quarter_after = w.rotate(&mut g, 2, a).rotate(&mut g, 2, quarter);
        assert_eq!(angles(&g, &quarter_after), vec![a]);
    }

    #[test]
    fn the_merged_turn_is_the_product_of_the_two() {
        let mut g = Graph::new();
        let (a, b) = (g.declare("a", SymKind::Config(0)), g.declare("b", SymKind::Config(1)));
        let huge = g.constant(1e17);
        let w = world(&mut g);
        // About -y the angle is negated; 1e17 is added as the angle in (−π, π] of its cos and sin.
        let merged = w.rotate(&mut g, 1, a).rotate_about(&mut g, [0.0, -1.0, 0.0], b).rotate(&mut g, 1, huge);
        assert_eq!(angles(&g, &merged).len(), 1, "one sine–cosine pair");
        let ry = |t: f64| [[t.cos(), 0.0, t.sin()], [0.0, 1.0, 0.0], [-t.sin(), 0.0, t.cos()]];
        let product = |x: [[f64; 3]; 3], y: [[f64; 3]; 3]| -> [[f64; 3]; 3] {
            std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| x[i][k] * y[k][j]).sum()))
        };
        let roots: Vec<Id> = merged.axes.iter().flatten().copied().collect();
        for (va, vb) in [(0.3, -1.2), (2.9, 2.5), (-0.01, 0.7)] {
            let expected = product(product(ry(va), ry(-vb)), ry(1e17));
            let values = crate::expr::eval::eval(&g, &roots, &|s: Sym| if s.0 == 0 { va } else { vb });
            for (n, value) in values.iter().enumerate() {
                let (j, i) = (n / 3, n % 3);
                assert!((value - expected[i][j]).abs() < 1e-14, "R[{i}][{j}] = {value}, not {}", expected[i][j]);
            }
        }
    }
}
