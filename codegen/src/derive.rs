//! Stage 2: the paper's objects, derived symbolically from a [`Robot`].
//!
//! Notation follows the paper: t = f(q_m, p), J_m = ∂f/∂q_m, J_p = ∂f/∂p, J̄ = (J_m  J_p G_p),
//! and eq. (9): ẗ = A(q, u_p) (u̇_m, u̇_p, u_φ) + b(q, u_m, u_p). Rather than copying (9), A's
//! steering block and b are derived from v(q, u_m, u_p) = J̄ (u_m, u_p), the task velocity:
//! ẗ = J̄ (u̇_m, u̇_p) + Σ_j ∂v/∂φ_j u_φj + Σ_k ∂v/∂q_m,k u_m,k + Σ_k ∂v/∂p_k (G_p u_p)_k,
//! so A = (J̄  ∂v/∂φ) and b is the derivative of v along (u_m, G_p u_p, 0).

use std::collections::HashMap;

use crate::expr::diff::{directional, gradient, partial};
use crate::expr::eval::eval_cone;
use crate::expr::subst::substitute;
use crate::expr::{Func, Graph, Id, Node, Sym};
use crate::model::{Robot, WheelAngle};

/// A dense matrix of expressions, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Mat {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Entries, row by row.
    pub data: Vec<Id>,
}

impl Mat {
    /// A rows × cols matrix with entry (i, j) = f(i, j).
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> Id) -> Mat {
        let data = (0..rows).flat_map(|i| (0..cols).map(move |j| (i, j))).map(|(i, j)| f(i, j)).collect();
        Mat { rows, cols, data }
    }

    /// Entry (i, j).
    pub fn at(&self, i: usize, j: usize) -> Id {
        self.data[i * self.cols + j]
    }
}

/// Every object the generated module exposes.
#[derive(Clone, Debug)]
pub struct Objects {
    /// t = f(q_m, p), σ_t; for a geometric pose the rotation rows are zero placeholders and
    /// `pose` holds the expressions the generated `f` is made of.
    pub f: Vec<Id>,
    /// A geometric pose's position (3) and rotation matrix by rows (9): the generated `f`
    /// returns the position and the rotation vector of that matrix.
    pub pose: Option<Vec<Id>>,
    /// J_m = ∂f/∂q_m, σ_t × μ_m.
    pub jm: Mat,
    /// J_p = ∂f/∂p, σ_t × ν_p.
    pub jp: Mat,
    /// G_p(q_b), ν_p × μ_p.
    pub gp: Mat,
    /// J_p G_p, σ_t × μ_p.
    pub jpgp: Mat,
    /// J̄ = (J_m  J_p G_p), σ_t × (μ_m + μ_p).
    pub jbar: Mat,
    /// ∂G_p/∂φ_j for each steering angle, ν_p × μ_p each.
    pub dgp_dphi: Vec<Mat>,
    /// Steering block of A: column j is J_p (∂G_p/∂φ_j) u_p, σ_t × μ_φ.
    pub a_phi: Mat,
    /// A(q, u_p) = (J̄  A_φ), σ_t × μ_u.
    pub a: Mat,
    /// b(q, u_m, u_p), σ_t.
    pub b: Vec<Id>,
    /// H = sqrt(|det J̄ J̄ᵀ|) (the absolute value only absorbs rounding).
    pub h: Id,
    /// ∇_q H, ν_q.
    pub grad_h: Vec<Id>,
    /// The bounded manipulability H̃ = sqrt(det J̃ J̃ᵀ), J̃ = (J_m  J_p G̃_p), where each
    /// column of G̃_p is that of G_p divided by its Euclidean norm: bounded where G_p has a
    /// pole (docs/limits.md).
    pub h_bounded: Id,
    /// ∇_q H̃, ν_q.
    pub grad_h_bounded: Vec<Id>,
    /// H and ∇H as the fused `gradient_terms` computes them: at the pose or at p = 0,
    /// whichever shares more with f, J_m, J_p G_p and G_p there (the same values).
    pub fused_h: (Id, Vec<Id>),
    /// H̃ and ∇H̃ as the fused `bounded_gradient_terms` computes them.
    pub fused_h_bounded: (Id, Vec<Id>),
    /// Each wheel's orientation w.r.t. the body axis, over q and u_p (built-in bases).
    pub wheel_angles: Vec<Id>,
    /// Each wheel's rolling speed along its orientation, over q and u_p.
    pub wheel_speeds: Vec<Id>,
    /// Each wheel's rotation rate s_i / r_i, where every built wheel has a radius.
    pub wheel_rates: Option<Vec<Id>>,
    /// Each wheel's steering rate β̇_i over q, u_φ (u_p and u̇_p for one that follows the motion).
    pub steering_rates: Vec<Id>,
    /// Each castor's swivel rate ψ̇ over q, ψ and u_p.
    pub castor_rates: Vec<Id>,
    /// Each castor's rim speed over q, ψ and u_p.
    pub castor_speeds: Vec<Id>,
    /// The base's distance from a pole of G_p (1 where the kind does not know it).
    pub base_singularity: Id,
}

