//! The validated model: symbols and expressions of one robot, ready for derivation.

use crate::expr::{Graph, Id};

/// A named symbol of the model and its node.
#[derive(Clone, Debug)]
pub struct Var {
    /// Its name.
    pub name: String,
    /// Its symbol node.
    pub node: Id,
}

/// A parameter with its default value (SI units).
#[derive(Clone, Debug)]
pub struct Param {
    /// Its name.
    pub name: String,
    /// The model file's value.
    pub value: f64,
    /// Its symbol node.
    pub node: Id,
}

/// One task coordinate.
#[derive(Clone, Debug)]
pub struct Output {
    /// Its name.
    pub name: String,
    /// Its expression in q.
    pub expr: Id,
}

/// The orientation of a geometric pose task (`"orientation": "geometric"`): the task's rows
/// `row`, `row + 1`, `row + 2` are the rotation vector of `rotation` in t and the world angular
/// velocity ω in ṫ.
#[derive(Clone, Debug)]
pub struct Orientation {
    /// The first of the three rotation rows of the task.
    pub row: usize,
    /// The end effector's rotation matrix in the world, by rows.
    pub rotation: [[Id; 3]; 3],
    /// ω = Σ_k w_k q̇_k: one column w_k per configuration variable (q_m, p, φ).
    pub angular: Vec<[Id; 3]>,
}

/// Geometry for drawing the robot and for checking its wheels, as expressions of q.
#[derive(Clone, Debug, Default)]
pub struct Sketch {
    /// Body frame (x, y, heading) and the body length to draw, if the base kind knows them.
    pub body: Option<([Id; 3], Id)>,
    /// Each wheel's centre and heading (x, y, ψ) in the world plane.
    pub wheels: Vec<[Id; 3]>,
    /// The arm's joints and end effector in the world plane, from the mount point on.
    pub links: Vec<[Id; 2]>,
    /// The height z of each of `links`, for spatial arms (empty for planar ones).
    pub heights: Vec<Id>,
}

impl Sketch {
    /// The points of a spatial arm: (x, y) into `links`, z into `heights`.
    pub fn set_spatial_links(&mut self, points: &[[Id; 3]]) {
        self.links = points.iter().map(|p| [p[0], p[1]]).collect();
        self.heights = points.iter().map(|p| p[2]).collect();
    }

    /// All expressions in the order the generated `sketch` function returns them:
    /// body (x, y, heading, length), then wheels (x, y, ψ), then link points (x, y), then
    /// their heights z (spatial arms).
    pub fn flatten(&self) -> Vec<Id> {
        let mut out = Vec::new();
        if let Some((frame, length)) = &self.body {
            out.extend(frame);
            out.push(*length);
        }
        out.extend(self.wheels.iter().flatten());
        out.extend(self.links.iter().flatten());
        out.extend(&self.heights);
        out
    }
}

/// What a wheel's orientation command depends on.
#[derive(Clone, Debug)]
pub enum WheelAngle {
    /// A function of q: the wheel's angle w.r.t. the body axis.
    Fixed(Id),
    /// The direction of the centre's body velocity Σ_j u_p,j (v_x, v_y)_j, one pair per
    /// driving input: the wheel is turned to follow the commanded motion.
    Follows(Vec<(Id, Id)>),
}

/// A built wheel's type, as the checks and `WHEEL_KINDS` name it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WheelKind {
    /// A fixed conventional wheel.
    Fixed,
    /// A centred steerable wheel whose angle is a steering state φ_j.
    Independent,
    /// A centred steerable wheel turned so that its axle passes through the ICR.
    Coordinated,
    /// A centred steerable wheel turned along its centre's commanded velocity.
    FollowsMotion,
    /// A Swedish (mecanum, omni) wheel with its rollers at γ (rad) to the wheel plane.
    Swedish(f64),
}

impl WheelKind {
    /// The name `WHEEL_KINDS` gives it.
    pub fn name(self) -> &'static str {
        match self {
            WheelKind::Fixed => "fixed",
            WheelKind::Independent => "independent",
            WheelKind::Coordinated => "coordinated",
            WheelKind::FollowsMotion => "follows_motion",
            WheelKind::Swedish(_) => "swedish",
        }
    }
}

/// One wheel of a built-in base, for the wheel commands.
#[derive(Clone, Debug)]
pub struct Wheel {
    /// Its name.
    pub name: String,
    /// Its type.
    pub kind: WheelKind,
    /// How its orientation is found.
    pub angle: WheelAngle,
    /// For a `Fixed` wheel, its rolling speed per unit of each driving input.
    pub speed: Vec<Id>,
    /// Its radius, if the model gives one.
    pub radius: Option<Id>,
    /// Its steering rate β̇ over q, u_φ (and u_p, u̇_p for a wheel that follows the motion);
    /// 0 for fixed and Swedish wheels.
    pub steering_rate: Id,
}

/// A passive off-centred wheel (castor): its swivel angle ψ is a state outside q.
#[derive(Clone, Debug)]
pub struct Castor {
    /// Its name.
    pub name: String,
    /// Its swivel angle ψ w.r.t. the body axis (a symbol of kind `Castor`).
    pub angle: Var,
    /// ψ̇ over q, ψ and u_p.
    pub rate: Id,
    /// Its rim speed over q, ψ and u_p (m/s).
    pub speed: Id,
    /// Its radius, if the model gives one.
    pub radius: Option<Id>,
    /// Its steering axis (x, y) and offset d in the body frame at the model's values.
    pub geometry: [f64; 3],
}

