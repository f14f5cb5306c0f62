//! JSON model file → validated [`Robot`]. Every refusal is located (file, JSON path).
//!
//! Order of work: parameters, arm joint names (they come first in q), base (pose, steering,
//! inputs, G_p), arm geometry (needs the base frame), task.

use std::collections::HashMap;

use serde_json::Value;

use super::json::{closest, Cursor};
use super::robot::{Output, Param, Robot, Sketch, Var, Wheel};
use crate::error::Result;
use crate::expr::parse::parse;
use crate::expr::{Graph, Id, SymKind};

/// What a name stands for; expression strings may only use some roles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Role {
    Param,
    Arm,
    Pose,
    Steering,
    Input,
}

pub(super) const PARAMS: &[Role] = &[Role::Param];
pub(super) const BASE_STATE: &[Role] = &[Role::Param, Role::Pose, Role::Steering];
pub(super) const CONFIGURATION: &[Role] = &[Role::Param, Role::Arm, Role::Pose, Role::Steering];

/// Task dimensions beyond this are refused: H needs det J̄ J̄ᵀ, expanded over 2^σ_t minors.
pub const MAX_TASK: usize = 12;

/// Names the generated code uses itself, or Rust keywords.
const RESERVED: &[&str] = &[
    "q", "u_m", "u_p", "u_phi", "u_p_dot", "psi", "params", "zero", "T", "as", "break", "const", "continue", "crate",
    "else", "enum", "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use",
    "where", "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro", "override", "priv",
    "typeof", "unsized", "virtual", "yield", "try", "gen", "pi", "sin", "cos", "tan", "sqrt", "exp", "ln", "abs",
    "atan2",
];

/// The body frame of the base in the world plane, as expressions: position and heading.
pub(super) struct Frame {
    pub x: Id,
    pub y: Id,
    pub heading: Id,
}

pub(crate) struct Loader<'a> {
    pub file: &'a str,
    pub graph: Graph,
    names: HashMap<String, (Id, Role)>,
    pub params: Vec<Param>,
    pub arm: Vec<Var>,
    pub arm_inputs: Vec<Var>,
    pub pose: Vec<Var>,
    pub steering: Vec<Var>,
    pub drive_inputs: Vec<Var>,
    pub steer_inputs: Vec<Var>,
    pub sketch: Sketch,
    /// Body length to draw, set by built-in bases.
    pub sketch_length: Option<Id>,
    pub wheels: Vec<Wheel>,
    pub castors: Vec<super::robot::Castor>,
    pub castor_angles: Vec<Var>,
    pub drive_rates: Vec<Var>,
    pub base_class: Option<(usize, usize)>,
    pub base_singularity: Option<Id>,
    pub base_expansion: Option<String>,
    /// The chain of a `urdf` arm, between reading its joints and building its geometry.
    pub urdf: Option<super::urdf::Chain>,
    /// The limits a URDF gives the arm joints (empty for other arms).
    pub urdf_limits: Vec<super::limits::VarLimits>,
    /// Files read besides the model file (URDFs).
    pub sources: Vec<std::path::PathBuf>,
    /// Units of the arm joints (`rad`, `m`, or `` when unknown), of the pose variables and of
    /// the driving inputs.
    pub arm_units: Vec<&'static str>,
    pub pose_units: Vec<&'static str>,
    pub drive_units: Vec<&'static str>,
    /// For a spatial task over a DH or URDF chain, each arm joint's column of the task's
    /// position rows (the geometric Jacobian's linear part), set by the task.
    pub position_columns: Option<Vec<[Id; 3]>>,
}

