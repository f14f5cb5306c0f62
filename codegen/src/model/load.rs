//! JSON model file → validated [`Robot`]. Every refusal is located (file, JSON path).
//!
//! Order of work: parameters, arm joint names (they come first in q), base (pose, steering,
//! inputs, G_p), arm geometry (needs the base frame), task.

use std::collections::HashMap;

use serde_json::Value;

use super::json::Cursor;
use super::robot::{Output, Param, Robot, Sketch, Var};
use crate::error::Result;
use crate::expr::parse::parse;
use crate::expr::{Func, Graph, Id, SymKind};

/// What a name stands for; expression strings may only use some roles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Param,
    Arm,
    Pose,
    Steering,
    Input,
}

const PARAMS: &[Role] = &[Role::Param];
const BASE_STATE: &[Role] = &[Role::Param, Role::Pose, Role::Steering];
const CONFIGURATION: &[Role] = &[Role::Param, Role::Arm, Role::Pose, Role::Steering];

/// Task dimensions beyond this are refused: H needs det J̄ J̄ᵀ, expanded over 2^σ_t minors.
pub const MAX_TASK: usize = 12;

/// Names the generated code uses itself, or Rust keywords.
const RESERVED: &[&str] = &[
    "q", "u_m", "u_p", "u_phi", "params", "zero", "T", "as", "break", "const", "continue", "crate", "else", "enum",
    "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref",
    "return", "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where", "while",
    "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro", "override", "priv", "typeof",
    "unsized", "virtual", "yield", "try", "gen", "sin", "cos", "tan", "sqrt", "exp", "ln", "abs", "atan2",
];

/// The body frame of the base in the world plane, as expressions: position and heading.
struct Frame {
    x: Id,
    y: Id,
    heading: Id,
}

struct Loader<'a> {
    file: &'a str,
    graph: Graph,
    names: HashMap<String, (Id, Role)>,
    params: Vec<Param>,
    arm: Vec<Var>,
    arm_inputs: Vec<Var>,
    pose: Vec<Var>,
    steering: Vec<Var>,
    drive_inputs: Vec<Var>,
    steer_inputs: Vec<Var>,
    sketch: Sketch,
}

/// Parses and validates one model file.
pub fn load(file: &str, text: &str) -> Result<Robot> {
    let doc: Value = serde_json::from_str(text).map_err(|e| crate::error::Error {
        file: file.to_string(),
        path: String::new(),
        message: format!("invalid JSON at line {} column {}: {}", e.line(), e.column(), strip_position(&e.to_string())),
    })?;
    let root = Cursor::root(file, &doc);
    root.only(&["name", "description", "parameters", "base", "arm", "task"])?;
    let name = root.field("name", |c| identifier(c, false))?;
    let description = root.optional("description", |c| c.str().map(str::to_string))?.unwrap_or_default();

    let mut l = Loader {
        file,
        graph: Graph::new(),
        names: HashMap::new(),
        params: Vec::new(),
        arm: Vec::new(),
        arm_inputs: Vec::new(),
        pose: Vec::new(),
        steering: Vec::new(),
        drive_inputs: Vec::new(),
        steer_inputs: Vec::new(),
        sketch: Sketch::default(),
    };
    root.optional("parameters", |c| l.parameters(c))?;
    let arm_kind = root.field("arm", |c| l.arm_joints(c))?;
    let (base_kind, frame, gp_columns) = root.field("base", |c| l.base(c))?;
    let end_effector = root.field("arm", |c| l.arm_geometry(c, frame.as_ref()))?;
    let (task_kind, task) = root.field("task", |c| l.task(c, end_effector.as_ref()))?;

    Ok(Robot {
        name,
        description,
        file: l.file.to_string(),
        base_kind,
        arm_kind,
        task_kind,
        graph: l.graph,
        params: l.params,
        arm: l.arm,
        pose: l.pose,
        steering: l.steering,
        arm_inputs: l.arm_inputs,
        drive_inputs: l.drive_inputs,
        steer_inputs: l.steer_inputs,
        gp_columns,
        task,
        sketch: l.sketch,
    })
}

/// serde_json appends " at line L column C"; the message already says where.
fn strip_position(msg: &str) -> &str {
    msg.rfind(" at line ").map_or(msg, |i| &msg[..i])
}

/// A string that is a valid, non-reserved identifier.
fn identifier(c: Cursor<'_>, allow_upper: bool) -> Result<String> {
    let s = c.str()?;
    check_name(s, allow_upper).map_err(|m| c.error(m))?;
    Ok(s.to_string())
}