fn sym_of(g: &Graph, node: Id) -> Sym {
    match g.node(node) {
        Node::Sym(s) => *s,
        // The loader declares every variable with `Graph::declare`, which returns a symbol node.
        other => unreachable!("model variables are symbols, found {other:?}"),
    }
}

fn jacobian(g: &mut Graph, f: &[Id], vars: &[Id]) -> Mat {
    let columns: Vec<Vec<Id>> = vars.iter().map(|&v| partial(g, f, sym_of(g, v))).collect();
    Mat::from_fn(f.len(), vars.len(), |i, j| columns[j][i])
}

fn product(g: &mut Graph, a: &Mat, b: &Mat) -> Mat {
    // Internal invariant: every product below is of matrices whose shapes come from the
    // model's dimensions (σ_t × ν_p times ν_p × μ_p, …).
    assert_eq!(a.cols, b.rows, "matrix product shapes");
    let mut data = Vec::with_capacity(a.rows * b.cols);
    for i in 0..a.rows {
        for j in 0..b.cols {
            let mut acc = g.zero();
            for k in 0..a.cols {
                let t = g.mul(a.at(i, k), b.at(k, j));
                acc = g.add(acc, t);
            }
            data.push(acc);
        }
    }
    Mat { rows: a.rows, cols: b.cols, data }
}

fn hcat(parts: &[&Mat]) -> Mat {
    let rows = parts[0].rows;
    let cols = parts.iter().map(|m| m.cols).sum();
    let mut data = Vec::with_capacity(rows * cols);
    for i in 0..rows {
        for m in parts {
            data.extend((0..m.cols).map(|j| m.at(i, j)));
        }
    }
    Mat { rows, cols, data }
}

/// Determinant by Laplace expansion along rows, memoised over column subsets so that
/// every minor is built once (2^n minors instead of n! terms).
fn determinant(g: &mut Graph, m: &Mat) -> Id {
    // Internal invariants: J̄ J̄ᵀ is square, and the loader refuses σ_t > MAX_TASK (12).
    assert_eq!(m.rows, m.cols, "determinant of a square matrix");
    assert!(m.rows <= crate::model::load::MAX_TASK, "symbolic determinant limited to MAX_TASK rows");
    fn minor(g: &mut Graph, m: &Mat, row: usize, cols: u32, memo: &mut HashMap<u32, Id>) -> Id {
        if row == m.rows {
            return g.one();
        }
        if let Some(&d) = memo.get(&cols) {
            return d;
        }
        let mut acc = g.zero();
        let mut sign = 1.0;
        for j in 0..m.cols {
            if cols & (1 << j) == 0 {
                continue;
            }
            let sub = minor(g, m, row + 1, cols & !(1 << j), memo);
            let term = g.mul(m.at(row, j), sub);
            acc = if sign > 0.0 { g.add(acc, term) } else { g.sub(acc, term) };
            sign = -sign;
        }
        memo.insert(cols, acc);
        acc
    }
    minor(g, m, 0, (1u32 << m.cols) - 1, &mut HashMap::new())
}

