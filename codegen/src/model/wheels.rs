//! Base kind `wheels`: a base derived from its wheel list (Campion, Bastin, d'Andréa-Novel
//! 1996), and the presets that expand to one.
//!
//! Frames and signs (docs/guide/wheels.md): body x forward, y left; wheel i at p_i = (x_i, y_i)
//! rolls along d_i = (cos β_i, sin β_i), its axle is n_i = J d_i. On a body twist t = (v_x,
//! v_y, ω) its no-slip row is c(p, β) = (−sin β, cos β, x cos β + y sin β) and its rolling row
//! j(p, β) = (cos β, sin β, x sin β − y cos β). The loader classifies the base numerically at
//! the parameter values (degree of mobility δm, steerability δs) and refuses what the paper's
//! class (2) cannot hold; it then builds Σ(φ), the body twists per unit drive input, in closed
//! form from the defining rows K and the input rows L (K Σ = 0, L Σ = I), the dependent wheels'
//! angles, every wheel's rim speed and steering rate, and the castors' equations.

use serde_json::{json, Value};

use super::base::{Angle, BodyModel, BodyWheel, Twist};
use super::json::{closest, Cursor};
use super::load::{identifier, names_list, Loader, Role, PARAMS};
use super::robot::{Castor, WheelKind};
use crate::error::{Error, Result};
use crate::expr::{Func, Graph, Id, SymKind};

/// How a steerable wheel's angle is set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Steering {
    /// A state φ_j with its rate an input u_φ,j.
    Independent,
    /// Turned so that its axle passes through the ICR (δm = 1 only).
    Coordinated,
    /// Turned along its centre's commanded velocity; imposes no constraint.
    Follows,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Type {
    Fixed,
    Steerable(Steering),
    Castor,
    Swedish,
}

/// One wheel as read, with its geometry at the parameter values for the classification.
struct Spec {
    name: String,
    ty: Type,
    /// JSON path of the wheel, for messages.
    path: String,
    x: Id,
    y: Id,
    /// β of a fixed or Swedish wheel.
    beta: Id,
    /// γ of a Swedish wheel.
    gamma: f64,
    /// A castor's offset d.
    offset: Option<Id>,
    radius: Option<Id>,
    driven: bool,
    virtual_: bool,
    /// `angle_range: front`.
    front: bool,
    angle_name: Option<String>,
    /// (x, y, β) at the parameter values.
    at: [f64; 3],
}

impl Spec {
    fn constrains(&self) -> bool {
        matches!(self.ty, Type::Fixed | Type::Steerable(Steering::Independent | Steering::Coordinated))
    }
}

/// A drive input: the row L_i of the input map (u_p,i = L_i · t).
enum Drive {
    /// The rim speed of a wheel (its index).
    Wheel(usize),
    /// The yaw rate ω.
    YawRate,
    /// The speed of a body point along a body direction.
    Point(Id, Id, Id),
}

type Row = [f64; 3];

fn dot(a: Row, b: Row) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: Row, b: Row) -> Row {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn norm(a: Row) -> f64 {
    dot(a, a).sqrt()
}

/// No-slip row c(p, β), numerically.
fn c_row(x: f64, y: f64, b: f64) -> Row {
    [-b.sin(), b.cos(), x * b.cos() + y * b.sin()]
}

/// Rolling row j(p, β), numerically.
fn j_row(x: f64, y: f64, b: f64) -> Row {
    [b.cos(), b.sin(), x * b.sin() - y * b.cos()]
}

/// Rank of a set of rows: Gram–Schmidt with the threshold 1e-9 × the largest norm.
fn rank(rows: &[Row]) -> usize {
    let scale = rows.iter().map(|r| norm(*r)).fold(0.0, f64::max);
    if scale == 0.0 {
        return 0;
    }
    let mut basis: Vec<Row> = Vec::new();
    for r in rows {
        let mut v = *r;
        for b in &basis {
            let k = dot(v, *b);
            v = [v[0] - k * b[0], v[1] - k * b[1], v[2] - k * b[2]];
        }
        let n = norm(v);
        if n > 1e-9 * scale {
            basis.push([v[0] / n, v[1] / n, v[2] / n]);
        }
    }
    basis.len()
}

/// The steering samples of the classification: φ_k,j = 2π frac(0.618034 k + 0.414214 j) − π.
fn samples(n: usize) -> Vec<Vec<f64>> {
    (1..=32)
        .map(|k| {
            (0..n)
                .map(|j| {
                    let s: f64 = 0.618034 * k as f64 + 0.414214 * j as f64;
                    2.0 * std::f64::consts::PI * s.fract() - std::f64::consts::PI
                })
                .collect()
        })
        .collect()
}

/// The last `m` columns of M⁻¹ for M with rows `k` then `l` (3 rows), or None if singular.
fn sigma_numeric(k: &[Row], l: &[Row]) -> Option<Vec<Row>> {
    let m: Vec<Row> = k.iter().chain(l).copied().collect();
    let det = dot(m[0], cross(m[1], m[2]));
    let scale = norm(m[0]) * norm(m[1]) * norm(m[2]);
    if det.abs() <= 1e-9 * scale || !det.is_finite() {
        return None;
    }
    let cols = [cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1])];
    Some(cols[k.len()..].iter().map(|c| [c[0] / det, c[1] / det, c[2] / det]).collect())
}

/// Symbolic rows.
pub(super) fn sym_c(g: &mut Graph, x: Id, y: Id, b: Id) -> [Id; 3] {
    let (cb, sb) = (g.call(Func::Cos, b), g.call(Func::Sin, b));
    let (p, q) = (g.mul(x, cb), g.mul(y, sb));
    [g.neg(sb), cb, g.add(p, q)]
}

pub(super) fn sym_j(g: &mut Graph, x: Id, y: Id, b: Id) -> [Id; 3] {
    let (cb, sb) = (g.call(Func::Cos, b), g.call(Func::Sin, b));
    let (p, q) = (g.mul(x, sb), g.mul(y, cb));
    [cb, sb, g.sub(p, q)]
}

fn sym_dot(g: &mut Graph, a: [Id; 3], b: [Id; 3]) -> Id {
    let terms: Vec<Id> = (0..3).map(|i| g.mul(a[i], b[i])).collect();
    let s = g.add(terms[0], terms[1]);
    g.add(s, terms[2])
}

fn sym_cross(g: &mut Graph, a: [Id; 3], b: [Id; 3]) -> [Id; 3] {
    let mut out = [a[0]; 3];
    for (i, o) in out.iter_mut().enumerate() {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let (p, q) = (g.mul(a[j], b[k]), g.mul(a[k], b[j]));
        *o = g.sub(p, q);
    }
    out
}

fn sym_norm(g: &mut Graph, a: [Id; 3]) -> Id {
    let d = sym_dot(g, a, a);
    g.call(Func::Sqrt, d)
}

