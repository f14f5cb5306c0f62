//! Bases: pose p, steering angles φ, driving inputs u_p and G_p(p, φ) for each built-in kind.
//!
//! Every built-in kind is written in the body frame: a list of wheels (centre and orientation
//! relative to the body axis) and, per driving input, the body twist (forward, lateral, yaw
//! rate) it produces. The world columns of G_p, the drawn wheels and the wheel commands all
//! follow from that one description (docs/bases.md derives each kind).

use super::json::Cursor;
use super::load::{names_list, Frame, Loader, BASE_STATE, PARAMS};
use super::robot::{Wheel, WheelAngle, WheelKind};
use super::wheels::{singularity, sym_c, sym_j};
use crate::error::Result;
use crate::expr::{Func, Graph, Id};

/// A wheel in the body frame: centre (x, y) and orientation w.r.t. the body axis.
pub(super) struct BodyWheel {
    pub x: Id,
    pub y: Id,
    /// Orientation as a function of the configuration, or, for a wheel whose orientation
    /// follows the commanded motion, per driving input the twist it must roll along.
    pub angle: Angle,
    /// Its name in `WHEELS`.
    pub name: String,
    /// Its type.
    pub kind: WheelKind,
    /// A Swedish wheel's γ: it rolls at (cos(β+γ) v_x + sin(β+γ) v_y) / cos γ.
    pub rollers: Option<f64>,
    /// Its radius, if the model gives one.
    pub radius: Option<Id>,
    /// Its steering rate over q and u_φ, where the kind gives a cheaper form than the
    /// derivative of its angle.
    pub rate: Option<Id>,
}

impl BodyWheel {
    /// A wheel of one of the paper's kinds, named, of no known radius.
    fn plain(name: &str, kind: WheelKind, x: Id, y: Id, angle: Angle) -> BodyWheel {
        BodyWheel { x, y, angle, name: name.to_string(), kind, rollers: None, radius: None, rate: None }
    }
}

#[derive(Clone, Copy)]
pub(super) enum Angle {
    /// Orientation over q (fixed, a steering angle, or a function of the steering angles).
    Of(Id),
    /// Orientation atan2(v_y, v_x) over q of the centre's velocity (v_x, v_y) under one unit
    /// of the one driving input: the wheel rolls at |v| per unit, which needs no atan2.
    Along(Id, (Id, Id)),
    /// Orientation of the velocity of the wheel centre under the commanded u_p.
    FollowsMotion,
}

/// Body velocity (forward, lateral, yaw rate) of one unit of a driving input, body frame.
pub(super) type Twist = [Id; 3];

/// A base in body terms.
pub(super) struct BodyModel {
    pub twists: Vec<Twist>,
    pub wheels: Vec<BodyWheel>,
    /// Campion's type (δm, δs), where the kind knows it.
    pub class: Option<(usize, usize)>,
    /// The distance from a pole of G_p (see [`super::wheels::singularity`]).
    pub singularity: Option<Id>,
}

/// The known base kinds, for messages.
const KINDS: &str = "wheels, car_like, cycab_like, justin_like, differential_drive, custom";

fn default_names(names: &[&str]) -> Vec<String> {
    names.iter().map(|n| n.to_string()).collect()
}