/// Derives every object of the paper for `robot`, adding the expressions to its graph.
pub fn derive(robot: &mut Robot) -> Objects {
    let dims = robot.dims();
    let arm: Vec<Id> = robot.arm.iter().map(|v| v.node).collect();
    let pose: Vec<Id> = robot.pose.iter().map(|v| v.node).collect();
    let steering: Vec<Id> = robot.steering.iter().map(|v| v.node).collect();
    let config: Vec<Id> = robot.configuration().map(|v| v.node).collect();
    let u_m: Vec<Id> = robot.arm_inputs.iter().map(|v| v.node).collect();
    let u_p: Vec<Id> = robot.drive_inputs.iter().map(|v| v.node).collect();
    let f: Vec<Id> = robot.task.iter().map(|o| o.expr).collect();
    let gp_columns = robot.gp_columns.clone();
    let orientation = robot.orientation.clone();
    let position_columns = robot.position_columns.clone();
    let g = &mut robot.graph;

    let mut jm = jacobian(g, &f, &arm);
    // The position rows read off the chain where that is smaller (and equal, as checked at
    // random configurations): a × (p − o) per revolute joint is linear in the chain's length,
    // the derivative of the position quadratic.
    if let Some(columns) = &position_columns {
        let mut chain = jm.clone();
        for (k, column) in columns.iter().enumerate() {
            for (i, &x) in column.iter().enumerate() {
                chain.data[i * chain.cols + k] = x;
            }
        }
        let params: Vec<f64> = robot.params.iter().map(|p| p.value).collect();
        let pairs: Vec<(Id, Id)> = (0..3 * jm.cols).map(|k| (jm.data[k], chain.data[k])).collect();
        let same = invariants(g, &pairs, &params).into_iter().all(|s| s);
        let size = |m: &Mat| g.cone(&m.data[..3 * m.cols]).len();
        if same && size(&chain) < size(&jm) {
            jm = chain;
        }
    }
    let mut jp = jacobian(g, &f, &pose);
    // A geometric pose's angular rows: ω's column of each variable, read off the chain.
    if let Some(o) = &orientation {
        for (k, w) in o.angular.iter().enumerate() {
            for (i, &x) in w.iter().enumerate() {
                let row = o.row + i;
                if k < dims.nm {
                    jm.data[row * jm.cols + k] = x;
                } else if k < dims.nm + dims.np {
                    jp.data[row * jp.cols + k - dims.nm] = x;
                }
            }
        }
    }
    let gp = Mat::from_fn(dims.np, dims.mp, |i, j| gp_columns[j][i]);
    let jpgp = product(g, &jp, &gp);
    let jbar = hcat(&[&jm, &jpgp]);

    let dgp_dphi: Vec<Mat> = steering
        .iter()
        .map(|&phi| {
            let s = sym_of(g, phi);
            let d = partial(g, &gp.data, s);
            Mat { rows: gp.rows, cols: gp.cols, data: d }
        })
        .collect();

    // v = J̄ (u_m, u_p): the task velocity, whose time derivative gives A and b.
    let ubar: Vec<Id> = u_m.iter().chain(&u_p).copied().collect();
    let ubar = Mat { rows: ubar.len(), cols: 1, data: ubar };
    let v = product(g, &jbar, &ubar).data;
    let a_phi = jacobian(g, &v, &steering);
    let u_p_mat = Mat { rows: u_p.len(), cols: 1, data: u_p.clone() };
    let pose_rate = product(g, &gp, &u_p_mat).data;
    let seeds: Vec<(Sym, Id)> =
        arm.iter().zip(&u_m).chain(pose.iter().zip(&pose_rate)).map(|(&q, &rate)| (sym_of(g, q), rate)).collect();
    let b = directional(g, &v, &seeds);

    let params: Vec<f64> = robot.params.iter().map(|p| p.value).collect();
    let syms: Vec<Sym> = config.iter().map(|&q| sym_of(g, q)).collect();
    let pose_syms: Vec<Sym> = pose.iter().map(|&p| sym_of(g, p)).collect();
    let at_origin: HashMap<Sym, Id> = pose_syms.iter().map(|&s| (s, g.zero())).collect();
    let mut memo = Manipulability::default();
    // The fused gradient terms judge the body-frame forms with G_p and H built at p = 0.
    let gradient_parts = {
        // H at the pose first, as below: the same nodes in the same order, so that ties in
        // the graph's canonical order of operands do not move.
        memo.of(g, &jbar, &syms);
        let jbar0 = substitute(g, &jbar.data, &at_origin);
        let (h0, grad0) = memo.of(g, &Mat { data: jbar0, ..jbar.clone() }, &syms);
        let mut parts = gp.data.clone();
        parts.push(h0);
        parts.extend(grad0);
        parts
    };
    let body = BodyFrame::new(g, &pose, &at_origin, &params, orientation.as_ref().map(|o| o.row));
    // The task map as the generated `f` computes it: for a geometric pose, the position and R.
    let task_value = match &orientation {
        Some(o) => f[..o.row].iter().chain(o.rotation.iter().flatten()).copied().collect(),
        None => f.clone(),
    };
    let [task_value, jm, jpgp, a_phi, b] = body.choose(
        g,
        [
            Mat { rows: task_value.len(), cols: 1, data: task_value },
            jm,
            jpgp,
            a_phi,
            Mat { rows: b.len(), cols: 1, data: b },
        ],
        &gradient_parts,
    );
    let (f, pose_value) = match &orientation {
        Some(o) => {
            let mut f = task_value.data[..o.row].to_vec();
            f.extend([g.zero(); 3]);
            (f, Some(task_value.data))
        }
        None => (task_value.data, None),
    };
    let b = b.data;
    let jbar = hcat(&[&jm, &jpgp]);
    let a = hcat(&[&jbar, &a_phi]);

    // A rigid motion of the whole robot leaves the manipulability unchanged for the built-in
    // tasks (J̄ turns with the base): then H is built at the pose p = 0, where the base's
    // trigonometry folds away and ∂H/∂p is exactly zero. Whether it holds (a custom task
    // may not) is checked numerically at random configurations.
    let pose_free = |g: &mut Graph, m: &Mat| {
        let data = substitute(g, &m.data, &at_origin);
        Mat { rows: m.rows, cols: m.cols, data }
    };
    // The fused function computes J̄ at the pose anyway: there H at the pose may share more.
    let mut shared: Vec<Id> = f.iter().chain(&jm.data).chain(&jpgp.data).chain(&gp.data).copied().collect();
    let smaller = |g: &Graph, shared: &[Id], a: (Id, Vec<Id>), b: (Id, Vec<Id>)| {
        let size = |x: &(Id, Vec<Id>)| {
            let mut all = shared.to_vec();
            all.push(x.0);
            all.extend(&x.1);
            g.cone(&all).len()
        };
        if size(&b) < size(&a) {
            b
        } else {
            a
        }
    };
    let ((h, grad_h), fused_h) = {
        let at_pose = memo.of(g, &jbar, &syms);
        let jbar0 = pose_free(g, &jbar);
        let origin = memo.of(g, &jbar0, &syms);
        if invariant(g, at_pose.0, origin.0, &params) {
            let fused = smaller(g, &shared, origin.clone(), at_pose);
            (origin, fused)
        } else {
            (at_pose.clone(), at_pose)
        }
    };
    // G_p with unit columns: the base's motion per unit of its own speed, finite everywhere.
    let unit_gp = Mat::from_fn(gp.rows, gp.cols, |_, _| g.zero());
    let mut unit_gp = unit_gp;
    for j in 0..gp.cols {
        let mut norm2 = g.zero();
        for i in 0..gp.rows {
            let sq = g.powi(gp.at(i, j), 2);
            norm2 = g.add(norm2, sq);
        }
        let norm = g.call(Func::Sqrt, norm2);
        for i in 0..gp.rows {
            unit_gp.data[i * gp.cols + j] = g.div(gp.at(i, j), norm);
        }
    }
    let jp_unit = product(g, &jp, &unit_gp);
    let jbar_unit = hcat(&[&jm, &jp_unit]);
    let ((h_bounded, grad_h_bounded), fused_h_bounded) = {
        let at_pose = memo.of(g, &jbar_unit, &syms);
        let unit0 = pose_free(g, &jbar_unit);
        let origin = memo.of(g, &unit0, &syms);
        if invariant(g, at_pose.0, origin.0, &params) {
            shared.extend(&jp_unit.data);
            let fused = smaller(g, &shared, origin.clone(), at_pose);
            (origin, fused)
        } else {
            (at_pose.clone(), at_pose)
        }
    };

    let (wheel_angles, wheel_speeds): (Vec<Id>, Vec<Id>) =
        robot.wheels.iter().map(|w| wheel_commands(g, w, &u_p)).unzip();
    let per_radius = |g: &mut Graph, speeds: &[Id], radii: Vec<Option<Id>>| -> Option<Vec<Id>> {
        let radii: Option<Vec<Id>> = radii.into_iter().collect();
        radii.map(|r| speeds.iter().zip(r).map(|(&s, r)| g.div(s, r)).collect())
    };
    // A base without wheels (custom) has no rotation rates to give.
    let wheel_rates = if robot.wheels.is_empty() {
        None
    } else {
        per_radius(g, &wheel_speeds, robot.wheels.iter().map(|w| w.radius).collect())
    };
    let steering_rates = robot.wheels.iter().map(|w| w.steering_rate).collect();
    let castor_rates = robot.castors.iter().map(|c| c.rate).collect();
    let castor_speeds: Vec<Id> = robot.castors.iter().map(|c| c.speed).collect();
    let base_singularity = robot.base_singularity.unwrap_or_else(|| g.one());

    Objects {
        f,
        pose: pose_value,
        jm,
        jp,
        gp,
        jpgp,
        jbar,
        dgp_dphi,
        a_phi,
        a,
        b,
        h,
        grad_h,
        h_bounded,
        grad_h_bounded,
        fused_h,
        fused_h_bounded,
        wheel_angles,
        wheel_speeds,
        wheel_rates,
        steering_rates,
        castor_rates,
        castor_speeds,
        base_singularity,
    }
}