/// Why `s` cannot name a symbol, if it cannot.
fn check_name(s: &str, allow_upper: bool) -> std::result::Result<(), String> {
    let mut chars = s.chars();
    let first_ok = chars.next().is_some_and(|ch| ch.is_ascii_alphabetic() || ch == '_');
    let rest_ok = chars.all(|ch| ch.is_ascii_alphanumeric() || ch == '_');
    if !first_ok || !rest_ok || (!allow_upper && s.chars().any(|ch| ch.is_ascii_uppercase())) {
        let case = if allow_upper { "" } else { "lower-case " };
        return Err(format!("`{s}` is not a valid {case}name (letters, digits and `_`, not starting with a digit)"));
    }
    if RESERVED.contains(&s) || is_temporary(s) {
        return Err(format!("`{s}` is reserved (a Rust keyword or a name the generated code uses)"));
    }
    Ok(())
}

/// Generated temporaries are `t<digits>`, constants `c_…`.
fn is_temporary(s: &str) -> bool {
    s.starts_with("c_") || (s.len() > 1 && s.starts_with('t') && s[1..].chars().all(|c| c.is_ascii_digit()))
}

fn names_list(c: Cursor<'_>, expected: Option<usize>) -> Result<Vec<String>> {
    let names = c.each(|e| identifier(e, true))?;
    if let Some(n) = expected {
        if names.len() != n {
            return Err(c.error(format!("expected {n} names, found {}", names.len())));
        }
    }
    Ok(names)
}