impl Loader<'_> {
    /// Declares pose, steering and base inputs; returns the kind, the body frame if the
    /// kind defines one, and the columns of G_p.
    pub(super) fn base(&mut self, c: Cursor<'_>) -> Result<(String, Option<Frame>, Vec<Vec<Id>>)> {
        let kind = c.field("kind", |k| k.str().map(str::to_string))?;
        let body = match kind.as_str() {
            "car_like" => self.car_like(c)?,
            "cycab_like" => self.cycab_like(c)?,
            "justin_like" => self.justin_like(c)?,
            "differential_drive" => self.differential_drive(c)?,
            "wheels" => {
                let base = self.wheel_base(c)?;
                self.castors = base.castors;
                self.base_expansion = Some(base.expansion);
                let (frame, columns) = self.place(base.body);
                self.drive_units = base.drive_units;
                return Ok((kind, Some(frame), columns));
            }
            "custom" => return self.custom_base(c).map(|(f, g)| (kind, f, g)),
            other => {
                let hint = super::json::closest(other, &KINDS.split(", ").collect::<Vec<_>>())
                    .map_or(String::new(), |s| format!("; did you mean `{s}`?"));
                return c
                    .field("kind", |k| Err(k.error(format!("unknown base kind `{other}` (known: {KINDS}){hint}"))));
            }
        };
        let (frame, columns) = self.place(body);
        Ok((kind, Some(frame), columns))
    }

    /// Names of pose, steering and inputs, with defaults, declared in that order.
    fn base_names(&mut self, c: Cursor<'_>, steering: &[&str], drive: &[&str], steer_inputs: &[&str]) -> Result<()> {
        let pose =
            c.optional("pose", |p| names_list(p, Some(3)))?.unwrap_or_else(|| default_names(&["x", "y", "theta"]));
        let one_or_list = |c: Cursor<'_>, n: usize| {
            if n == 1 && c.value.is_string() {
                Ok(vec![super::load::identifier(c)?])
            } else {
                names_list(c, Some(n))
            }
        };
        let key = |single: &'static str, many: &'static str, n: usize| if n == 1 { single } else { many };
        let steering_names = c
            .optional(key("steering", "steering", steering.len()), |s| one_or_list(s, steering.len()))?
            .unwrap_or_else(|| default_names(steering));
        let drive_names = c
            .optional(key("drive_input", "drive_inputs", drive.len()), |s| one_or_list(s, drive.len()))?
            .unwrap_or_else(|| default_names(drive));
        let steer_names = c
            .optional(key("steering_input", "steering_inputs", steer_inputs.len()), |s| {
                one_or_list(s, steer_inputs.len())
            })?
            .unwrap_or_else(|| default_names(steer_inputs));
        self.declare_base(c, &pose, &steering_names)?;
        self.pose_units = vec!["m", "m", "rad"];
        self.declare_inputs(c, &drive_names, &steer_names)
    }

    /// `drive: "front" | "rear"`: true for front.
    fn front_drive(c: Cursor<'_>) -> Result<bool> {
        c.field("drive", |d| match d.str()? {
            "front" => Ok(true),
            "rear" => Ok(false),
            other => Err(d.error(format!("unknown drive `{other}` (expected `front` or `rear`)"))),
        })
    }

    /// Car-like base (paper Sect. II type 1, Sect. V): reference point at the middle of the
    /// rear axle, front steering wheel at `wheelbase` ℓ along the body axis.
    fn car_like(&mut self, c: Cursor<'_>) -> Result<BodyModel> {
        c.only(&["kind", "drive", "wheelbase", "pose", "steering", "drive_input", "steering_input"])?;
        let front = Self::front_drive(c)?;
        self.base_names(c, &["phi"], &["v"], &["omega"])?;
        let l = c.field("wheelbase", |w| self.positive_length(w))?;
        let g = &mut self.graph;
        let phi = self.steering[0].node;
        let (cp, sp) = (g.call(Func::Cos, phi), g.call(Func::Sin, phi));
        let zero = g.zero();
        let twist = if front {
            // The front wheel drives: the body moves with cos φ of the wheel speed.
            [cp, zero, g.div(sp, l)]
        } else {
            // tan φ as sin φ / cos φ: the sine and cosine come from the function's one batch
            // of angles, where tan would be a call of its own (glibc's tanf alone cost more
            // than the batch; a Cortex-M computes it in software).
            let one = g.one();
            let tp = g.div(sp, cp);
            [one, zero, g.div(tp, l)]
        };
        let wheels = vec![
            BodyWheel::plain("rear", WheelKind::Fixed, zero, zero, Angle::Of(zero)),
            BodyWheel::plain("front", WheelKind::Independent, l, zero, Angle::Of(phi)),
        ];
        self.sketch_length = Some(l);
        let k = [sym_c(g, zero, zero, zero), sym_c(g, l, zero, phi)];
        let reference = if front { sym_j(g, l, zero, phi) } else { sym_j(g, zero, zero, zero) };
        let singularity = Some(singularity(g, &k, &[reference]));
        Ok(BodyModel { twists: vec![twist], wheels, class: Some((1, 1)), singularity })
    }

    /// Cycab-like base (type 2): steering wheels at `front_axle` ahead of and `rear_axle`
    /// behind the reference point, one of them driven.
    fn cycab_like(&mut self, c: Cursor<'_>) -> Result<BodyModel> {
        c.only(&["kind", "drive", "front_axle", "rear_axle", "pose", "steering", "drive_input", "steering_inputs"])?;
        let front = Self::front_drive(c)?;
        self.base_names(c, &["phi_f", "phi_r"], &["v"], &["omega_f", "omega_r"])?;
        let a = c.field("front_axle", |w| self.expr(w, PARAMS))?;
        let b = c.field("rear_axle", |w| self.expr(w, PARAMS))?;
        let (va, vb) = (self.param_value(a), self.param_value(b));
        if (va + vb).is_nan() || va + vb <= 0.0 {
            return c.field("rear_axle", |w| {
                Err(w.error(format!("the wheels coincide: front_axle + rear_axle = {} must be positive", va + vb)))
            });
        }
        let g = &mut self.graph;
        let zero = g.zero();
        let minus_b = g.neg(b);
        let (phi_f, phi_r) = (self.steering[0].node, self.steering[1].node);
        let wheels = vec![
            BodyWheel::plain("front", WheelKind::Independent, a, zero, Angle::Of(phi_f)),
            BodyWheel::plain("rear", WheelKind::Independent, minus_b, zero, Angle::Of(phi_r)),
        ];
        let (driven, other) = if front { (0, 1) } else { (1, 0) };
        let twist = two_wheel_twist(g, &wheels, driven, other);
        self.sketch_length = Some(g.add(a, b));
        let k = [sym_c(g, a, zero, phi_f), sym_c(g, minus_b, zero, phi_r)];
        let reference = if front { sym_j(g, a, zero, phi_f) } else { sym_j(g, minus_b, zero, phi_r) };
        let singularity = Some(singularity(g, &k, &[reference]));
        Ok(BodyModel { twists: vec![twist], wheels, class: Some((1, 2)), singularity })
    }

    /// Justin-like base (type 3): three or more steering wheels anywhere on the body. With
    /// `steered: 2`, wheels 1 and 2 are steered independently and wheel 1 drives (μ_φ = 2,
    /// μ_p = 1); every other wheel is turned towards the instantaneous centre of rotation.
    /// With `steered: 1`, wheel 1 is steered and driven and the body also turns about it
    /// (μ_φ = 1, μ_p = 2: forward speed v of wheel 1 and yaw rate ω); the other wheels follow
    /// the commanded motion.
    fn justin_like(&mut self, c: Cursor<'_>) -> Result<BodyModel> {
        c.only(&[
            "kind",
            "steered",
            "wheels",
            "pose",
            "steering",
            "drive_input",
            "drive_inputs",
            "steering_input",
            "steering_inputs",
        ])?;
        let steered = c.field("steered", |s| match s.number()? {
            1.0 => Ok(1),
            2.0 => Ok(2),
            _ => Err(s.error("expected 1 or 2 independently steered wheels")),
        })?;
        let positions = c.field("wheels", |w| {
            let list = w.each(|e| {
                e.only(&["x", "y"])?;
                Ok((e.field("x", |x| self.expr(x, PARAMS))?, e.field("y", |y| self.expr(y, PARAMS))?))
            })?;
            if list.len() < 3 {
                return Err(w.error(format!("a Justin-like base has at least 3 wheels, found {}", list.len())));
            }
            let at: Vec<(f64, f64)> = list.iter().map(|&(x, y)| (self.param_value(x), self.param_value(y))).collect();
            for (i, a) in at.iter().enumerate() {
                for (j, b) in at.iter().enumerate().take(i) {
                    if (a.0 - b.0).hypot(a.1 - b.1) < 1e-9 {
                        return Err(w.error(format!("wheels {j} and {i} are at the same place ({}, {})", a.0, a.1)));
                    }
                }
            }
            Ok(list)
        })?;
        if steered == 2 {
            self.base_names(c, &["phi_1", "phi_2"], &["v"], &["omega_1", "omega_2"])?;
        } else {
            self.base_names(c, &["phi"], &["v", "omega"], &["omega_phi"])?;
        }
        let g = &mut self.graph;
        let mut wheels: Vec<BodyWheel> = positions
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| {
                let (angle, kind) = if i < steered {
                    (Angle::Of(self.steering[i].node), WheelKind::Independent)
                } else if steered == 2 {
                    (Angle::FollowsMotion, WheelKind::Coordinated)
                } else {
                    (Angle::FollowsMotion, WheelKind::FollowsMotion)
                };
                BodyWheel::plain(&format!("wheel_{}", i + 1), kind, x, y, angle)
            })
            .collect();
        // Drawn as long as twice the distance of the farthest wheel along the body axis:
        // max(m, |x|) = (m + |x| + |m − |x||) / 2.
        let half = g.constant(0.5);
        let farthest = positions.iter().fold(g.zero(), |m, &(x, _)| {
            let a = g.call(Func::Abs, x);
            let (sum, diff) = (g.add(m, a), g.sub(m, a));
            let spread = g.call(Func::Abs, diff);
            let twice = g.add(sum, spread);
            g.mul(half, twice)
        });
        let reach = g.add(farthest, farthest);
        self.sketch_length = Some(reach);
        let twists = if steered == 2 {
            let twist = two_wheel_twist(g, &wheels, 0, 1);
            // Per unit drive the motion depends on φ only: so do the dependent orientations.
            for wheel in &mut wheels[2..] {
                let (vx, vy) = wheel_velocity(g, &twist, wheel.x, wheel.y);
                wheel.angle = Angle::Along(g.atan2(vy, vx), (vx, vy));
            }
            vec![twist]
        } else {
            // Forward speed of wheel 1 along its heading, and yaw rate about its centre.
            let phi = self.steering[0].node;
            let (cp, sp) = (g.call(Func::Cos, phi), g.call(Func::Sin, phi));
            let (x1, y1) = (wheels[0].x, wheels[0].y);
            let zero = g.zero();
            let one = g.one();
            let minus_x1 = g.neg(x1);
            vec![[cp, sp, zero], [y1, minus_x1, one]]
        };
        let (w1, w2) = (&wheels[0], &wheels[1]);
        let (p1, p2) = (self.steering[0].node, self.steering.get(1).map(|v| v.node));
        let (k, l) = match p2 {
            Some(p2) => (vec![sym_c(g, w1.x, w1.y, p1), sym_c(g, w2.x, w2.y, p2)], vec![sym_j(g, w1.x, w1.y, p1)]),
            None => {
                let (z, o) = (g.zero(), g.one());
                (vec![sym_c(g, w1.x, w1.y, p1)], vec![sym_j(g, w1.x, w1.y, p1), [z, z, o]])
            }
        };
        let singularity = Some(singularity(g, &k, &l));
        if steered == 1 {
            self.declare_drive_rates(c)?;
        }
        let class = if steered == 2 { (1, 2) } else { (2, 1) };
        Ok(BodyModel { twists, wheels, class: Some(class), singularity })
    }

    /// Differential drive: two fixed wheels on one axle, `track` apart, centred on the
    /// reference point (μ_φ = 0); inputs forward speed v and yaw rate ω.
    fn differential_drive(&mut self, c: Cursor<'_>) -> Result<BodyModel> {
        c.only(&["kind", "track", "pose", "drive_inputs"])?;
        self.base_names(c, &[], &["v", "omega"], &[])?;
        let track = c.field("track", |w| self.positive_length(w))?;
        let g = &mut self.graph;
        let (zero, one) = (g.zero(), g.one());
        let half = g.constant(0.5);
        let y = g.mul(half, track);
        let minus_y = g.neg(y);
        let wheels = vec![
            BodyWheel::plain("left", WheelKind::Fixed, zero, y, Angle::Of(zero)),
            BodyWheel::plain("right", WheelKind::Fixed, zero, minus_y, Angle::Of(zero)),
        ];
        self.sketch_length = Some(track);
        let k = [sym_c(g, zero, y, zero)];
        let singularity = Some(singularity(g, &k, &[[one, zero, zero], [zero, zero, one]]));
        Ok(BodyModel { twists: vec![[one, zero, zero], [zero, zero, one]], wheels, class: Some((2, 0)), singularity })
    }

    /// The body model in the world plane: G_p's columns R(θ) (v_x, v_y) and ω, the drawn
    /// wheels, and each wheel's commands (orientation and rolling speed).
    fn place(&mut self, body: BodyModel) -> (Frame, Vec<Vec<Id>>) {
        // A driving input that moves the body's reference point is a speed, one that only
        // turns it a yaw rate.
        self.drive_units = body
            .twists
            .iter()
            .map(|t| if [t[0], t[1]].iter().all(|&v| self.graph.as_const(v) == Some(0.0)) { "rad/s" } else { "m/s" })
            .collect();
        let g = &mut self.graph;
        let (x, y, theta) = (self.pose[0].node, self.pose[1].node, self.pose[2].node);
        let (ct, st) = (g.call(Func::Cos, theta), g.call(Func::Sin, theta));
        let rotate = |g: &mut Graph, px: Id, py: Id| {
            let (a, b) = (g.mul(ct, px), g.mul(st, py));
            let (c, d) = (g.mul(st, px), g.mul(ct, py));
            (g.sub(a, b), g.add(c, d))
        };
        let columns: Vec<Vec<Id>> = body
            .twists
            .iter()
            .map(|&[vx, vy, w]| {
                let (wx, wy) = rotate(g, vx, vy);
                vec![wx, wy, w]
            })
            .collect();
        let phi: Vec<(crate::expr::Sym, Id)> = self
            .steering
            .iter()
            .zip(&self.steer_inputs)
            .filter_map(|(p, u)| match g.node(p.node) {
                crate::expr::Node::Sym(s) => Some((*s, u.node)),
                _ => None,
            })
            .collect();
        let u_p: Vec<Id> = self.drive_inputs.iter().map(|v| v.node).collect();
        let u_p_dot: Vec<Id> = self.drive_rates.iter().map(|v| v.node).collect();
        for wheel in &body.wheels {
            let (dx, dy) = rotate(g, wheel.x, wheel.y);
            let centre = [g.add(x, dx), g.add(y, dy)];
            // A wheel whose orientation follows the motion is drawn straight: its
            // orientation needs u_p (see `wheel_angles`).
            let angle = match wheel.angle {
                Angle::Of(a) | Angle::Along(a, _) => a,
                Angle::FollowsMotion => g.zero(),
            };
            self.sketch.wheels.push([centre[0], centre[1], g.add(theta, angle)]);
            // Rolling speed along the wheel: its heading times the centre's body velocity.
            let velocities: Vec<(Id, Id)> =
                body.twists.iter().map(|t| wheel_velocity(g, t, wheel.x, wheel.y)).collect();
            let (angle, speed) = match (wheel.angle, wheel.rollers) {
                (Angle::Of(a), Some(gamma)) => {
                    // A Swedish wheel rolls along its rollers' direction β + γ, at cos γ of its rim speed.
                    let gm = g.constant(gamma);
                    let b = g.add(a, gm);
                    let inv = g.constant(1.0 / gamma.cos());
                    let speeds = rolling_speeds(g, b, None, &velocities).into_iter().map(|s| g.mul(inv, s)).collect();
                    (WheelAngle::Fixed(a), speeds)
                }
                (Angle::Of(a), None) => (WheelAngle::Fixed(a), rolling_speeds(g, a, None, &velocities)),
                (Angle::Along(a, v), _) => (WheelAngle::Fixed(a), rolling_speeds(g, a, Some(v), &velocities)),
                (Angle::FollowsMotion, _) => (WheelAngle::Follows(velocities.clone()), Vec::new()),
            };
            let rate = match (wheel.rate, &angle) {
                (Some(r), _) => r,
                (None, WheelAngle::Fixed(a)) => crate::expr::diff::directional(g, &[*a], &phi)[0],
                (None, WheelAngle::Follows(v)) => follow_rate(g, v, &u_p, &u_p_dot, &phi),
            };
            self.wheels.push(Wheel {
                name: wheel.name.clone(),
                kind: wheel.kind,
                angle,
                speed,
                radius: wheel.radius,
                steering_rate: rate,
            });
        }
        self.base_class = body.class;
        self.sketch.body = Some(([x, y, theta], self.sketch_length.unwrap_or_else(|| g.zero())));
        self.set_singularity(body.singularity);
        (Frame { x, y, heading: theta }, columns)
    }

    /// The base's distance from a pole, signed to be positive at zero steering (the nominal
    /// configuration).
    fn set_singularity(&mut self, s: Option<Id>) {
        let Some(s) = s else { return };
        let values = self.param_values();
        let graph = &self.graph;
        let at_rest = crate::expr::eval::eval(graph, &[s], &|v| match graph.symbol(v).kind {
            crate::expr::SymKind::Param(i) => values[i],
            _ => 0.0,
        })[0];
        self.base_singularity = Some(if at_rest < 0.0 { self.graph.neg(s) } else { s });
    }

    pub(super) fn custom_base(&mut self, c: Cursor<'_>) -> Result<(Option<Frame>, Vec<Vec<Id>>)> {
        c.only(&["kind", "pose", "steering", "drive_inputs", "steering_inputs", "gp_columns", "frame", "wheels"])?;
        let pose = c.field("pose", |p| names_list(p, None))?;
        let steering = c.field("steering", |p| names_list(p, None))?;
        let drive = c.field("drive_inputs", |p| names_list(p, None))?;
        let steer = c.field("steering_inputs", |p| names_list(p, Some(steering.len())))?;
        if pose.is_empty() {
            return c.field("pose", |p| Err(p.error("a base needs at least one pose variable")));
        }
        if drive.is_empty() {
            return c.field("drive_inputs", |p| Err(p.error("a base needs at least one driving input")));
        }
        self.declare_base(c, &pose, &steering)?;
        self.declare_inputs(c, &drive, &steer)?;
        self.pose_units = vec![""; pose.len()];
        self.drive_units = vec![""; drive.len()];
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
            let [x, y, heading] = self.exprs(f, BASE_STATE, "three expressions: x, y and heading of the body frame")?;
            Ok(Frame { x, y, heading })
        })?;
        // Wheels in the world plane, [x, y, heading] over the base state: drawn, and their
        // rolling constraints checked by the test suite like those of the built-in kinds.
        c.optional("wheels", |w| {
            w.each(|wheel| {
                let w = self.exprs(wheel, BASE_STATE, "three expressions: x, y and heading of the wheel")?;
                self.sketch.wheels.push(w);
                Ok(())
            })
        })?;
        Ok((frame, columns))
    }
}