/// The base's planar frame, for objects that turn with it: the pose's first three variables
/// as (x, y, θ), and task rows 0 and 1 as a world-frame position or velocity (x, y). Both are
/// hypotheses, checked numerically for every object; where one fails the object is kept as
/// derived, so the rule holds for every base and task, custom ones included.
struct BodyFrame<'p> {
    /// `None` if the pose has fewer than three variables.
    frame: Option<Planar>,
    params: &'p [f64],
    /// A geometric pose's first rotation row: ω's x and y rows turn with the base too, and
    /// so do the first two rows of the rotation matrix in the task value.
    rotation_row: Option<usize>,
}

/// A planar pose's symbols as the body-frame rewrite uses them.
struct Planar {
    /// (x, y).
    position: (Id, Id),
    /// (cos θ, sin θ).
    rotation: (Id, Id),
    /// Every pose symbol at zero.
    at_origin: HashMap<Sym, Id>,
}

/// The functions whose operation counts judge the body-frame forms, as indices into
/// (f, J_m, J_p G_p, A_φ, b, fixed parts): f, J_m, J̄, A, b, the fused velocity,
/// acceleration and gradient terms.
const JUDGES: [&[usize]; 8] = [&[0], &[1], &[1, 2], &[1, 2, 3], &[4], &[0, 1, 2], &[0, 1, 2, 3, 4], &[0, 1, 2, 5]];