fn scale3(g: &mut Graph, a: [Id; 3], by: Id) -> [Id; 3] {
    a.map(|x| g.div(x, by))
}

/// The base's distance from a pole of G_p, from its defining rows K (3 − δm) and input rows L
/// (δm): Δ / (|k1 × k2| |L|) for δm = 1, Δ / (|k1| |L1| |L2|) for δm = 2, Δ / (|L1| |L2| |L3|)
/// for δm = 3, Δ = det [K; L]: 0 where the inputs stop determining the motion.
pub(super) fn singularity(g: &mut Graph, k: &[[Id; 3]], l: &[[Id; 3]]) -> Id {
    let m: Vec<[Id; 3]> = k.iter().chain(l).copied().collect();
    let c = sym_cross(g, m[1], m[2]);
    let delta = sym_dot(g, m[0], c);
    let norms: Vec<Id> = if k.len() == 2 {
        let n = sym_cross(g, k[0], k[1]);
        vec![sym_norm(g, n), sym_norm(g, l[0])]
    } else {
        m.iter().map(|r| sym_norm(g, *r)).collect()
    };
    let den = norms.iter().skip(1).fold(norms[0], |a, &b| g.mul(a, b));
    g.div(delta, den)
}

/// The velocity (X, Y) of the body point (x, y) under the twist t: v + ω J p.
fn point_velocity(g: &mut Graph, t: [Id; 3], x: Id, y: Id) -> (Id, Id) {
    let (a, b) = (g.mul(t[2], y), g.mul(t[2], x));
    (g.sub(t[0], a), g.add(t[1], b))
}

/// The fields presets take besides `radius` and `extra_wheels`.
const PRESET_FIELDS: [&str; 8] =
    ["track", "rear_track", "wheelbase", "front_axle", "rear_axle", "drive", "mode", "pattern"];

/// The preset names, for messages.
const PRESETS: [&str; 5] = ["differential", "ackermann", "dual_ackermann", "swerve4", "mecanum4"];

/// A number or expression of a preset field as expression text.
fn expr_text(v: &Value) -> String {
    match v {
        Value::Number(n) => n.to_string(),
        Value::String(s) => format!("({s})"),
        other => other.to_string(),
    }
}

/// What a `wheels` base adds to the robot besides its body model.
pub(crate) struct WheelBase {
    pub body: BodyModel,
    pub castors: Vec<Castor>,
    pub expansion: String,
    pub drive_units: Vec<&'static str>,
}