impl Loader<'_> {
    fn declare(&mut self, c: Cursor<'_>, name: &str, kind: SymKind, role: Role) -> Result<Var> {
        if let Some((_, other)) = self.names.get(name) {
            return Err(c.error(format!("`{name}` is already declared (as {})", role_name(*other))));
        }
        let node = self.graph.declare(name, kind);
        self.names.insert(name.to_string(), (node, role));
        Ok(Var { name: name.to_string(), node })
    }

    /// A number, or an expression string over the names with the given roles.
    fn expr(&mut self, c: Cursor<'_>, roles: &[Role]) -> Result<Id> {
        if c.value.is_number() {
            let v = c.number()?;
            return Ok(self.graph.constant(v));
        }
        let src = c.str().map_err(|_| c.error("expected a number or an expression string"))?;
        let names = &self.names;
        let resolve = |n: &str| names.get(n).filter(|(_, r)| roles.contains(r)).map(|(id, _)| *id);
        parse(src, &mut self.graph, &resolve).map_err(|e| {
            let hint = match names.get(src_name(src, e.column)) {
                Some((_, r)) if e.message.starts_with("unknown name") => {
                    format!(" ({} may not be used here)", role_name(*r))
                }
                _ => String::new(),
            };
            c.error(format!("in `{src}`: {e}{hint}"))
        })
    }

    fn parameters(&mut self, c: Cursor<'_>) -> Result<()> {
        c.members(|name, v| {
            let value = v.number()?;
            check_name(name, true).map_err(|m| v.error(m))?;
            let name = name.to_string();
            let index = self.params.len();
            let var = self.declare(v, &name, SymKind::Param(index), Role::Param)?;
            self.params.push(Param { name, value, node: var.node });
            Ok(())
        })?;
        Ok(())
    }

    /// Declares the arm joints (first in q) and their velocity inputs; returns the arm kind.
    fn arm_joints(&mut self, c: Cursor<'_>) -> Result<String> {
        let kind = c.field("kind", |k| k.str().map(str::to_string))?;
        match kind.as_str() {
            "planar" => c.only(&["kind", "joints", "mount", "mount_angle"])?,
            "custom" => c.only(&["kind", "joints"])?,
            other => {
                return Err(c.error(format!("unknown arm kind `{other}` (known: planar, custom)")));
            }
        }
        let allowed: &[&str] = if kind == "planar" { &["name", "length", "input"] } else { &["name", "input"] };
        c.field("joints", |j| {
            j.each(|joint| {
                joint.only(allowed)?;
                let index = self.arm.len();
                let name = joint.field("name", |n| identifier(n, true))?;
                let var = joint.field("name", |n| self.declare(n, &name, SymKind::Config(index), Role::Arm))?;
                self.arm.push(var);
                let at = if joint.object()?.contains_key("input") { "input" } else { "name" };
                let input = joint.optional("input", |n| identifier(n, true))?.unwrap_or(format!("{name}_dot"));
                let var = joint.field(at, |n| self.declare(n, &input, SymKind::ArmInput(index), Role::Input))?;
                self.arm_inputs.push(var);
                Ok(())
            })
        })?;
        if self.arm.is_empty() {
            return c.field("joints", |j| Err(j.error("an arm needs at least one joint")));
        }
        Ok(kind)
    }

    fn declare_base(&mut self, c: Cursor<'_>, pose: &[String], steering: &[String]) -> Result<()> {
        let nm = self.arm.len();
        for name in pose {
            let index = nm + self.pose.len();
            let v = self.declare(c, name, SymKind::Config(index), Role::Pose)?;
            self.pose.push(v);
        }
        for name in steering {
            let index = nm + pose.len() + self.steering.len();
            let v = self.declare(c, name, SymKind::Config(index), Role::Steering)?;
            self.steering.push(v);
        }
        Ok(())
    }

    fn declare_inputs(&mut self, c: Cursor<'_>, drive: &[String], steer: &[String]) -> Result<()> {
        for name in drive {
            let v = self.declare(c, name, SymKind::DriveInput(self.drive_inputs.len()), Role::Input)?;
            self.drive_inputs.push(v);
        }
        for name in steer {
            let v = self.declare(c, name, SymKind::SteerInput(self.steer_inputs.len()), Role::Input)?;
            self.steer_inputs.push(v);
        }
        Ok(())
    }

    /// Declares pose, steering and base inputs; returns the kind, the body frame if the
    /// kind defines one, and the columns of G_p.
    fn base(&mut self, c: Cursor<'_>) -> Result<(String, Option<Frame>, Vec<Vec<Id>>)> {
        let kind = c.field("kind", |k| k.str().map(str::to_string))?;
        match kind.as_str() {
            "car_like" => self.car_like(c).map(|(f, g)| (kind, Some(f), g)),
            "custom" => self.custom_base(c).map(|(f, g)| (kind, f, g)),
            other => {
                Err(c.field("kind", |k| Ok(k.error(format!("unknown base kind `{other}` (known: car_like, custom)"))))?)
            }
        }
    }

    /// Car-like base (paper Sect. V): reference point at the middle of the rear axle,
    /// front steering wheel at `wheelbase` along the body axis.
    fn car_like(&mut self, c: Cursor<'_>) -> Result<(Frame, Vec<Vec<Id>>)> {
        c.only(&["kind", "drive", "wheelbase", "pose", "steering", "drive_input", "steering_input"])?;
        let front = c.field("drive", |d| match d.str()? {
            "front" => Ok(true),
            "rear" => Ok(false),
            other => Err(d.error(format!("unknown drive `{other}` (expected `front` or `rear`)"))),
        })?;
        let default = |names: &[&str]| names.iter().map(|n| n.to_string()).collect::<Vec<_>>();
        let pose = c.optional("pose", |p| names_list(p, Some(3)))?.unwrap_or_else(|| default(&["x", "y", "theta"]));
        let steering = c.optional("steering", |s| Ok(vec![identifier(s, true)?]))?.unwrap_or_else(|| default(&["phi"]));
        let drive = c.optional("drive_input", |s| Ok(vec![identifier(s, true)?]))?.unwrap_or_else(|| default(&["v"]));
        let steer =
            c.optional("steering_input", |s| Ok(vec![identifier(s, true)?]))?.unwrap_or_else(|| default(&["omega"]));
        self.declare_base(c, &pose, &steering)?;
        self.declare_inputs(c, &drive, &steer)?;
        let wheelbase = c.field("wheelbase", |w| self.expr(w, PARAMS))?;

        let g = &mut self.graph;
        let (x, y, theta, phi) = (self.pose[0].node, self.pose[1].node, self.pose[2].node, self.steering[0].node);
        let (ct, st) = (g.call(Func::Cos, theta), g.call(Func::Sin, theta));
        let (cp, sp) = (g.call(Func::Cos, phi), g.call(Func::Sin, phi));
        let column = if front {
            // The front wheel drives: the body moves with cos φ of the wheel speed.
            vec![g.mul(ct, cp), g.mul(st, cp), g.div(sp, wheelbase)]
        } else {
            let tp = g.call(Func::Tan, phi);
            vec![ct, st, g.div(tp, wheelbase)]
        };
        // Rear wheel at the reference point along the body; front wheel ℓ ahead, turned by φ.
        let (dx, dy) = (g.mul(wheelbase, ct), g.mul(wheelbase, st));
        let front = [g.add(x, dx), g.add(y, dy), g.add(theta, phi)];
        self.sketch.body = Some(([x, y, theta], wheelbase));
        self.sketch.wheels = vec![[x, y, theta], front];
        Ok((Frame { x, y, heading: theta }, vec![column]))
    }

    fn custom_base(&mut self, c: Cursor<'_>) -> Result<(Option<Frame>, Vec<Vec<Id>>)> {
        c.only(&["kind", "pose", "steering", "drive_inputs", "steering_inputs", "gp_columns", "frame"])?;
        let pose = c.field("pose", |p| names_list(p, None))?;
        let steering = c.field("steering", |p| names_list(p, None))?;
        let drive = c.field("drive_inputs", |p| names_list(p, None))?;
        let steer = c.field("steering_inputs", |p| names_list(p, Some(steering.len())))?;
        if pose.is_empty() {
            return c.field("pose", |p| Err(p.error("a base needs at least one pose variable")));
        }
        if steering.is_empty() {
            return c.field("steering", |p| Err(p.error("this version needs at least one steering angle")));
        }
        if drive.is_empty() {
            return c.field("drive_inputs", |p| Err(p.error("a base needs at least one driving input")));
        }
        self.declare_base(c, &pose, &steering)?;
        self.declare_inputs(c, &drive, &steer)?;
        let columns = c.field("gp_columns", |cols| {
            let columns = cols.each(|col| {
                let entries = col.each(|e| self.expr(e, BASE_STATE))?;
                if entries.len() != pose.len() {
                    return Err(col.error(format!(
                        "a column of G_p has one entry per pose variable ({}), found {}",
                        pose.len(),
                        entries.len()
                    )));
                }
                Ok(entries)
            })?;
            if columns.len() != drive.len() {
                return Err(cols.error(format!(
                    "G_p has one column per driving input ({}), found {}",
                    drive.len(),
                    columns.len()
                )));
            }
            Ok(columns)
        })?;
        let frame = c.optional("frame", |f| {
            let e = f.each(|e| self.expr(e, BASE_STATE))?;
            match e[..] {
                [x, y, heading] => Ok(Frame { x, y, heading }),
                _ => Err(f.error("expected three expressions: x, y and heading of the body frame")),
            }
        })?;
        Ok((frame, columns))
    }

    /// End-effector position and orientation in the world plane, for arms that define them.
    fn arm_geometry(&mut self, c: Cursor<'_>, frame: Option<&Frame>) -> Result<Option<[Id; 3]>> {
        if c.field("kind", |k| k.str().map(|s| s != "planar"))? {
            return Ok(None);
        }
        let Some(frame) = frame else {
            return Err(c.error("a planar arm needs a base with a body frame (custom bases: give `base.frame`)"));
        };
        let mount = c.optional("mount", |m| {
            let e = m.each(|e| self.expr(e, PARAMS))?;
            match e[..] {
                [x, y] => Ok([x, y]),
                _ => Err(m.error("expected the mount point [x, y] in the base frame")),
            }
        })?;
        let mount = mount.unwrap_or_else(|| [self.graph.zero(), self.graph.zero()]);
        let mount_angle = c.optional("mount_angle", |a| self.expr(a, PARAMS))?.unwrap_or_else(|| self.graph.zero());
        let lengths = c.field("joints", |j| j.each(|joint| joint.field("length", |l| self.expr(l, PARAMS))))?;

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
        let (mut px, mut py, mut angle) = (mount[0], mount[1], mount_angle);
        let mut links = vec![world(g, px, py)];
        for (joint, length) in self.arm.iter().zip(lengths) {
            angle = g.add(angle, joint.node);
            let (ca, sa) = (g.call(Func::Cos, angle), g.call(Func::Sin, angle));
            let dx = g.mul(length, ca);
            let dy = g.mul(length, sa);
            px = g.add(px, dx);
            py = g.add(py, dy);
            links.push(world(g, px, py));
        }
        let [x, y] = links[links.len() - 1];
        let heading = g.add(frame.heading, angle);
        self.sketch.links = links;
        Ok(Some([x, y, heading]))
    }

    fn task(&mut self, c: Cursor<'_>, end_effector: Option<&[Id; 3]>) -> Result<(String, Vec<Output>)> {
        let kind = c.field("kind", |k| k.str().map(str::to_string))?;
        let outputs = match kind.as_str() {
            "planar_position" => {
                c.only(&["kind"])?;
                let Some(ee) = end_effector else {
                    return Err(c.error("task `planar_position` needs an arm of kind `planar`"));
                };
                vec![Output { name: "x_ee".into(), expr: ee[0] }, Output { name: "y_ee".into(), expr: ee[1] }]
            }
            "custom" => {
                c.only(&["kind", "outputs"])?;
                let outputs = c.field("outputs", |o| {
                    o.each(|out| {
                        out.only(&["name", "expr"])?;
                        let name = out.field("name", |n| identifier(n, true))?;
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
                    Err(k.error(format!("unknown task kind `{other}` (known: planar_position, custom)")))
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
        Ok((kind, outputs))
    }
}

fn role_name(r: Role) -> &'static str {
    match r {
        Role::Param => "a parameter",
        Role::Arm => "an arm joint",
        Role::Pose => "a pose variable",
        Role::Steering => "a steering angle",
        Role::Input => "an input",
    }
}

/// The name that starts at a 1-based column of `src`, if any.
fn src_name(src: &str, column: usize) -> &str {
    let start = src.char_indices().nth(column.saturating_sub(1)).map_or(src.len(), |(i, _)| i);
    let rest = &src[start..];
    let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
    &rest[..end]
}