impl<'p> BodyFrame<'p> {
    fn new(
        g: &mut Graph,
        pose: &[Id],
        at_origin: &HashMap<Sym, Id>,
        params: &'p [f64],
        rotation_row: Option<usize>,
    ) -> Self {
        let [x, y, theta, ..] = *pose else {
            return BodyFrame { frame: None, params, rotation_row };
        };
        let (c, s) = (g.call(Func::Cos, theta), g.call(Func::Sin, theta));
        let frame = Some(Planar { position: (x, y), rotation: (c, s), at_origin: at_origin.clone() });
        BodyFrame { frame, params, rotation_row }
    }

    /// The pairs of rows that turn with the base's heading: (x, y) first, then for a
    /// geometric pose (ω_x, ω_y) in velocity-like objects and R's first two rows in the task
    /// value (position, then R by rows).
    fn turned_rows(&self, task: bool) -> Vec<(usize, usize)> {
        let mut pairs = vec![(0, 1)];
        if let Some(k) = self.rotation_row {
            if task {
                pairs.extend((0..3).map(|j| (k + j, k + 3 + j)));
            } else {
                pairs.push((k, k + 1));
            }
        }
        pairs
    }

    /// (f, J_m, J_p G_p, A_φ, b), each in the body-frame form (built at p = 0, turned by
    /// R(θ) once) where that equals the derived one and, taken greedily object by object,
    /// lowers the total operation count of the functions in [`JUDGES`] without raising any.
    fn choose(&self, g: &mut Graph, objects: [Mat; 5], fixed: &[Id]) -> [Mat; 5] {
        let body: Vec<Option<Mat>> = objects.iter().enumerate().map(|(i, m)| self.body_form(g, m, i == 0)).collect();
        // Each function's count printed once per set of roots: a trial changes one object.
        // Past PRINTED_JUDGE_LIMIT nodes the functions are judged by their number of nodes
        // instead, which follows the printed count closely and costs no printing.
        let all: Vec<Id> = objects.iter().flat_map(|m| m.data.iter().copied()).chain(fixed.iter().copied()).collect();
        let printing = g.cone(&all).len() <= PRINTED_JUDGE_LIMIT;
        let mut printed: HashMap<Vec<Id>, usize> = HashMap::new();
        let mut counts = |g: &Graph, chosen: &[Mat]| -> Vec<usize> {
            JUDGES
                .iter()
                .map(|parts| {
                    let roots: Vec<Id> =
                        parts.iter().flat_map(|&i| chosen.get(i).map_or(fixed, |m| &m.data[..])).copied().collect();
                    *printed.entry(roots).or_insert_with_key(|roots| {
                        if printing {
                            crate::emit::function::op_total(g, roots)
                        } else {
                            g.cone(roots).len()
                        }
                    })
                })
                .collect()
        };
        let mut chosen = objects.to_vec();
        // A form with more nodes than the derived one alone is not printed to be judged (long
        // spatial chains, whose derived forms already start from the base's rotation).
        let body: Vec<Option<Mat>> = body
            .into_iter()
            .zip(&objects)
            .map(|(form, m)| form.filter(|f| g.cone(&f.data).len() <= g.cone(&m.data).len()))
            .collect();
        if body.iter().all(Option::is_none) {
            return objects;
        }
        let mut best = counts(g, &chosen);
        for (i, form) in body.into_iter().enumerate() {
            let Some(form) = form else { continue };
            let previous = std::mem::replace(&mut chosen[i], form);
            let trial = counts(g, &chosen);
            let no_worse = trial.iter().zip(&best).all(|(t, b)| t <= b);
            if no_worse && trial.iter().sum::<usize>() < best.iter().sum::<usize>() {
                best = trial;
            } else {
                chosen[i] = previous;
            }
        }
        std::array::from_fn(|i| chosen[i].clone())
    }