/// A wheel's rolling speed at orientation `angle` per unit of each driving input, from its
/// centre's velocities: cos a v_x + sin a v_y, or |v| for the velocity `along` whose direction
/// the orientation is (cos(atan2(v_y, v_x)) v_x + sin(atan2(v_y, v_x)) v_y = |v|, at v = 0
/// too, where atan2 gives 0).
fn rolling_speeds(g: &mut Graph, angle: Id, along: Option<(Id, Id)>, velocities: &[(Id, Id)]) -> Vec<Id> {
    velocities
        .iter()
        .map(|&(vx, vy)| {
            if along == Some((vx, vy)) {
                let (p, q) = (g.powi(vx, 2), g.powi(vy, 2));
                let n = g.add(p, q);
                return g.call(Func::Sqrt, n);
            }
            let (ca, sa) = (g.call(Func::Cos, angle), g.call(Func::Sin, angle));
            let (p, q) = (g.mul(ca, vx), g.mul(sa, vy));
            g.add(p, q)
        })
        .collect()
}

/// The steering rate of a wheel that points along its centre's velocity (X, Y) = Σ_i u_p,i
/// (X_i, Y_i)(φ): β̇ = (X Ẏ − Y Ẋ) / (X² + Y²), Ẋ = Σ_i (u̇_p,i X_i + u_p,i ∂X_i/∂φ u_φ).
fn follow_rate(g: &mut Graph, v: &[(Id, Id)], u_p: &[Id], u_p_dot: &[Id], phi: &[(crate::expr::Sym, Id)]) -> Id {
    let (mut x, mut y, mut xd, mut yd) = (g.zero(), g.zero(), g.zero(), g.zero());
    for (i, &(vx, vy)) in v.iter().enumerate() {
        let d = crate::expr::diff::directional(g, &[vx, vy], phi);
        let terms = [(vx, u_p[i]), (vy, u_p[i]), (vx, u_p_dot[i]), (vy, u_p_dot[i]), (d[0], u_p[i]), (d[1], u_p[i])];
        let [a, b, c, e, f, h] = terms.map(|(p, q)| g.mul(p, q));
        x = g.add(x, a);
        y = g.add(y, b);
        let sx = g.add(c, f);
        let sy = g.add(e, h);
        xd = g.add(xd, sx);
        yd = g.add(yd, sy);
    }
    let (p, q) = (g.mul(x, yd), g.mul(y, xd));
    let num = g.sub(p, q);
    let (xx, yy) = (g.powi(x, 2), g.powi(y, 2));
    let den = g.add(xx, yy);
    g.div(num, den)
}