impl Loader<'_> {
    /// Base kind `wheels`, from `wheels` or a `preset`.
    pub(super) fn wheel_base(&mut self, c: Cursor<'_>) -> Result<WheelBase> {
        let mut known = vec!["kind", "wheels", "preset", "drive_inputs", "pose", "steering", "steering_inputs"];
        known.extend(PRESET_FIELDS);
        known.extend(["radius", "extra_wheels"]);
        c.only(&known)?;
        let has_preset = c.object()?.contains_key("preset");
        let has_wheels = c.object()?.contains_key("wheels");
        if has_preset == has_wheels {
            return Err(c.error("a `wheels` base needs either `wheels` (a wheel list) or `preset` (one of differential, ackermann, dual_ackermann, swerve4, mecanum4), not both"));
        }
        let (mut specs, drive_doc, expansion) = if has_preset {
            let (wheels, drives) = self.preset(c)?;
            let doc = json!({ "wheels": wheels, "drive_inputs": drives });
            let text = serde_json::to_string_pretty(&doc).unwrap_or_default();
            let label = format!("{}.preset", c.path());
            let root = json!({ label.clone(): doc });
            // The expansion is parsed like a wheel list; a message about it names the preset.
            let cursor = Cursor::root(self.file, &root);
            let specs = cursor.field(&label, |p| p.field("wheels", |w| w.each(|e| self.wheel_spec(e))))?;
            (specs, Some(drives), text)
        } else {
            for &key in PRESET_FIELDS.iter().chain(&["radius", "extra_wheels"]) {
                if c.object()?.contains_key(key) {
                    return Err(c.error_at(
                        key,
                        format!("`{key}` is a preset's field: a wheel list gives each wheel's place and radius"),
                    ));
                }
            }
            let specs = c.field("wheels", |w| w.each(|e| self.wheel_spec(e)))?;
            let mut doc = serde_json::Map::new();
            doc.insert("wheels".into(), c.object()?.get("wheels").cloned().unwrap_or(Value::Null));
            if let Some(d) = c.object()?.get("drive_inputs") {
                doc.insert("drive_inputs".into(), d.clone());
            }
            (specs, None, serde_json::to_string_pretty(&Value::Object(doc)).unwrap_or_default())
        };
        if has_preset {
            if let Some(extra) = c.optional("extra_wheels", |w| w.each(|e| self.wheel_spec(e)))? {
                specs.extend(extra);
            }
        }
        if specs.is_empty() {
            return Err(c.error("a `wheels` base needs at least one wheel"));
        }
        self.check_names_and_places(&specs)?;
        let class = classify(&specs, c)?;
        let drive_root = drive_doc.map(|d| json!({ format!("{}.preset", c.path()): { "drive_inputs": d } }));
        let drives = match &drive_root {
            Some(root) => {
                let label = format!("{}.preset", c.path());
                Cursor::root(self.file, root).field(&label, |p| self.drive_inputs(p, &specs, &class))?
            }
            None => self.drive_inputs(c, &specs, &class)?,
        };
        self.declare_wheel_names(c, &specs, &class, &drives)?;
        let base = self.build(c, &specs, &class, drives, expansion)?;
        Ok(base)
    }

    /// One wheel of a list.
    fn wheel_spec(&mut self, e: Cursor<'_>) -> Result<Spec> {
        e.only(&[
            "name",
            "type",
            "x",
            "y",
            "l",
            "alpha",
            "beta",
            "gamma",
            "offset",
            "radius",
            "driven",
            "steered",
            "steering",
            "angle_range",
            "virtual",
            "angle_name",
        ])?;
        let name = e.field("name", identifier)?;
        let ty = e.field("type", |t| {
            let s = t.str()?;
            match s {
                "fixed" => Ok(Type::Fixed),
                "steerable" => Ok(Type::Steerable(Steering::Independent)),
                "castor" => Ok(Type::Castor),
                "swedish" => Ok(Type::Swedish),
                other => {
                    let known = ["fixed", "steerable", "castor", "swedish"];
                    let hint = closest(other, &known).map_or(String::new(), |s| format!("; did you mean `{s}`?"));
                    Err(t.error(format!(
                        "unknown wheel type `{other}` (known: fixed, steerable, castor, swedish){hint}"
                    )))
                }
            }
        })?;
        let obj = e.object()?;
        let has = |k: &str| obj.contains_key(k);
        let refuse = |k: &str, why: &str| -> Result<()> {
            if has(k) {
                Err(e.error_at(k, why.to_string()))
            } else {
                Ok(())
            }
        };
        let ty = match ty {
            Type::Steerable(_) => Type::Steerable(e.field("steering", |s| match s.str()? {
                "independent" => Ok(Steering::Independent),
                "coordinated" => Ok(Steering::Coordinated),
                "follows_motion" => Ok(Steering::Follows),
                other => Err(
                    s.error(format!("unknown steering `{other}` (known: independent, coordinated, follows_motion)")),
                ),
            })?),
            other => {
                refuse("steering", "`steering` is for steerable wheels")?;
                other
            }
        };
        let (x, y) = match (has("x") || has("y"), has("l") || has("alpha")) {
            (true, true) => return Err(e.error("give the wheel's place as `x`, `y` or as `l`, `alpha`, not both")),
            (false, false) => return Err(e.error("missing the wheel's place: `x`, `y` (m) or `l`, `alpha` (m, rad)")),
            (true, false) => (e.field("x", |v| self.expr(v, PARAMS))?, e.field("y", |v| self.expr(v, PARAMS))?),
            (false, true) => {
                let l = e.field("l", |v| self.expr(v, PARAMS))?;
                let a = e.field("alpha", |v| self.expr(v, PARAMS))?;
                let g = &mut self.graph;
                let (ca, sa) = (g.call(Func::Cos, a), g.call(Func::Sin, a));
                (g.mul(l, ca), g.mul(l, sa))
            }
        };
        let beta = match ty {
            Type::Fixed | Type::Swedish => e.optional("beta", |v| self.expr(v, PARAMS))?.unwrap_or(self.graph.zero()),
            Type::Steerable(_) => {
                refuse("beta", "a steerable wheel's angle is set by its steering, not by `beta`")?;
                self.graph.zero()
            }
            Type::Castor => {
                refuse("beta", "a castor's angle is its swivel state, not `beta`")?;
                self.graph.zero()
            }
        };
        let gamma = if ty == Type::Swedish {
            let gamma = e.field("gamma", |v| v.number())?;
            if gamma.cos().abs() < 1e-9 {
                return Err(e.error_at("gamma", "a Swedish wheel with gamma = ±pi/2 has its rollers' axes across the wheel plane: its rotation does not enter its constraint (cos gamma = 0) and it acts as an undriven fixed wheel; use a `fixed` wheel or another gamma"));
            }
            gamma
        } else {
            refuse("gamma", "`gamma` is for Swedish wheels")?;
            0.0
        };
        let offset = if ty == Type::Castor {
            let d = e.field("offset", |v| self.expr(v, PARAMS))?;
            let dv = self.param_value(d);
            if dv.is_nan() || dv <= 0.0 {
                return Err(e.error_at("offset", format!("a castor needs a positive offset, is {dv}: a passive centred wheel's angle is not set by the motion (use a steerable `follows_motion` wheel)")));
            }
            Some(d)
        } else {
            refuse("offset", "`offset` is for castors")?;
            None
        };
        let driven = e.optional("driven", |v| v.bool())?.unwrap_or(false);
        let steered = e.optional("steered", |v| v.bool())?.unwrap_or(false);
        if ty != Type::Castor {
            refuse("steered", "`steered` is for castors (a steerable wheel's steering is `steering`)")?;
        }
        if ty == Type::Castor && (driven || steered) {
            let motors = match (steered, driven) {
                (true, true) => "a steered and driven motor",
                (true, false) => "a steering motor",
                _ => "a driven motor",
            };
            return Err(e.error(format!("wheel `{name}` is an off-centred wheel with {motors}: the paper's model (2) has no place for active off-centred wheels (footnote 1: the pose rate would depend on their steering rates). Make it a passive castor, or describe the base with `custom`")));
        }
        let virtual_ = e.optional("virtual", |v| v.bool())?.unwrap_or(false);
        if virtual_ {
            match ty {
                Type::Fixed | Type::Steerable(Steering::Independent | Steering::Coordinated) => {}
                Type::Steerable(Steering::Follows) => {
                    return Err(e.error_at(
                        "virtual",
                        "a virtual wheel that follows the motion constrains nothing and commands nothing: remove it",
                    ))
                }
                _ => {
                    return Err(e.error_at(
                        "virtual",
                        "only fixed and independent or coordinated steerable wheels can be virtual",
                    ))
                }
            }
            if driven || has("radius") {
                return Err(
                    e.error_at("virtual", "a virtual wheel is not built: it has no motor (`driven`) and no `radius`")
                );
            }
        }
        let radius = e.optional("radius", |v| self.positive_length(v))?;
        let front = match ty {
            Type::Steerable(Steering::Coordinated | Steering::Follows) => e
                .optional("angle_range", |v| match v.str()? {
                    "full" => Ok(false),
                    "front" => Ok(true),
                    other => Err(v.error(format!("unknown angle_range `{other}` (known: full, front)"))),
                })?
                .unwrap_or(false),
            _ => {
                refuse("angle_range", "`angle_range` is for coordinated and follows_motion wheels (an independent wheel's angle is its state)")?;
                false
            }
        };
        let angle_name = if ty == Type::Castor {
            e.optional("angle_name", identifier)?
        } else {
            refuse("angle_name", "`angle_name` is for castors")?;
            None
        };
        let at = [self.param_value(x), self.param_value(y), self.param_value(beta)];
        if at.iter().any(|v| !v.is_finite()) {
            return Err(e.error("the wheel's place or angle is not finite at the model's parameter values"));
        }
        Ok(Spec {
            name,
            ty,
            path: e.path(),
            x,
            y,
            beta,
            gamma,
            offset,
            radius,
            driven,
            virtual_,
            front,
            angle_name,
            at,
        })
    }

    /// Unique names; built wheels (castors by their axes) apart, virtual ones apart.
    fn check_names_and_places(&self, specs: &[Spec]) -> Result<()> {
        let err = |s: &Spec, m: String| Error { file: self.file.to_string(), path: s.path.clone(), message: m };
        for (i, a) in specs.iter().enumerate() {
            for b in &specs[..i] {
                if a.name == b.name {
                    return Err(err(a, format!("the wheel name `{}` is taken by an earlier wheel", a.name)));
                }
                let close = (a.at[0] - b.at[0]).hypot(a.at[1] - b.at[1]) < 1e-9;
                if close && a.virtual_ == b.virtual_ {
                    return Err(err(
                        a,
                        format!(
                            "wheels `{}` and `{}` are at the same place ({}, {}) (built wheels among themselves, virtual among themselves)",
                            b.name, a.name, a.at[0], a.at[1]
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// A preset's wheel list and drive inputs, as JSON.
    fn preset(&mut self, c: Cursor<'_>) -> Result<(Value, Value)> {
        let preset = c.field("preset", |p| p.str().map(str::to_string))?;
        let allowed: &[&str] = match preset.as_str() {
            "differential" => &["track"],
            "ackermann" => &["wheelbase", "track", "rear_track", "drive"],
            "dual_ackermann" => &["front_axle", "rear_axle", "track", "drive"],
            "swerve4" => &["wheelbase", "track", "mode"],
            "mecanum4" => &["wheelbase", "track", "pattern"],
            other => {
                let hint = closest(other, &PRESETS).map_or(String::new(), |s| format!("; did you mean `{s}`?"));
                return c.field("preset", |p| {
                    Err(p.error(format!("unknown preset `{other}` (known: {}){hint}", PRESETS.join(", "))))
                });
            }
        };
        for key in PRESET_FIELDS {
            if c.object()?.contains_key(key) && !allowed.contains(&key) {
                return Err(c.error_at(
                    key,
                    format!("preset `{preset}` has no field `{key}` (its fields: {})", allowed.join(", ")),
                ));
            }
        }
        let length = |l: &mut Self, key: &str| -> Result<String> {
            c.field(key, |v| l.positive_length(v).map(|_| expr_text(v.value)))
        };
        let choice = |key: &str, options: &[&str]| -> Result<String> {
            c.field(key, |v| {
                let s = v.str()?;
                if options.contains(&s) {
                    Ok(s.to_string())
                } else {
                    Err(v.error(format!("unknown {key} `{s}` (known: {})", options.join(", "))))
                }
            })
        };
        c.optional("radius", |v| self.positive_length(v))?;
        let fixed = |name: &str, x: String, y: String| json!({ "name": name, "type": "fixed", "x": x, "y": y });
        let steer = |name: &str, how: &str, x: String, y: String| json!({ "name": name, "type": "steerable", "steering": how, "x": x, "y": y });
        let mut driven = |w: &mut Value| {
            w["driven"] = Value::Bool(true);
        };
        let half = |s: &str| format!("{s} / 2");
        let minus_half = |s: &str| format!("-{s} / 2");
        let out = match preset.as_str() {
            "differential" => {
                let w = length(self, "track")?;
                let mut l = fixed("left", "0".into(), half(&w));
                let mut r = fixed("right", "0".into(), minus_half(&w));
                driven(&mut l);
                driven(&mut r);
                (json!([l, r]), json!([]))
            }
            "ackermann" => {
                let l = length(self, "wheelbase")?;
                let w = length(self, "track")?;
                let wr = match c.object()?.get("rear_track") {
                    Some(_) => length(self, "rear_track")?,
                    None => w.clone(),
                };
                let front = choice("drive", &["rear", "front"])? == "front";
                let mut wheels = vec![
                    fixed("rear_left", "0".into(), half(&wr)),
                    fixed("rear_right", "0".into(), minus_half(&wr)),
                    steer("front_left", "coordinated", l.clone(), half(&w)),
                    steer("front_right", "coordinated", l.clone(), minus_half(&w)),
                ];
                let range = if front { 2..4 } else { 0..2 };
                wheels[range].iter_mut().for_each(&mut driven);
                let mut v = steer("steer", "independent", l.clone(), "0".into());
                v["virtual"] = Value::Bool(true);
                wheels.push(v);
                let reference = if front {
                    "steer"
                } else {
                    let mut m = fixed("rear_mid", "0".into(), "0".into());
                    m["virtual"] = Value::Bool(true);
                    wheels.push(m);
                    "rear_mid"
                };
                (Value::Array(wheels), json!([{ "name": "v", "wheel": reference }]))
            }
            "dual_ackermann" => {
                let a = length(self, "front_axle")?;
                let b = length(self, "rear_axle")?;
                let w = length(self, "track")?;
                let front = choice("drive", &["rear", "front"])? == "front";
                let mut wheels = vec![
                    steer("front_left", "coordinated", a.clone(), half(&w)),
                    steer("front_right", "coordinated", a.clone(), minus_half(&w)),
                    steer("rear_left", "coordinated", format!("-{b}"), half(&w)),
                    steer("rear_right", "coordinated", format!("-{b}"), minus_half(&w)),
                ];
                let range = if front { 0..2 } else { 2..4 };
                wheels[range].iter_mut().for_each(&mut driven);
                let mut f = steer("steer_front", "independent", a.clone(), "0".into());
                let mut r = steer("steer_rear", "independent", format!("-{b}"), "0".into());
                f["virtual"] = Value::Bool(true);
                r["virtual"] = Value::Bool(true);
                wheels.push(f);
                wheels.push(r);
                let reference = if front { "steer_front" } else { "steer_rear" };
                (Value::Array(wheels), json!([{ "name": "v", "wheel": reference }]))
            }
            "swerve4" => {
                let l = length(self, "wheelbase")?;
                let w = length(self, "track")?;
                let follow = choice("mode", &["icr", "follow"])? == "follow";
                let at = [
                    ("front_left", half(&l), half(&w)),
                    ("rear_right", minus_half(&l), minus_half(&w)),
                    ("front_right", half(&l), minus_half(&w)),
                    ("rear_left", minus_half(&l), half(&w)),
                ];
                let wheels: Vec<Value> = at
                    .into_iter()
                    .enumerate()
                    .map(|(i, (n, x, y))| {
                        let how = match (follow, i < 2) {
                            (true, _) => "follows_motion",
                            (false, true) => "independent",
                            (false, false) => "coordinated",
                        };
                        let mut s = steer(n, how, x, y);
                        driven(&mut s);
                        s
                    })
                    .collect();
                let drives = if follow { json!([]) } else { json!([{ "name": "v", "wheel": "front_left" }]) };
                (Value::Array(wheels), drives)
            }
            _ => {
                let l = length(self, "wheelbase")?;
                let w = length(self, "track")?;
                let x_pattern = choice("pattern", &["x", "o"])? == "x";
                let g = std::f64::consts::FRAC_PI_4;
                let at = [
                    ("front_left", half(&l), half(&w), -g),
                    ("front_right", half(&l), minus_half(&w), g),
                    ("rear_left", minus_half(&l), half(&w), g),
                    ("rear_right", minus_half(&l), minus_half(&w), -g),
                ];
                let wheels: Vec<Value> = at
                    .into_iter()
                    .map(|(n, x, y, gamma)| {
                        let gamma = if x_pattern { gamma } else { -gamma };
                        json!({ "name": n, "type": "swedish", "x": x, "y": y, "gamma": gamma, "driven": true })
                    })
                    .collect();
                (Value::Array(wheels), json!([]))
            }
        };
        if let Some(r) = c.object()?.get("radius") {
            let text = expr_text(r);
            let (mut wheels, drives) = out;
            if let Value::Array(list) = &mut wheels {
                for w in list.iter_mut().filter(|w| w.get("virtual").is_none()) {
                    w["radius"] = Value::String(text.clone());
                }
            }
            return Ok((wheels, drives));
        }
        Ok(out)
    }

    /// The drive inputs: their names and rows.
    fn drive_inputs(&mut self, c: Cursor<'_>, specs: &[Spec], class: &Class) -> Result<Vec<(String, Drive)>> {
        let given = c.optional("drive_inputs", |d| {
            d.each(|e| {
                e.only(&["name", "wheel", "yaw_rate", "point", "along"])?;
                let name = e.field("name", identifier)?;
                let obj = e.object()?;
                let drive = if obj.contains_key("wheel") {
                    let w = e.field("wheel", |w| w.str().map(str::to_string))?;
                    let Some(i) = specs.iter().position(|s| s.name == w) else {
                        let names: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
                        return Err(e.error_at("wheel", format!("no wheel `{w}` (wheels: {})", names.join(", "))));
                    };
                    match specs[i].ty {
                        Type::Fixed | Type::Steerable(Steering::Independent) | Type::Swedish => Drive::Wheel(i),
                        _ => return Err(e.error_at("wheel", format!("wheel `{w}`'s orientation follows the motion it would define: the reference must be a fixed, independently steered or Swedish wheel (add a virtual one)"))),
                    }
                } else if obj.contains_key("yaw_rate") {
                    if !e.field("yaw_rate", |v| v.bool())? {
                        return Err(e.error_at("yaw_rate", "`yaw_rate` must be true (it names the yaw rate ω as an input)"));
                    }
                    Drive::YawRate
                } else if obj.contains_key("point") {
                    let [x, y] = e.field("point", |p| self.exprs(p, PARAMS, "two expressions: x and y of the body point"))?;
                    let a = e.optional("along", |v| self.expr(v, PARAMS))?.unwrap_or(self.graph.zero());
                    Drive::Point(x, y, a)
                } else {
                    return Err(e.error("a drive input is `{name, wheel}`, `{name, yaw_rate: true}` or `{name, point: [x, y], along}`"));
                };
                Ok((name, drive))
            })
        })?;
        let drives = match given {
            Some(d) if !d.is_empty() => {
                if d.len() != class.dm {
                    return c.field("drive_inputs", |e| {
                        Err(e.error(format!(
                            "this base has delta_m = {} driving input(s) (type ({}, {})), found {}",
                            class.dm,
                            class.dm,
                            class.ds,
                            d.len()
                        )))
                    });
                }
                d
            }
            _ => self.default_drives(c, specs, class)?,
        };
        // det M ≠ 0 at some sample.
        let regular = class.samples.iter().any(|phi| {
            let l: Vec<Row> = drives.iter().map(|(_, d)| self.drive_row(specs, d, class, phi)).collect();
            sigma_numeric(&class.k_rows(specs, phi), &l).is_some()
        });
        if !regular {
            let at = if c.object()?.contains_key("drive_inputs") { "drive_inputs" } else { "wheels" };
            return Err(c.error_at(at, "the drive inputs do not determine the motion (det M = 0 for every steering)"));
        }
        // Motors: rank(J_d Σ) = δm at some sample.
        if !specs.iter().any(|s| s.driven) {
            return Err(c.error_at("wheels", "no wheel is `driven`: no motor could move the base"));
        }
        let mut best = 0;
        for phi in &class.samples {
            let l: Vec<Row> = drives.iter().map(|(_, d)| self.drive_row(specs, d, class, phi)).collect();
            let Some(sigma) = sigma_numeric(&class.k_rows(specs, phi), &l) else { continue };
            let mut rows = Vec::new();
            for s in specs.iter().filter(|s| s.driven) {
                let (x, y) = (s.at[0], s.at[1]);
                match s.ty {
                    Type::Fixed => rows.push(j_row(x, y, s.at[2])),
                    Type::Steerable(Steering::Independent) => rows.push(j_row(x, y, class.angle_of(specs, s, phi))),
                    Type::Swedish => {
                        let r = j_row(x, y, s.at[2] + s.gamma);
                        rows.push(r.map(|v| v / s.gamma.cos()));
                    }
                    Type::Steerable(Steering::Coordinated) => {
                        let t = sigma[0];
                        let (vx, vy) = (t[0] - t[2] * y, t[1] + t[2] * x);
                        rows.push(j_row(x, y, vy.atan2(vx)));
                    }
                    _ => {
                        rows.push([1.0, 0.0, -y]);
                        rows.push([0.0, 1.0, x]);
                    }
                }
            }
            let js: Vec<Vec<f64>> = rows.iter().map(|r| sigma.iter().map(|col| dot(*r, *col)).collect()).collect();
            // rank of J_d Σ (rows of length δm): pad to three columns.
            let padded: Vec<Row> = js
                .iter()
                .map(|r| {
                    [
                        r.first().copied().unwrap_or(0.0),
                        r.get(1).copied().unwrap_or(0.0),
                        r.get(2).copied().unwrap_or(0.0),
                    ]
                })
                .collect();
            best = best.max(rank(&padded));
        }
        if best < class.dm {
            let names: Vec<&str> = specs.iter().filter(|s| s.driven).map(|s| s.name.as_str()).collect();
            return Err(c.error_at(
                "wheels",
                format!(
                    "the driven wheels ({}) cannot produce every motion the wheels allow: rank J_driven Sigma = {best} < delta_m = {}",
                    names.join(", "),
                    class.dm
                ),
            ));
        }
        Ok(drives)
    }

    fn default_drives(&mut self, c: Cursor<'_>, specs: &[Spec], class: &Class) -> Result<Vec<(String, Drive)>> {
        let first_driven_reference =
            specs.iter().position(|s| s.driven && matches!(s.ty, Type::Fixed | Type::Steerable(Steering::Independent)));
        Ok(match class.dm {
            1 => match first_driven_reference {
                Some(i) => vec![("v".to_string(), Drive::Wheel(i))],
                None => {
                    return Err(c.error("no driven fixed or independently steered wheel to take the drive input from: name it in `drive_inputs` (a wheel's rim speed, the yaw rate or a body point's speed)"))
                }
            },
            2 if class.rf == 1 => {
                // v: the speed along β_f of the centroid of the built fixed wheels.
                let fixed: Vec<&Spec> = specs.iter().filter(|s| s.ty == Type::Fixed && !s.virtual_).collect();
                let fixed = if fixed.is_empty() { specs.iter().filter(|s| s.ty == Type::Fixed).collect() } else { fixed };
                let n = fixed.len() as f64;
                let g = &mut self.graph;
                let mut sx = g.zero();
                let mut sy = g.zero();
                for s in &fixed {
                    sx = g.add(sx, s.x);
                    sy = g.add(sy, s.y);
                }
                let k = g.constant(1.0 / n);
                let (cx, cy) = (g.mul(k, sx), g.mul(k, sy));
                vec![("v".to_string(), Drive::Point(cx, cy, fixed[0].beta)), ("omega".to_string(), Drive::YawRate)]
            }
            2 => {
                let i = specs.iter().position(|s| s.ty == Type::Steerable(Steering::Independent)).unwrap_or(0);
                vec![("v".to_string(), Drive::Wheel(i)), ("omega".to_string(), Drive::YawRate)]
            }
            _ => {
                let g = &mut self.graph;
                let (z, q) = (g.zero(), g.constant(std::f64::consts::FRAC_PI_2));
                vec![
                    ("v_x".to_string(), Drive::Point(z, z, z)),
                    ("v_y".to_string(), Drive::Point(z, z, q)),
                    ("omega".to_string(), Drive::YawRate),
                ]
            }
        })
    }

    /// A drive input's row at the parameter values and the steering sample `phi`.
    fn drive_row(&self, specs: &[Spec], d: &Drive, class: &Class, phi: &[f64]) -> Row {
        match d {
            Drive::Wheel(i) => {
                let s = &specs[*i];
                match s.ty {
                    Type::Swedish => j_row(s.at[0], s.at[1], s.at[2] + s.gamma).map(|v| v / s.gamma.cos()),
                    _ => j_row(s.at[0], s.at[1], class.angle_of(specs, s, phi)),
                }
            }
            Drive::YawRate => [0.0, 0.0, 1.0],
            Drive::Point(x, y, a) => j_row(self.param_value(*x), self.param_value(*y), self.param_value(*a)),
        }
    }

    /// Declares pose, steering angles, inputs and castor angles.
    fn declare_wheel_names(
        &mut self,
        c: Cursor<'_>,
        specs: &[Spec],
        class: &Class,
        drives: &[(String, Drive)],
    ) -> Result<()> {
        let pose = c
            .optional("pose", |p| names_list(p, Some(3)))?
            .unwrap_or_else(|| vec!["x".into(), "y".into(), "theta".into()]);
        let default_steering: Vec<String> = match class.ds {
            0 => vec![],
            1 => vec!["phi".into()],
            _ => (1..=class.ds).map(|j| format!("phi_{j}")).collect(),
        };
        let default_steering = if specs.iter().any(|s| s.name == "steer_front") && class.ds == 2 {
            vec!["phi_f".into(), "phi_r".into()]
        } else {
            default_steering
        };
        let steering = c.optional("steering", |p| names_list(p, Some(class.ds)))?.unwrap_or(default_steering.clone());
        let omega_taken = drives.iter().any(|(n, _)| n == "omega");
        let default_inputs: Vec<String> = match class.ds {
            0 => vec![],
            1 if omega_taken => vec!["omega_phi".into()],
            1 => vec!["omega".into()],
            _ if default_steering[0] == "phi_f" => vec!["omega_f".into(), "omega_r".into()],
            _ => (1..=class.ds).map(|j| format!("omega_{j}")).collect(),
        };
        let steer_inputs = c.optional("steering_inputs", |p| names_list(p, Some(class.ds)))?.unwrap_or(default_inputs);
        let drive_names: Vec<String> = drives.iter().map(|(n, _)| n.clone()).collect();
        self.declare_base(c, &pose, &steering)?;
        self.pose_units = vec!["m", "m", "rad"];
        self.declare_inputs(c, &drive_names, &steer_inputs)?;
        // Castor angles are internal states outside q; u̇_p is read by follows_motion wheels'
        // steering rates.
        for (k, s) in specs.iter().filter(|s| s.ty == Type::Castor).enumerate() {
            let name = s.angle_name.clone().unwrap_or_else(|| format!("psi_{}", s.name));
            let v = self.declare(c, &name, SymKind::Castor(k), Role::Input)?;
            self.castor_angles.push(v);
        }
        if specs.iter().any(|s| s.ty == Type::Steerable(Steering::Follows) && !s.virtual_) {
            self.declare_drive_rates(c)?;
        }
        Ok(())
    }

    fn build(
        &mut self,
        c: Cursor<'_>,
        specs: &[Spec],
        class: &Class,
        drives: Vec<(String, Drive)>,
        expansion: String,
    ) -> Result<WheelBase> {
        let _ = c;
        let offsets: Vec<f64> = specs.iter().map(|s| s.offset.map_or(1.0, |d| self.param_value(d))).collect();
        let phi: Vec<Id> = self.steering.iter().map(|v| v.node).collect();
        let u_phi: Vec<Id> = self.steer_inputs.iter().map(|v| v.node).collect();
        let g = &mut self.graph;
        // Each independent wheel's angle is its steering state, in wheel order.
        let mut angle_of = vec![None; specs.len()];
        for (j, i) in class.independent.iter().enumerate() {
            angle_of[*i] = Some(phi[j]);
        }
        let angle = |i: usize| angle_of[i].unwrap_or(specs[i].beta);
        // Defining rows K: the fixed row (of the drive wheel if it is fixed), independent rows.
        let fixed_ref = drives
            .iter()
            .find_map(|(_, d)| match d {
                Drive::Wheel(i) if specs[*i].ty == Type::Fixed => Some(*i),
                _ => None,
            })
            .or_else(|| specs.iter().position(|s| s.ty == Type::Fixed));
        let mut k_wheels: Vec<usize> = Vec::new();
        if class.rf == 1 {
            k_wheels.extend(fixed_ref);
        }
        k_wheels.extend(&class.independent);
        let k: Vec<[Id; 3]> = k_wheels.iter().map(|&i| sym_c(g, specs[i].x, specs[i].y, angle(i))).collect();
        let l: Vec<[Id; 3]> = drives
            .iter()
            .map(|(_, d)| match d {
                Drive::Wheel(i) => {
                    let s = &specs[*i];
                    if s.ty == Type::Swedish {
                        let gm = g.constant(s.gamma);
                        let b = g.add(s.beta, gm);
                        let r = sym_j(g, s.x, s.y, b);
                        let inv = g.constant(1.0 / s.gamma.cos());
                        r.map(|v| g.mul(inv, v))
                    } else {
                        sym_j(g, s.x, s.y, angle(*i))
                    }
                }
                Drive::YawRate => {
                    let (z, o) = (g.zero(), g.one());
                    [z, z, o]
                }
                Drive::Point(x, y, a) => sym_j(g, *x, *y, *a),
            })
            .collect();
        // c(p, β) × j(p, β) = (−y, x, −1): the rotation about p, which neither row sees.
        let about = |g: &mut Graph, i: usize| {
            let (ny, m1) = (g.neg(specs[i].y), g.constant(-1.0));
            [ny, specs[i].x, m1]
        };
        let same_wheel = |input: usize, row: usize| match drives[input].1 {
            Drive::Wheel(i) => specs[i].ty != Type::Swedish && k_wheels.get(row) == Some(&i),
            _ => false,
        };
        let (twists, n, singularity): (Vec<Twist>, Option<[Id; 3]>, Id) = match class.dm {
            1 => {
                let n = sym_cross(g, k[0], k[1]);
                let delta = if same_wheel(0, 1) {
                    let r = about(g, k_wheels[1]);
                    sym_dot(g, k[0], r)
                } else if same_wheel(0, 0) {
                    // j1·(k1 × k2) = −k2·(k1 × j1).
                    let r = about(g, k_wheels[0]);
                    let d = sym_dot(g, k[1], r);
                    g.neg(d)
                } else {
                    sym_dot(g, l[0], n)
                };
                let sigma = scale3(g, n, delta);
                let (nn, nl) = (sym_norm(g, n), sym_norm(g, l[0]));
                let den = g.mul(nn, nl);
                (vec![sigma], Some(n), g.div(delta, den))
            }
            2 => {
                let delta = if same_wheel(0, 0) {
                    // k1·(L1 × L2) = L2·(k1 × L1).
                    let r = about(g, k_wheels[0]);
                    sym_dot(g, l[1], r)
                } else {
                    let x = sym_cross(g, l[0], l[1]);
                    sym_dot(g, k[0], x)
                };
                let a = sym_cross(g, l[1], k[0]);
                let b = sym_cross(g, k[0], l[0]);
                let s1 = scale3(g, a, delta);
                let s2 = scale3(g, b, delta);
                let (n1, n2, n3) = (sym_norm(g, k[0]), sym_norm(g, l[0]), sym_norm(g, l[1]));
                let den = g.mul(n1, n2);
                let den = g.mul(den, n3);
                (vec![s1, s2], None, g.div(delta, den))
            }
            _ => {
                let c23 = sym_cross(g, l[1], l[2]);
                let delta = sym_dot(g, l[0], c23);
                let c31 = sym_cross(g, l[2], l[0]);
                let c12 = sym_cross(g, l[0], l[1]);
                // M⁻¹ = [m2 × m3, m3 × m1, m1 × m2] / Δ, by columns: Σ's column j is row j of
                // that matrix's transpose.
                let cols = [c23, c31, c12];
                let twists: Vec<Twist> = (0..3)
                    .map(|j| {
                        let col = [cols[0][j], cols[1][j], cols[2][j]];
                        scale3(g, col, delta)
                    })
                    .collect();
                let (n1, n2, n3) = (sym_norm(g, l[0]), sym_norm(g, l[1]), sym_norm(g, l[2]));
                let den = g.mul(n1, n2);
                let den = g.mul(den, n3);
                (twists, None, g.div(delta, den))
            }
        };
        // The built wheels (castors apart), in list order.
        let mut wheels = Vec::new();
        for (i, s) in specs.iter().enumerate() {
            if s.virtual_ || s.ty == Type::Castor {
                continue;
            }
            let (angle, kind, rate) = match s.ty {
                Type::Fixed => (Angle::Of(s.beta), WheelKind::Fixed, Some(g.zero())),
                Type::Swedish => (Angle::Of(s.beta), WheelKind::Swedish(s.gamma), Some(g.zero())),
                Type::Steerable(Steering::Independent) => (Angle::Of(angle(i)), WheelKind::Independent, None),
                Type::Steerable(Steering::Follows) => (Angle::FollowsMotion, WheelKind::FollowsMotion, None),
                Type::Steerable(Steering::Coordinated) => {
                    let (vx, vy) = point_velocity(g, twists[0], s.x, s.y);
                    let angle = if s.front {
                        // Folded into [−π/2, π/2]: atan(Y/X) as atan2(XY, X²); the rim speed
                        // (cos β X + sin β Y) is then signed.
                        let (xy, xx) = (g.mul(vx, vy), g.powi(vx, 2));
                        Angle::Of(g.atan2(xy, xx))
                    } else {
                        Angle::Along(g.atan2(vy, vx), (vx, vy))
                    };
                    // The rate from the pole-free velocity under n (any scaling of (X, Y)
                    // leaves the angle's rate unchanged): β̇ = (X Ẏ − Y Ẋ) / (X² + Y²).
                    let n = n.unwrap_or(twists[0]);
                    let (x, y) = point_velocity(g, n, s.x, s.y);
                    let mut num = g.zero();
                    for (j, &p) in phi.iter().enumerate() {
                        let sym = match g.node(p) {
                            crate::expr::Node::Sym(sym) => *sym,
                            _ => continue,
                        };
                        let d = crate::expr::diff::partial(g, &[x, y], sym);
                        let (a, b) = (g.mul(x, d[1]), g.mul(y, d[0]));
                        let t = g.sub(a, b);
                        let t = g.mul(t, u_phi[j]);
                        num = g.add(num, t);
                    }
                    let (xx, yy) = (g.powi(x, 2), g.powi(y, 2));
                    let den = g.add(xx, yy);
                    (angle, WheelKind::Coordinated, Some(g.div(num, den)))
                }
                Type::Castor => unreachable!("castors are skipped above"),
            };
            let rollers = match s.ty {
                Type::Swedish => Some(s.gamma),
                _ => None,
            };
            wheels.push(BodyWheel {
                x: s.x,
                y: s.y,
                angle,
                name: s.name.clone(),
                kind,
                rollers,
                radius: s.radius,
                rate,
            });
        }
        // Castors: ψ̇ = c(A, ψ)·t / d − ω and s = j(A, ψ)·t, t = Σ u_p,j σ_j.
        let u_p: Vec<Id> = self.drive_inputs.iter().map(|v| v.node).collect();
        let mut t = [g.zero(); 3];
        for (sigma, &u) in twists.iter().zip(&u_p) {
            for (ti, &si) in t.iter_mut().zip(sigma) {
                let p = g.mul(si, u);
                *ti = g.add(*ti, p);
            }
        }
        let mut castors = Vec::new();
        let castor_specs = specs.iter().zip(&offsets).filter(|(s, _)| s.ty == Type::Castor);
        for ((s, &offset), var) in castor_specs.zip(&self.castor_angles) {
            let psi = var.node;
            let crow = sym_c(g, s.x, s.y, psi);
            let jrow = sym_j(g, s.x, s.y, psi);
            let d = s.offset.unwrap_or(g.one());
            let lateral = sym_dot(g, crow, t);
            let turn = g.div(lateral, d);
            let rate = g.sub(turn, t[2]);
            let speed = sym_dot(g, jrow, t);
            castors.push(Castor {
                name: s.name.clone(),
                angle: var.clone(),
                rate,
                speed,
                radius: s.radius,
                geometry: [s.at[0], s.at[1], offset],
            });
        }
        // Drawn as long as twice the farthest built wheel along the body axis.
        let farthest = specs.iter().filter(|s| !s.virtual_).map(|s| s.at[0].abs()).fold(0.0, f64::max);
        self.sketch_length = Some(self.graph.constant((2.0 * farthest).max(0.1)));
        let drive_units =
            drives.iter().map(|(_, d)| if matches!(d, Drive::YawRate) { "rad/s" } else { "m/s" }).collect();
        Ok(WheelBase {
            body: BodyModel { twists, wheels, class: Some((class.dm, class.ds)), singularity: Some(singularity) },
            castors,
            expansion,
            drive_units,
        })
    }
}

/// The numeric classification.
struct Class {
    rf: usize,
    dm: usize,
    ds: usize,
    /// Indices of the independent wheels (built or virtual), in order.
    independent: Vec<usize>,
    /// Steering samples at which the base has its generic rank.
    samples: Vec<Vec<f64>>,
}

impl Class {
    /// The angle of wheel `s` at the sample `phi` (independent wheels) or its β.
    fn angle_of(&self, specs: &[Spec], s: &Spec, phi: &[f64]) -> f64 {
        match self.independent.iter().position(|&i| std::ptr::eq(&specs[i], s)) {
            Some(j) => phi[j],
            None => s.at[2],
        }
    }

    /// The defining rows K at a sample: the first fixed row (if r_f = 1), the independent rows.
    fn k_rows(&self, specs: &[Spec], phi: &[f64]) -> Vec<Row> {
        let mut k = Vec::new();
        if self.rf == 1 {
            if let Some(s) = specs.iter().find(|s| s.ty == Type::Fixed) {
                k.push(c_row(s.at[0], s.at[1], s.at[2]));
            }
        }
        for (j, &i) in self.independent.iter().enumerate() {
            k.push(c_row(specs[i].at[0], specs[i].at[1], phi[j]));
        }
        k
    }
}

/// Campion's classification at the parameter values; refuses what (2) cannot hold.
fn classify(specs: &[Spec], c: Cursor<'_>) -> Result<Class> {
    let err = |path: &str, m: String| Error { file: c.file.to_string(), path: path.to_string(), message: m };
    let wheels_path = format!("{}.wheels", c.path());
    let fixed: Vec<&Spec> = specs.iter().filter(|s| s.ty == Type::Fixed).collect();
    let fixed_rows: Vec<Row> = fixed.iter().map(|s| c_row(s.at[0], s.at[1], s.at[2])).collect();
    let rf = rank(&fixed_rows);
    if rf == 3 {
        return Err(err(&wheels_path, "the fixed wheels' constraints have rank 3 (their axles share no point): the base cannot move (delta_m = 0)".to_string()));
    }
    if rf == 2 {
        // Two independent axle lines: where do they meet?
        let a = fixed_rows[0];
        let b = fixed_rows.iter().copied().find(|r| rank(&[a, *r]) == 2).unwrap_or(a);
        let n = cross(a, b);
        if n[2].abs() > 1e-12 * norm(n) {
            // The ICR of the rotation (y*, −x*, 1) ∝ n.
            // + 0.0 prints −0 as 0.
            let (x, y) = (-n[1] / n[2] + 0.0, n[0] / n[2] + 0.0);
            return Err(err(&wheels_path, format!("the fixed wheels' axles are not on one line: they meet at ({x:.6}, {y:.6}), about which the base can only turn (delta_m = 1, delta_s = 0; a mobile base needs delta_m + delta_s >= 2)")));
        }
        let along = n[1].atan2(n[0]) + 0.0;
        return Err(err(&wheels_path, format!("the fixed wheels' axles are parallel but not on one line: the base can only translate along {along:.6} rad (delta_m = 1, delta_s = 0; a mobile base needs delta_m + delta_s >= 2)")));
    }
    let independent: Vec<usize> = specs
        .iter()
        .enumerate()
        .filter(|(_, s)| s.ty == Type::Steerable(Steering::Independent))
        .map(|(i, _)| i)
        .collect();
    let n = independent.len();
    if n > 2 {
        let s = &specs[independent[2]];
        return Err(err(&format!("{}.steering", s.path), format!("{n} independently steered wheels: at most 2 can be (delta_s <= 2); make `{}` and the later ones `coordinated`", s.name)));
    }
    if rf + n > 2 {
        let s = &specs[independent[1]];
        return Err(err(&format!("{}.steering", s.path), format!("with a fixed axle (rank C1f = 1) at most 1 wheel can be steered independently, 2 are: for almost every steering the base could not move; make `{}` `coordinated`", s.name)));
    }
    let all = samples(n);
    let rows_at = |phi: &[f64]| -> Vec<Row> {
        let mut rows = fixed_rows.clone();
        for (j, &i) in independent.iter().enumerate() {
            rows.push(c_row(specs[i].at[0], specs[i].at[1], phi[j]));
        }
        rows
    };
    let generic: Vec<Vec<f64>> = all.into_iter().filter(|phi| rank(&rows_at(phi)) == rf + n).collect();
    if generic.is_empty() {
        return Err(err(&wheels_path, format!("the steered wheels' constraints never add to the fixed wheels' (rank C1* < {} for every steering): steer them elsewhere or fewer of them", rf + n)));
    }
    let ds = n;
    let dm = 3 - rf - n;
    let class = Class { rf, dm, ds, independent, samples: generic };
    // Coordinated wheels: δm = 1 only, never at the ICR for every steering.
    for s in specs.iter().filter(|s| s.ty == Type::Steerable(Steering::Coordinated)) {
        if dm != 1 {
            return Err(err(&format!("{}.steering", s.path), format!("wheel `{}` is coordinated, but this base has delta_m = {dm} (its admissible motions do not share one instantaneous centre), so no orientation of a centred wheel fits them all: make it `follows_motion` or a castor", s.name)));
        }
        let at_icr = class.samples.iter().all(|phi| {
            let k = class.k_rows(specs, phi);
            let n = cross(k[0], k[1]);
            let (x, y) = (n[0] - n[2] * s.at[1], n[1] + n[2] * s.at[0]);
            x.hypot(y) <= 1e-9 * norm(n).max(1e-300)
        });
        if at_icr {
            return Err(err(&s.path, format!("wheel `{}`'s centre is the instantaneous centre of rotation for every steering: its orientation is undefined", s.name)));
        }
    }
    // Virtual wheels may not constrain beyond the built ones.
    if specs.iter().any(|s| s.virtual_) {
        for phi in &class.samples {
            let mut built = Vec::new();
            let mut every = Vec::new();
            let k = class.k_rows(specs, phi);
            let n = if dm == 1 { Some(cross(k[0], k[1])) } else { None };
            for s in specs.iter().filter(|s| s.constrains()) {
                let beta = match s.ty {
                    Type::Steerable(Steering::Independent) => class.angle_of(specs, s, phi),
                    Type::Steerable(Steering::Coordinated) => match n {
                        Some(n) => (n[1] + n[2] * s.at[0]).atan2(n[0] - n[2] * s.at[1]),
                        None => continue,
                    },
                    _ => s.at[2],
                };
                let row = c_row(s.at[0], s.at[1], beta);
                every.push(row);
                if !s.virtual_ {
                    built.push(row);
                }
            }
            let (rb, ra) = (rank(&built), rank(&every));
            if rb < ra {
                let names: Vec<&str> = specs.iter().filter(|s| s.virtual_).map(|s| s.name.as_str()).collect();
                return Err(err(&wheels_path, format!("the virtual wheel(s) {} constrain the motion beyond the built wheels (rank {ra} with them, {rb} without)", names.join(", "))));
            }
        }
    }
    Ok(class)
}