    /// `m`'s body-frame form if it equals `m`: the turned row pairs ([`Self::turned_rows`])
    /// turned by R(θ) from their value at p = 0 (plus (x, y) for the task map), the other rows
    /// that value (for the task map, each row that does not equal it keeps its derived form).
    fn body_form(&self, g: &mut Graph, m: &Mat, task: bool) -> Option<Mat> {
        let Planar { position: (x, y), rotation: cs, at_origin } = self.frame.as_ref()?;
        if m.rows < 2 {
            return None;
        }
        let m0 = substitute(g, &m.data, at_origin);
        let mut data = m0.clone();
        let mut turned = vec![false; m.data.len()];
        for (k, &(r0, r1)) in self.turned_rows(task).iter().enumerate() {
            if r1 >= m.rows {
                continue;
            }
            for j in 0..m.cols {
                let (a, b) = (r0 * m.cols + j, r1 * m.cols + j);
                let (e0, e1) = (m0[a], m0[b]);
                data[a] = turn(g, *cs, e0, e1, false);
                data[b] = turn(g, *cs, e0, e1, true);
                if task && k == 0 {
                    data[a] = g.add(*x, data[a]);
                    data[b] = g.add(*y, data[b]);
                }
                turned[a] = true;
                turned[b] = true;
            }
        }
        // Larger than the derived form: `choose` would not judge it (checked before the
        // numerical comparison, which evaluates both at 32 configurations).
        if !task && g.cone(&data).len() > g.cone(&m.data).len() {
            return None;
        }
        let pairs: Vec<(Id, Id)> = m.data.iter().copied().zip(data.iter().copied()).collect();
        let same = invariants(g, &pairs, self.params);
        if (0..data.len()).any(|k| turned[k] && !same[k]) {
            return None;
        }
        for k in (0..data.len()).filter(|&k| !turned[k] && !same[k]) {
            if !task {
                return None;
            }
            data[k] = m.data[k];
        }
        Some(Mat { data, ..m.clone() })
    }
}