/// A robot as the paper models it: q = (q_m, p, φ), q̇_m = u_m, ṗ = G_p(q_b) u_p, φ̇ = u_φ,
/// and a task t = f(q_m, p).
#[derive(Clone, Debug)]
pub struct Robot {
    /// Module name, a Rust identifier.
    pub name: String,
    /// Free text from the model file.
    pub description: String,
    /// The model file, as given to the loader.
    pub file: String,
    /// Built-in kinds (or `custom`) of base, arm and task, for documentation.
    pub base_kind: String,
    /// Kind of arm.
    pub arm_kind: String,
    /// Kind of task.
    pub task_kind: String,
    /// Every expression of the model.
    pub graph: Graph,
    /// Parameters, in declaration order.
    pub params: Vec<Param>,
    /// Arm joints q_m, base pose p and steering angles φ.
    pub arm: Vec<Var>,
    /// Base pose p.
    pub pose: Vec<Var>,
    /// Steering angles φ.
    pub steering: Vec<Var>,
    /// Arm joint velocities u_m, driving velocities u_p and steering velocities u_φ.
    pub arm_inputs: Vec<Var>,
    /// Driving velocities u_p.
    pub drive_inputs: Vec<Var>,
    /// Steering velocities u_φ.
    pub steer_inputs: Vec<Var>,
    /// Columns g_{p,i} of G_p, each with one entry per pose variable.
    pub gp_columns: Vec<Vec<Id>>,
    /// The task coordinates t = f(q_m, p); for a geometric pose the three rotation rows are
    /// placeholders (zero) and `orientation` holds what they stand for.
    pub task: Vec<Output>,
    /// The orientation of a geometric pose task.
    pub orientation: Option<Orientation>,
    /// For a spatial task over a DH or URDF chain, each arm joint's column of the position
    /// rows 0–2 (a × (p − o) for a revolute joint, a for a prismatic one), read off the chain:
    /// linear in the chain's length where differentiating the position is quadratic.
    pub position_columns: Option<Vec<[Id; 3]>>,
    /// Drawing geometry.
    pub sketch: Sketch,
    /// The wheels of a built-in base (empty for custom bases).
    pub wheels: Vec<Wheel>,
    /// The castors of a `wheels` base.
    pub castors: Vec<Castor>,
    /// u̇_p's symbols, declared where a wheel's steering rate reads them.
    pub drive_rates: Vec<Var>,
    /// Campion's type (δm, δs) of a built-in base.
    pub base_class: Option<(usize, usize)>,
    /// The base's distance from a pole of G_p (0 at one), for a `wheels` base.
    pub base_singularity: Option<Id>,
    /// A `wheels` base's wheel list and drive inputs as JSON (a preset expanded).
    pub base_expansion: Option<String>,
    /// Ranges and bounds of the inputs (`limits` in the model file).
    pub limits: super::limits::Limits,
    /// Files read besides the model file (a `urdf` arm's URDF), for rebuilds.
    pub sources: Vec<std::path::PathBuf>,
    /// The unit of each configuration variable: `m`, `rad`, or empty where the model does
    /// not say (custom arms and bases).
    pub config_units: Vec<&'static str>,
    /// The unit of each input: `m/s`, `rad/s`, or empty.
    pub input_units: Vec<&'static str>,
    /// The unit of each task coordinate: `m`, `rad`, or empty (custom tasks).
    pub task_units: Vec<&'static str>,
}

impl Robot {
    /// The task coordinates that are angles read off atan2 (a planar pose's heading, Euler
    /// angles; not a geometric pose's rotation rows), one bit each: the laws take their errors
    /// the short way (`nmm_runtime::Kinematics::ANGLES`).
    pub fn angle_mask(&self) -> u64 {
        let rotation = self.orientation.as_ref().map(|o| o.row..o.row + 3);
        self.task_units
            .iter()
            .enumerate()
            .filter(|(i, u)| **u == "rad" && *i < 64 && !rotation.as_ref().is_some_and(|r| r.contains(i)))
            .fold(0, |m, (i, _)| m | 1 << i)
    }

    /// The configuration q in the model's order: arm joints, then pose, then steering.
    pub fn configuration(&self) -> impl Iterator<Item = &Var> {
        self.arm.iter().chain(&self.pose).chain(&self.steering)
    }

    /// The inputs u = (u_m, u_p, u_φ) in order.
    pub fn inputs(&self) -> impl Iterator<Item = &Var> {
        self.arm_inputs.iter().chain(&self.drive_inputs).chain(&self.steer_inputs)
    }

    /// ν_q, the number of configuration variables.
    pub fn nq(&self) -> usize {
        self.arm.len() + self.pose.len() + self.steering.len()
    }

    /// Dimensions (ν_q, μ_m, ν_p, μ_p, μ_φ, σ_t).
    pub fn dims(&self) -> Dims {
        Dims {
            nq: self.nq(),
            nm: self.arm.len(),
            np: self.pose.len(),
            mp: self.drive_inputs.len(),
            nphi: self.steering.len(),
            nt: self.task.len(),
        }
    }
}

/// The dimensions of a model in the paper's notation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    /// ν_q = ν_m + ν_p + ν_φ.
    pub nq: usize,
    /// ν_m = μ_m, arm joints.
    pub nm: usize,
    /// ν_p, pose variables of the base.
    pub np: usize,
    /// μ_p, driving inputs.
    pub mp: usize,
    /// ν_φ = μ_φ, steering angles.
    pub nphi: usize,
    /// σ_t, task coordinates.
    pub nt: usize,
}

impl Dims {
    /// μ_m + μ_p, the columns of J̄.
    pub fn nbar(&self) -> usize {
        self.nm + self.mp
    }

    /// μ_u = μ_m + μ_p + μ_φ, the inputs.
    pub fn nu(&self) -> usize {
        self.nm + self.mp + self.nphi
    }
}