/// Body-frame velocity of the point (px, py) under a unit twist.
fn wheel_velocity(g: &mut Graph, twist: &Twist, px: Id, py: Id) -> (Id, Id) {
    let [vx, vy, w] = *twist;
    let (a, b) = (g.mul(w, py), g.mul(w, px));
    (g.sub(vx, a), g.add(vy, b))
}

/// The twist of a unit speed of wheel `driven` along its heading, with wheel `other` rolling
/// without slip: ω = sin(β_d − β_o) / (d_o · (p_d − p_o)), v_origin = d_d − ω J p_d.
fn two_wheel_twist(g: &mut Graph, wheels: &[BodyWheel], driven: usize, other: usize) -> Twist {
    let angle = |w: &BodyWheel| match w.angle {
        Angle::Of(a) | Angle::Along(a, _) => a,
        Angle::FollowsMotion => unreachable!("both wheels of the twist are steered"),
    };
    let (bd, bo) = (angle(&wheels[driven]), angle(&wheels[other]));
    let (pd, po) = (&wheels[driven], &wheels[other]);
    let (cd, sd) = (g.call(Func::Cos, bd), g.call(Func::Sin, bd));
    let (co, so) = (g.call(Func::Cos, bo), g.call(Func::Sin, bo));
    let diff = g.sub(bd, bo);
    let num = g.call(Func::Sin, diff);
    let (dx, dy) = (g.sub(pd.x, po.x), g.sub(pd.y, po.y));
    let (a, b) = (g.mul(co, dx), g.mul(so, dy));
    let den = g.add(a, b);
    let w = g.div(num, den);
    let (wy, wx) = (g.mul(w, pd.y), g.mul(w, pd.x));
    [g.add(cd, wy), g.sub(sd, wx), w]
}