/// Row 0 (`second` false) or row 1 of R(θ) (e0, e1), with (c, s) = (cos θ, sin θ).
fn turn(g: &mut Graph, (c, s): (Id, Id), e0: Id, e1: Id, second: bool) -> Id {
    if second {
        let (a, b) = (g.mul(s, e0), g.mul(c, e1));
        g.add(a, b)
    } else {
        let (a, b) = (g.mul(c, e0), g.mul(s, e1));
        g.sub(a, b)
    }
}

/// Whether `a` and `b` agree (to 1e-9 relative) at 32 pseudo-random configurations, inputs
/// and the model's parameter values: the numerical test that the pose can be dropped from H.
fn invariant(g: &Graph, a: Id, b: Id, params: &[f64]) -> bool {
    invariants(g, &[(a, b)], params)[0]
}

/// [`invariant`] of each pair, all evaluated in one pass per configuration.
fn invariants(g: &Graph, pairs: &[(Id, Id)], params: &[f64]) -> Vec<bool> {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 6.0 - 3.0
    };
    let roots: Vec<Id> = pairs.iter().flat_map(|&(a, b)| [a, b]).collect();
    let cone = g.cone(&roots);
    let mut value = vec![f64::NAN; g.len()];
    let mut same = vec![true; pairs.len()];
    for _ in 0..32 {
        let values: Vec<f64> = (0..64).map(|_| next()).collect();
        let env = |s: Sym| match g.symbol(s).kind {
            crate::expr::SymKind::Param(i) => params[i],
            crate::expr::SymKind::Config(i)
            | crate::expr::SymKind::ArmInput(i)
            | crate::expr::SymKind::DriveInput(i)
            | crate::expr::SymKind::SteerInput(i)
            | crate::expr::SymKind::DriveRate(i)
            | crate::expr::SymKind::Castor(i) => values[i % 64],
        };
        eval_cone(g, &cone, &mut value, &env);
        for (ok, &(a, b)) in same.iter_mut().zip(pairs) {
            let (x, y) = (value[a.index()], value[b.index()]);
            // NaN where the configuration leaves a model's domain: equal if both are.
            *ok &= (x - y).abs() <= 1e-9 * y.abs().max(1.0) || (x.is_nan() && y.is_nan());
        }
    }
    same
}

/// det G of a symmetric matrix by the LDLᵀ factorization, Π d_j with d_j = G_jj − Σ_k<j
/// L_jk² d_k and L_ij = (G_ij − Σ_k<j L_ik L_jk d_k)/d_j: O(σ³) operations where the expansion
/// over minors is O(σ 2^σ). Without pivoting: G = J̄ J̄ᵀ is positive definite wherever J̄ has
/// full rank, and at a singular G a pivot d_j is zero, the next division 0/0 and H NaN, which
/// the laws report as a failed step (as for any non-finite term).
fn ldl_determinant(g: &mut Graph, m: &Mat) -> Id {
    let n = m.rows;
    let mut l = vec![vec![g.zero(); n]; n];
    let mut d = vec![g.zero(); n];
    let mut det = g.one();
    for j in 0..n {
        let mut dj = m.at(j, j);
        for k in 0..j {
            let sq = g.powi(l[j][k], 2);
            let t = g.mul(sq, d[k]);
            dj = g.sub(dj, t);
        }
        d[j] = dj;
        det = g.mul(det, dj);
        for i in j + 1..n {
            let mut v = m.at(i, j);
            for k in 0..j {
                let a = g.mul(l[i][k], l[j][k]);
                let t = g.mul(a, d[k]);
                v = g.sub(v, t);
            }
            l[i][j] = g.div(v, dj);
        }
    }
    det
}