/// Parses and validates one model file.
pub fn load(file: &str, text: &str) -> Result<Robot> {
    let doc: Value = super::json::parse_document(file, text)?;
    let root = Cursor::root(file, &doc);
    root.only(&["name", "description", "parameters", "base", "arm", "task", "limits"])?;
    let name = root.field("name", identifier)?;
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
        sketch_length: None,
        wheels: Vec::new(),
        castors: Vec::new(),
        castor_angles: Vec::new(),
        drive_rates: Vec::new(),
        base_class: None,
        base_singularity: None,
        base_expansion: None,
        urdf: None,
        urdf_limits: Vec::new(),
        sources: Vec::new(),
        arm_units: Vec::new(),
        pose_units: Vec::new(),
        drive_units: Vec::new(),
        position_columns: None,
    };
    root.optional("parameters", |c| l.parameters(c))?;
    let arm_kind = root.field("arm", |c| l.arm_joints(c))?;
    let (base_kind, frame, gp_columns) = root.field("base", |c| l.base(c))?;
    let end_effector = root.field("arm", |c| l.arm_geometry(c, frame.as_ref()))?;
    let (task_kind, task, orientation) = root.field("task", |c| l.task(c, end_effector.as_ref()))?;
    let limits = match root.optional("limits", |c| l.limits(c))? {
        Some(limits) => limits,
        None => l.limits_none(),
    };

    log_columns(&root, &l, &task)?;
    if l.arm.len() > MAX_ARM_JOINTS {
        return Err(root.error_at(
            "arm",
            format!(
                "{} moving arm joints: at most {MAX_ARM_JOINTS}, the inputs the limited laws (SNS) track in one 64-bit word (generation grows linearly with the joints: a 62-joint spatial-pose URDF chain takes about 1.5 s and 130 MB)",
                l.arm.len()
            ),
        ));
    }
    let inputs = l.arm_inputs.len() + l.drive_inputs.len() + l.steer_inputs.len();
    if inputs > MAX_INPUTS {
        return Err(root.error_at(
            "arm",
            format!(
                "{inputs} inputs (arm joints, driving and steering inputs): the limited laws (SNS) handle at most {MAX_INPUTS}"
            ),
        ));
    }

    let angle = ["heading_ee", "yaw_ee", "pitch_ee", "roll_ee", "rx_ee", "ry_ee", "rz_ee"];
    let task_units = task
        .iter()
        .map(|o| match task_kind.as_str() {
            "custom" => "",
            _ if angle.contains(&o.name.as_str()) => "rad",
            _ => "m",
        })
        .collect();
    let per_second = |u: &&str| {
        if u.is_empty() {
            ""
        } else if *u == "m" {
            "m/s"
        } else {
            "rad/s"
        }
    };
    // A custom base's steering variables are whatever its G_p columns make of them: no unit is
    // known (the built-in kinds' are the wheels' angles).
    let (angle, rate) = if base_kind == "custom" { ("", "") } else { ("rad", "rad/s") };
    let steering_units = vec![angle; l.steering.len()];
    let config_units = [l.arm_units.clone(), l.pose_units.clone(), steering_units].concat();
    let input_units =
        [l.arm_units.iter().map(per_second).collect(), l.drive_units.clone(), vec![rate; l.steering.len()]].concat();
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
        orientation,
        position_columns: l.position_columns,
        sketch: l.sketch,
        wheels: l.wheels,
        castors: l.castors,
        drive_rates: l.drive_rates,
        base_class: l.base_class,
        base_singularity: l.base_singularity,
        base_expansion: l.base_expansion,
        limits,
        sources: l.sources,
        config_units,
        input_units,
        task_units,
    })
}

/// Most moving arm joints a model may have: as many as the inputs the limited laws handle
/// ([`MAX_INPUTS`]). Generation is linear in the joints (geometric Jacobian columns read off
/// the chain, H by LDLᵀ where smaller, ∇H in reverse mode), measured with `nmm ops` on
/// spatial-pose URDF chains: 30 joints 1.0 s and 110 MB, 62 joints 3.1 s and 200 MB.
pub const MAX_ARM_JOINTS: usize = 64;

/// Most inputs (μ_m + μ_p + μ_φ) a model may have: the limited laws (SNS) track which inputs
/// they hold at a bound in one 64-bit word.
pub const MAX_INPUTS: usize = 64;

/// The columns every run's `log.csv` has besides the model's own: its summary reads them.
pub const LOG_COLUMNS: [&str; 13] = [
    "t",
    "e_norm",
    "H",
    "sigma_min",
    "filtered",
    "failed",
    "saturated",
    "clamped",
    "scale",
    "sqrt_det_aat",
    "alpha",
    "e_position",
    "e_orientation",
];