/// Above this many nodes in all the objects a body-frame form is judged by node counts, not
/// by printing every candidate function (the largest model of `models/`, TIAGo, has 4,100;
/// a 30-joint spatial URDF chain 24,700).
const PRINTED_JUDGE_LIMIT: usize = 10_000;

/// Above this many nodes (the arm's variables times the cone of H), ∇H is built in reverse
/// mode only: forward mode's one pass per variable would make generation quadratic.
const FORWARD_GRADIENT_LIMIT: usize = 50_000;

/// [`manipulability`] of each matrix built once: derivation asks for H of the same J̄ more
/// than once (to judge forms, and for the functions themselves).
#[derive(Default)]
struct Manipulability {
    memo: HashMap<Vec<Id>, (Id, Vec<Id>)>,
}

impl Manipulability {
    fn of(&mut self, g: &mut Graph, m: &Mat, syms: &[Sym]) -> (Id, Vec<Id>) {
        if let Some(done) = self.memo.get(&m.data) {
            return done.clone();
        }
        let done = manipulability(g, m, syms);
        self.memo.insert(m.data.clone(), done.clone());
        done
    }
}

/// sqrt(|det M Mᵀ|) and its gradient over `syms`.
fn manipulability(g: &mut Graph, m: &Mat, syms: &[Sym]) -> (Id, Vec<Id>) {
    let m_t = Mat::from_fn(m.cols, m.rows, |i, j| m.at(j, i));
    let gram = product(g, m, &m_t);
    // The determinant both ways where the factorization can win (σ_t ≥ 4); the smaller kept.
    let det = if gram.rows >= 4 {
        let minors = determinant(g, &gram);
        let ldl = ldl_determinant(g, &gram);
        let size = |g: &Graph, x: Id| g.cone(&[x]).len();
        if size(g, ldl) < size(g, minors) {
            ldl
        } else {
            minors
        }
    } else {
        determinant(g, &gram)
    };
    // det M Mᵀ ≥ 0 in exact arithmetic; near singularities rounding can make it slightly
    // negative, and |det| keeps H finite (≈ sqrt of the rounding error) instead of NaN.
    let det = g.call(Func::Abs, det);
    let h = g.call(Func::Sqrt, det);
    // ∇H both ways: forward mode (one pass per variable) shares most with M for small arms,
    // reverse mode (one pass) is linear in the arm's length. Keep the smaller.
    if syms.len() * g.cone(&[h]).len() > FORWARD_GRADIENT_LIMIT {
        return (h, gradient(g, h, syms));
    }
    let forward: Vec<Id> = syms.iter().map(|&s| partial(g, &[h], s)[0]).collect();
    let reverse = gradient(g, h, syms);
    let size = |g: &Graph, roots: &[Id]| {
        let mut all = roots.to_vec();
        all.extend(&m.data);
        g.cone(&all).len()
    };
    let grad = if size(g, &reverse) < size(g, &forward) { reverse } else { forward };
    (h, grad)
}

/// Σ_j u_j x_j.
fn weighted(g: &mut Graph, u: &[Id], x: impl Iterator<Item = Id>) -> Id {
    let mut acc = g.zero();
    for (&u, x) in u.iter().zip(x) {
        let t = g.mul(u, x);
        acc = g.add(acc, t);
    }
    acc
}

/// A wheel's orientation and rolling speed under the driving inputs `u_p`.
fn wheel_commands(g: &mut Graph, wheel: &crate::model::Wheel, u_p: &[Id]) -> (Id, Id) {
    match &wheel.angle {
        WheelAngle::Fixed(angle) => (*angle, weighted(g, u_p, wheel.speed.iter().copied())),
        WheelAngle::Follows(velocity) => {
            // The centre's velocity (v_x, v_y); the wheel points along it and rolls at |v|.
            let vx = weighted(g, u_p, velocity.iter().map(|v| v.0));
            let vy = weighted(g, u_p, velocity.iter().map(|v| v.1));
            let (a, b) = (g.powi(vx, 2), g.powi(vy, 2));
            let n = g.add(a, b);
            (g.atan2(vy, vx), g.call(Func::Sqrt, n))
        }
    }
}