/// Refuses a model whose names would make two `log.csv` columns alike: each configuration
/// variable, input and task coordinate is a column, and so are `<task>_d`, `e_<task>` and
/// [`LOG_COLUMNS`]; a joint named `failed` would otherwise be read as the failed-step flag.
fn log_columns(root: &Cursor<'_>, l: &Loader<'_>, task: &[Output]) -> Result<()> {
    let mut seen: HashMap<String, String> = HashMap::new();
    for c in LOG_COLUMNS {
        seen.insert(c.to_string(), "a column every run logs".to_string());
    }
    let section = |v: &Var, field: &'static str, what: &'static str| (v.name.clone(), field, what);
    let vars = l
        .arm
        .iter()
        .map(|v| section(v, "arm", "arm joint"))
        .chain(l.pose.iter().map(|v| section(v, "base", "pose variable")))
        .chain(l.steering.iter().map(|v| section(v, "base", "steering angle")))
        .chain(l.arm_inputs.iter().map(|v| section(v, "arm", "arm input")))
        .chain(l.drive_inputs.iter().map(|v| section(v, "base", "driving input")))
        .chain(l.steer_inputs.iter().map(|v| section(v, "base", "steering input")));
    let tasks = task.iter().flat_map(|o| {
        [
            (o.name.clone(), "task", "task coordinate"),
            (format!("{}_d", o.name), "task", "desired task coordinate"),
            (format!("e_{}", o.name), "task", "task error"),
        ]
    });
    // The simulator logs every wheel's and castor's commands (nmm_tools::sim::Wheels::columns).
    let wheel_columns = l.wheels.iter().flat_map(|w| {
        ["angle", "steering_rate", "speed", "rate"].map(|k| (format!("{}_{k}", w.name), "base", "wheel command"))
    });
    let castor_columns = l.castors.iter().flat_map(|c| {
        [
            (c.angle.name.clone(), "base", "castor angle"),
            (format!("{}_swivel_rate", c.name), "base", "castor command"),
            (format!("{}_speed", c.name), "base", "castor command"),
        ]
    });
    for (name, field, what) in vars.chain(tasks).chain(wheel_columns).chain(castor_columns) {
        if let Some(other) = seen.get(&name) {
            return Err(
                root.error_at(field, format!("`{name}` ({what}) names the same log.csv column as {other}: rename it"))
            );
        }
        seen.insert(name.clone(), format!("the {what} `{name}`"));
    }
    Ok(())
}

/// Longest name of a model, parameter, joint, input or task coordinate.
pub const MAX_NAME: usize = 64;
/// Longest expression string (a chain of 10,000 operations is about 120 KB).
pub const MAX_EXPR: usize = 256 * 1024;

/// Text from a model file quoted in a message: at most 80 characters.
pub(crate) fn quoted(s: &str) -> String {
    if s.chars().count() <= 80 {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(80).collect::<String>())
    }
}

/// A string that is a valid, non-reserved identifier.
pub(super) fn identifier(c: Cursor<'_>) -> Result<String> {
    let s = c.str()?;
    check_name(s).map_err(|m| c.error(m))?;
    Ok(s.to_string())
}

/// Why `s` cannot name a symbol, if it cannot. Names become Rust identifiers in generated
/// code (fields, locals, modules, under `#[deny(warnings)]`), so they are snake case: a
/// lower-case letter, then lower-case letters, digits and `_`.
pub(super) fn check_name(s: &str) -> std::result::Result<(), String> {
    let mut chars = s.chars();
    let first_ok = chars.next().is_some_and(|ch| ch.is_ascii_lowercase());
    let rest_ok = chars.all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_');
    // rustc's snake-case lint also refuses `__`; a trailing `_` would make one in `<joint>_dot`.
    if !first_ok || !rest_ok || s.contains("__") || s.ends_with('_') {
        return Err(format!(
            "`{}` is not a valid name (a lower-case letter, then lower-case letters, digits and single `_` between them: names become Rust identifiers)",
            quoted(s)
        ));
    }
    if s.len() > MAX_NAME {
        return Err(format!("`{}` is longer than {MAX_NAME} characters", quoted(s)));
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

pub(super) fn names_list(c: Cursor<'_>, expected: Option<usize>) -> Result<Vec<String>> {
    let names = c.each(identifier)?;
    if let Some(n) = expected {
        if names.len() != n {
            return Err(c.error(format!("expected {n} names, found {}", names.len())));
        }
    }
    Ok(names)
}

impl Loader<'_> {
    pub(super) fn declare(&mut self, c: Cursor<'_>, name: &str, kind: SymKind, role: Role) -> Result<Var> {
        if let Some((_, other)) = self.names.get(name) {
            return Err(c.error(format!("`{name}` is already declared (as {})", role_name(*other))));
        }
        let node = self.graph.declare(name, kind);
        self.names.insert(name.to_string(), (node, role));
        Ok(Var { name: name.to_string(), node })
    }

    /// A list of exactly N numbers or expressions; `expected` says what the list is.
    pub(super) fn exprs<const N: usize>(&mut self, c: Cursor<'_>, roles: &[Role], expected: &str) -> Result<[Id; N]> {
        let e = c.each(|e| self.expr(e, roles))?;
        e.try_into().map_err(|_| c.error(format!("expected {expected}")))
    }

    /// A number, or an expression string over the names with the given roles.
    pub(super) fn expr(&mut self, c: Cursor<'_>, roles: &[Role]) -> Result<Id> {
        if c.value.is_number() {
            let v = c.number()?;
            return Ok(self.graph.constant(v));
        }
        let src = c.str().map_err(|_| c.error("expected a number or an expression string"))?;
        if src.len() > MAX_EXPR {
            return Err(c.error(format!("an expression of {} bytes: longer than {MAX_EXPR}", src.len())));
        }
        let names = &self.names;
        let resolve = |n: &str| names.get(n).filter(|(_, r)| roles.contains(r)).map(|(id, _)| *id);
        let id = parse(src, &mut self.graph, &resolve).map_err(|e| {
            let hint = match names.get(src_name(src, e.column)) {
                Some((_, r)) if e.message.starts_with("unknown name") => {
                    format!(" ({} may not be used here)", role_name(*r))
                }
                _ => String::new(),
            };
            c.error(format!("in `{}`: {e}{hint}", quoted(src)))
        })?;
        if let Some(v) = crate::expr::eval::non_finite_parameter_part(&self.graph, &[id], &self.param_values()) {
            return Err(c.error(format!(
                "in `{}`: a part that depends on parameters only is {v} at the model's values (a division by zero, a root or logarithm out of range, or an overflow)",
                quoted(src)
            )));
        }
        Ok(id)
    }

    /// The parameters' values, by index.
    pub(super) fn param_values(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.value).collect()
    }

    /// The value of an expression over parameters only.
    pub(super) fn param_value(&self, id: Id) -> f64 {
        let values = self.param_values();
        let graph = &self.graph;
        crate::expr::eval::eval(graph, &[id], &|s| match graph.symbol(s).kind {
            SymKind::Param(i) => values[i],
            _ => f64::NAN,
        })[0]
    }

    /// A length over parameters that must be positive (a wheelbase, a track).
    pub(super) fn positive_length(&mut self, c: Cursor<'_>) -> Result<Id> {
        let id = self.expr(c, PARAMS)?;
        let v = self.param_value(id);
        if v > 0.0 {
            Ok(id)
        } else {
            Err(c.error(format!("must be positive, is {v} at the model's parameter values")))
        }
    }

    fn parameters(&mut self, c: Cursor<'_>) -> Result<()> {
        c.members(|name, v| {
            let value = v.number()?;
            check_name(name).map_err(|m| v.error(m))?;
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
        if kind == "urdf" {
            self.urdf_joints(c)?;
            return Ok(kind);
        }
        let allowed: &[&str] = match kind.as_str() {
            "planar" => {
                c.only(&["kind", "joints", "mount", "mount_angle"])?;
                &["name", "length", "input"]
            }
            "dh" => {
                c.only(&["kind", "joints", "convention", "mount", "mount_rpy", "tool"])?;
                &["name", "input", "type", "a", "alpha", "d", "theta"]
            }
            "custom" => {
                c.only(&["kind", "joints"])?;
                &["name", "input"]
            }
            other => {
                let hint = closest(other, &["planar", "dh", "urdf", "custom"])
                    .map_or(String::new(), |s| format!("; did you mean `{s}`?"));
                return c.field("kind", |k| {
                    Err(k.error(format!("unknown arm kind `{other}` (known: planar, dh, urdf, custom){hint}")))
                });
            }
        };
        c.field("joints", |j| {
            j.each(|joint| {
                joint.only(allowed)?;
                let index = self.arm.len();
                let name = joint.field("name", identifier)?;
                let var = joint.field("name", |n| self.declare(n, &name, SymKind::Config(index), Role::Arm))?;
                self.arm.push(var);
                // A DH joint's `type` is checked where its geometry is read.
                let prismatic = joint.object()?.get("type").and_then(|t| t.as_str()) == Some("prismatic");
                self.arm_units.push(match kind.as_str() {
                    "custom" => "",
                    _ if prismatic => "m",
                    _ => "rad",
                });
                let at = if joint.object()?.contains_key("input") { "input" } else { "name" };
                let input = joint.optional("input", identifier)?.unwrap_or(format!("{name}_dot"));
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

    pub(super) fn declare_base(&mut self, c: Cursor<'_>, pose: &[String], steering: &[String]) -> Result<()> {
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

    /// Declares u̇_p (`<input>_dot`), read by the steering rate of a wheel that follows the motion.
    pub(super) fn declare_drive_rates(&mut self, c: Cursor<'_>) -> Result<()> {
        let names: Vec<String> = self.drive_inputs.iter().map(|v| format!("{}_dot", v.name)).collect();
        for (i, name) in names.iter().enumerate() {
            let v = self.declare(c, name, SymKind::DriveRate(i), Role::Input)?;
            self.drive_rates.push(v);
        }
        Ok(())
    }

    pub(super) fn declare_inputs(&mut self, c: Cursor<'_>, drive: &[String], steer: &[String]) -> Result<()> {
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
