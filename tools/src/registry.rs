//! Every model behind one dynamic interface, [`Model`], for the command line and the checks.
//!
//! A generated module becomes an [`Entry`] through [`registry_entry!`](crate::registry_entry); the builder's registry
//! file lists one per model file, so a new file in `models/` appears in `nmm models` and in the
//! derivative tests with no other change. A model file loaded at run time becomes a
//! [`crate::interpret::Interpreted`] model, which implements [`Model`] too.

use nmm_runtime::nalgebra::{RealField, SMatrix, SVector};

/// The dimensions of a model in the paper's notation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    /// ν_q
    pub nq: usize,
    /// μ_m = ν_m
    pub nm: usize,
    /// ν_p
    pub np: usize,
    /// μ_φ = ν_φ
    pub nphi: usize,
    /// μ_p
    pub mp: usize,
    /// σ_t
    pub nt: usize,
}

impl Dims {
    /// μ_u = μ_m + μ_p + μ_φ.
    pub fn nu(&self) -> usize {
        self.nm + self.mp + self.nphi
    }
}

/// The scalar type a model is evaluated or simulated in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    /// Double precision.
    F64,
    /// Single precision, as on a microcontroller's FPU.
    F32,
}

/// One generated function with a single output, named as the generated module and
/// `nmm eval` name it: what [`Model::evaluate`] computes alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Function {
    /// t = f(q).
    F,
    /// J_m = ∂f/∂q_m, σ_t × μ_m.
    Jm,
    /// J_p = ∂f/∂p, σ_t × ν_p.
    Jp,
    /// G_p(q), ν_p × μ_p.
    Gp,
    /// J̄ = (J_m  J_p G_p), σ_t × (μ_m + μ_p).
    Jbar,
    /// ∂G_p/∂φ_i, μ_φ matrices of ν_p × μ_p.
    DgpDphi,
    /// A(q, u_p) of eq. (9), σ_t × μ_u.
    A,
    /// b(q, u_m, u_p) of eq. (9), σ_t.
    B,
    /// H = sqrt(det J̄ J̄ᵀ).
    H,
    /// ∇_q H, ν_q.
    GradH,
    /// The bounded manipulability H̃.
    HBounded,
    /// ∇_q H̃, ν_q.
    GradHBounded,
    /// Each wheel's orientation w.r.t. the body under u_p.
    WheelAngles,
    /// Each wheel's rolling speed under u_p.
    WheelSpeeds,
}

impl Function {
    /// Every function, in the order the generated module lists them.
    pub const ALL: [Function; 14] = [
        Function::F,
        Function::Jm,
        Function::Jp,
        Function::Gp,
        Function::Jbar,
        Function::DgpDphi,
        Function::A,
        Function::B,
        Function::H,
        Function::GradH,
        Function::HBounded,
        Function::GradHBounded,
        Function::WheelAngles,
        Function::WheelSpeeds,
    ];

    /// The generated function's name.
    pub fn name(self) -> &'static str {
        match self {
            Function::F => "f",
            Function::Jm => "jm",
            Function::Jp => "jp",
            Function::Gp => "gp",
            Function::Jbar => "jbar",
            Function::DgpDphi => "dgp_dphi",
            Function::A => "a",
            Function::B => "b",
            Function::H => "h",
            Function::GradH => "grad_h",
            Function::HBounded => "h_bounded",
            Function::GradHBounded => "grad_h_bounded",
            Function::WheelAngles => "wheel_angles",
            Function::WheelSpeeds => "wheel_speeds",
        }
    }

    /// The function called `name`.
    pub fn from_name(name: &str) -> Option<Function> {
        Function::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Which of u_m and u_p it reads besides q.
    pub fn reads(self) -> (bool, bool) {
        match self {
            Function::A | Function::WheelAngles | Function::WheelSpeeds => (false, true),
            Function::B => (true, true),
            _ => (false, false),
        }
    }

    /// The shape of its output for a model of dimensions `d` whose output has `len` entries
    /// (the wheel functions' length is the model's wheel count): empty for a scalar, one
    /// length for a vector, rows and columns for a matrix, three for ∂G_p/∂φ.
    pub fn shape(self, d: Dims, len: usize) -> Vec<usize> {
        match self {
            Function::F | Function::B => vec![d.nt],
            Function::Jm => vec![d.nt, d.nm],
            Function::Jp => vec![d.nt, d.np],
            Function::Gp => vec![d.np, d.mp],
            Function::Jbar => vec![d.nt, d.nm + d.mp],
            Function::DgpDphi => vec![d.nphi, d.np, d.mp],
            Function::A => vec![d.nt, d.nu()],
            Function::H | Function::HBounded => vec![],
            Function::GradH | Function::GradHBounded => vec![d.nq],
            Function::WheelAngles | Function::WheelSpeeds => vec![len],
        }
    }
}

/// Refuses inputs of the wrong length for `function` of a model of dimensions `d`.
pub fn check_inputs(function: Function, d: Dims, q: &[f64], u_m: &[f64], u_p: &[f64]) -> Result<(), String> {
    let (reads_um, reads_up) = function.reads();
    for (what, v, n, read) in [("q", q, d.nq, true), ("u_m", u_m, d.nm, reads_um), ("u_p", u_p, d.mp, reads_up)] {
        if read && v.len() != n {
            return Err(format!("`{what}` needs {n} numbers, got {}", v.len()));
        }
    }
    Ok(())
}

/// Refuses batch inputs of the wrong length for `function` at `n` points (see
/// [`Model::evaluate_batch`]).
pub fn check_batch(function: Function, d: Dims, n: usize, q: &[f64], u_m: &[f64], u_p: &[f64]) -> Result<(), String> {
    if q.len() != n * d.nq {
        return Err(format!("`q` needs {n} × {} numbers, got {}", d.nq, q.len()));
    }
    let (reads_um, reads_up) = function.reads();
    for (what, v, w, read) in [("u_m", u_m, d.nm, reads_um), ("u_p", u_p, d.mp, reads_up)] {
        if read && v.len() != w && v.len() != n * w {
            return Err(format!("`{what}` needs {w} or {n} × {w} numbers, got {}", v.len()));
        }
    }
    Ok(())
}

/// Point `i`'s `width` numbers of a batch input: its i-th row, or the only one if it is shared.
pub fn batch_slice(xs: &[f64], width: usize, i: usize) -> &[f64] {
    let at = if xs.len() == width { 0 } else { i * width };
    xs.get(at..at + width).unwrap_or(&[])
}

/// [`batch_slice`] as a fixed-size vector (NaN where the input is short, which
/// [`check_batch`] rules out).
pub fn batch_row<const N: usize>(xs: &[f64], i: usize) -> SVector<f64, N> {
    let at = if xs.len() == N { 0 } else { i * N };
    SVector::from_fn(|j, _| xs.get(at + j).copied().unwrap_or(f64::NAN))
}

/// A model behind a dynamic interface: generated code ([`Entry`]) or the interpreter.
pub trait Model {
    /// Model name.
    fn name(&self) -> &str;
    /// The model file it was generated from.
    fn file(&self) -> &str;
    /// Dimensions in the paper's notation.
    fn dims(&self) -> Dims;
    /// Names of q in order.
    fn configuration(&self) -> Vec<&str>;
    /// Names of u in order.
    fn inputs(&self) -> Vec<&str>;
    /// Units of q in order (`m`, `rad`; empty where the model does not say, the default).
    fn configuration_units(&self) -> Vec<&str> {
        vec![""; self.dims().nq]
    }
    /// Units of u in order (`m/s`, `rad/s`; empty where the model does not say, the default).
    fn input_units(&self) -> Vec<&str> {
        vec![""; self.dims().nu()]
    }
    /// Units of the task coordinates (`m`, `rad`; empty where the model does not say).
    fn task_units(&self) -> Vec<&str> {
        vec![""; self.dims().nt]
    }
    /// Names of the task coordinates.
    fn task(&self) -> Vec<&str>;
    /// For a geometric pose task, the first of the three rows of t holding the rotation
    /// vector (and of ṫ holding ω); `None` for every other task (the default).
    fn rotation(&self) -> Option<usize> {
        None
    }
    /// Default parameter values, by name.
    fn params(&self) -> Vec<(&str, f64)>;
    /// The generated source of the module, if this is generated code.
    fn generated(&self) -> Option<&str>;
    /// Every object of the model at a point.
    fn eval(&self, p: &Point, scalar: Scalar) -> Result<Objects, String>;
    /// One function alone at (q, u_m, u_p) in f64, its entries row-major into `out` (cleared
    /// first); u_m and u_p are read only where [`Function::reads`] says. The default evaluates
    /// every object.
    fn evaluate(
        &self,
        function: Function,
        q: &[f64],
        u_m: &[f64],
        u_p: &[f64],
        out: &mut Vec<f64>,
    ) -> Result<(), String> {
        check_inputs(function, self.dims(), q, u_m, u_p)?;
        let d = self.dims();
        let (um, up) = function.reads();
        let p = Point {
            q: q.to_vec(),
            u_m: if um { u_m.to_vec() } else { vec![0.0; d.nm] },
            u_p: if up { u_p.to_vec() } else { vec![0.0; d.mp] },
        };
        let o = self.eval(&p, Scalar::F64)?;
        out.clear();
        match function {
            Function::F => out.extend(&o.f),
            Function::Jm => out.extend(o.jm.concat()),
            Function::Jp => out.extend(o.jp.concat()),
            Function::Gp => out.extend(o.gp.concat()),
            Function::Jbar => out.extend(o.jbar.concat()),
            Function::DgpDphi => out.extend(o.dgp_dphi.concat().concat()),
            Function::A => out.extend(o.a.concat()),
            Function::B => out.extend(&o.b),
            Function::H => out.push(o.h),
            Function::GradH => out.extend(&o.grad_h),
            Function::HBounded => out.push(o.h_bounded),
            Function::GradHBounded => out.extend(&o.grad_h_bounded),
            Function::WheelAngles => out.extend(&o.wheel_angles),
            Function::WheelSpeeds => out.extend(&o.wheel_speeds),
        }
        Ok(())
    }
    /// [`Model::evaluate`] at `n` points in one call, their results back to back in `out`:
    /// `q` holds n configurations one after the other, `u_m` and `u_p` either one (shared by
    /// every point) or n. The default calls [`Model::evaluate`] point by point.
    fn evaluate_batch(
        &self,
        function: Function,
        n: usize,
        q: &[f64],
        u_m: &[f64],
        u_p: &[f64],
        out: &mut Vec<f64>,
    ) -> Result<(), String> {
        let d = self.dims();
        check_batch(function, d, n, q, u_m, u_p)?;
        out.clear();
        let mut one = Vec::new();
        for i in 0..n {
            let (um, up) = (batch_slice(u_m, d.nm, i), batch_slice(u_p, d.mp, i));
            self.evaluate(function, batch_slice(q, d.nq, i), um, up, &mut one)?;
            out.extend_from_slice(&one);
        }
        Ok(())
    }
    /// Drawing geometry at q, in f64.
    fn sketch(&self, q: &[f64]) -> Result<Sketch, String>;
    /// The base's wheels (empty for a custom base, the default).
    fn wheel_info(&self) -> WheelInfo {
        WheelInfo::default()
    }
    /// Every motor's command at (q, u_p) with the steering rates u_φ, u̇_p and the castor
    /// angles, in f64; the default has no wheels.
    fn wheel_commands(&self, q: &[f64], u_p: &[f64], inputs: &WheelInputs) -> Result<WheelOutputs, String> {
        let _ = (q, u_p, inputs);
        Ok(WheelOutputs::default())
    }
    /// t = f(q) alone, in f64 (what finite differences of the task need; the default
    /// evaluates every object).
    fn task_at(&self, q: &[f64]) -> Result<Vec<f64>, String> {
        let d = self.dims();
        Ok(self.eval(&Point { q: q.to_vec(), u_m: vec![0.0; d.nm], u_p: vec![0.0; d.mp] }, Scalar::F64)?.f)
    }
    /// G_p(q) alone, rows, in f64.
    fn gp_at(&self, q: &[f64]) -> Result<Vec<Vec<f64>>, String> {
        let d = self.dims();
        Ok(self.eval(&Point { q: q.to_vec(), u_m: vec![0.0; d.nm], u_p: vec![0.0; d.mp] }, Scalar::F64)?.gp)
    }
    /// H(q), or H̃(q) if `bounded`, alone, in f64.
    fn h_at(&self, q: &[f64], bounded: bool) -> Result<f64, String> {
        let d = self.dims();
        let o = self.eval(&Point { q: q.to_vec(), u_m: vec![0.0; d.nm], u_p: vec![0.0; d.mp] }, Scalar::F64)?;
        Ok(if bounded { o.h_bounded } else { o.h })
    }
    /// Whether [`Model::simulate`] can run this model in `scalar` (generated code runs any
    /// scenario; the interpreter has limits), so that a run is refused before it starts.
    fn can_simulate(&self, scalar: Scalar) -> Result<(), String> {
        let _ = scalar;
        Ok(())
    }
    /// Runs a scenario (validated for this model), every logged row to `sink`.
    fn simulate(
        &self,
        s: &crate::scenario::Scenario,
        scalar: Scalar,
        sink: &mut dyn crate::sim::Sink,
    ) -> Result<(), String>;
    /// `spec`'s law on this model in f64, to be stepped by hand ([`crate::sim::Stepper`]); the
    /// default refuses, for models that only evaluate.
    fn stepper(&self, spec: &crate::scenario::ControlSpec) -> Result<Box<dyn crate::sim::Stepper>, String> {
        let _ = spec;
        Err(format!("{}: this model cannot run a law", self.name()))
    }
}

/// A point at which to evaluate a model: configuration and the inputs A and b depend on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Point {
    /// Configuration q = (q_m, p, φ).
    pub q: Vec<f64>,
    /// Arm joint velocities u_m.
    pub u_m: Vec<f64>,
    /// Driving velocities u_p.
    pub u_p: Vec<f64>,
}

/// Every object of a model at a point, matrices as rows, converted to f64.
#[derive(Clone, Debug, PartialEq)]
pub struct Objects {
    /// t = f(q_m, p).
    pub f: Vec<f64>,
    /// J_m = ∂f/∂q_m.
    pub jm: Vec<Vec<f64>>,
    /// J_p = ∂f/∂p.
    pub jp: Vec<Vec<f64>>,
    /// G_p(q_b).
    pub gp: Vec<Vec<f64>>,
    /// J̄ = (J_m  J_p G_p).
    pub jbar: Vec<Vec<f64>>,
    /// One ν_p × μ_p matrix per steering angle.
    pub dgp_dphi: Vec<Vec<Vec<f64>>>,
    /// A(q, u_p) of eq. (9).
    pub a: Vec<Vec<f64>>,
    /// b(q, u_m, u_p) of eq. (9).
    pub b: Vec<f64>,
    /// H = sqrt(det J̄ J̄ᵀ).
    pub h: f64,
    /// ∇_q H.
    pub grad_h: Vec<f64>,
    /// The bounded manipulability H̃ (G_p's columns scaled to unit length).
    pub h_bounded: f64,
    /// ∇_q H̃.
    pub grad_h_bounded: Vec<f64>,
    /// Orientation of each wheel w.r.t. the body, and its rolling speed, under u_p
    /// (built-in bases; empty for custom ones).
    pub wheel_angles: Vec<f64>,
    /// Rolling speed of each wheel under u_p.
    pub wheel_speeds: Vec<f64>,
    /// The fused functions' outputs, by function and field, to check them against the above.
    pub fused: Vec<(&'static str, &'static str, Vec<f64>)>,
}

/// What a model says about its base's wheels: names, types and Campion's type.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WheelInfo {
    /// The built wheels, in the order of the wheel functions.
    pub wheels: Vec<String>,
    /// Each wheel's type: `fixed`, `independent`, `coordinated`, `follows_motion`, `swedish`.
    pub kinds: Vec<String>,
    /// Each wheel's roller angle γ (0 for conventional wheels).
    pub gamma: Vec<f64>,
    /// The castors.
    pub castors: Vec<String>,
    /// The names of the castors' swivel angles.
    pub castor_angles: Vec<String>,
    /// Each castor's axis (x, y) and offset d in the body frame.
    pub castor_geometry: Vec<[f64; 3]>,
    /// δm and δs.
    pub delta: (usize, usize),
    /// Whether the rotation rates are known (every wheel has a radius).
    pub has_rates: bool,
    /// A `wheels` base's wheel list as JSON (a preset expanded); empty otherwise.
    pub wheel_list: String,
}

/// Every motor's command at one instant, in f64 (see the generated `wheel_commands`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WheelOutputs {
    /// Each wheel's angle w.r.t. the body.
    pub angles: Vec<f64>,
    /// Each wheel's rim speed.
    pub speeds: Vec<f64>,
    /// Each wheel's rotation rate, where the radii are known.
    pub rates: Option<Vec<f64>>,
    /// Each wheel's steering rate.
    pub steering_rates: Vec<f64>,
    /// Each castor's swivel rate.
    pub castor_rates: Vec<f64>,
    /// Each castor's rim speed.
    pub castor_speeds: Vec<f64>,
    /// The base's distance from a pole of G_p.
    pub singularity: f64,
}

/// The inputs of the wheel commands besides q and u_p.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WheelInputs {
    /// u_φ.
    pub u_phi: Vec<f64>,
    /// u̇_p (read by wheels that follow the motion).
    pub u_p_dot: Vec<f64>,
    /// The castors' angles ψ.
    pub psi: Vec<f64>,
}

/// Computes the wheel commands at (q, u_p) and the other inputs, in f64.
pub type WheelCaller = fn(&[f64], &[f64], &WheelInputs) -> Result<WheelOutputs, String>;

/// Drawing geometry at a configuration (see the generated `sketch`), in f64.
#[derive(Clone, Debug, PartialEq)]
pub struct Sketch {
    /// Body frame (x, y, heading) and length, if the base kind defines a body.
    pub body: Option<[f64; 4]>,
    /// Wheel centres and headings (x, y, ψ).
    pub wheels: Vec<[f64; 3]>,
    /// Arm joints from the mount point to the end effector (x, y).
    pub links: Vec<[f64; 2]>,
    /// The height z of each of `links`, for a spatial arm (empty for a planar one).
    pub heights: Vec<f64>,
}

impl Sketch {
    /// Splits the flat output of a generated `sketch` function; what follows the link
    /// points are their heights.
    pub fn from_flat(v: &[f64], body: bool, wheels: usize, links: usize) -> Sketch {
        let (body, rest) = if body { (Some([v[0], v[1], v[2], v[3]]), &v[4..]) } else { (None, v) };
        let (w, l) = rest.split_at(3 * wheels);
        let (l, heights) = l.split_at(2 * links);
        Sketch {
            body,
            wheels: w.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            links: l.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
            heights: heights.to_vec(),
        }
    }
}

/// Evaluates every generated function of a model in one scalar type.
pub type Evaluator = fn(&Point) -> Result<Objects, String>;

/// Evaluates one generated function in f64 at n points, row-major into the buffer (see
/// [`Model::evaluate_batch`]).
pub type Caller = fn(Function, usize, &[f64], &[f64], &[f64], &mut Vec<f64>) -> Result<(), String>;

/// One generated model.
#[derive(Clone, Copy)]
pub struct Entry {
    /// Model name.
    pub name: &'static str,
    /// The model file, as the builder was given it.
    pub file: &'static str,
    /// The generated source of the module, where the registry includes it.
    pub generated: Option<&'static str>,
    /// The operation counts of its functions as `nmm ops` prints them, where the registry
    /// includes them.
    pub ops: Option<&'static str>,
    /// Dimensions in the paper's notation.
    pub dims: Dims,
    /// Names of q in order.
    pub configuration: &'static [&'static str],
    /// Names of u in order.
    pub inputs: &'static [&'static str],
    /// Units of q in order.
    pub configuration_units: &'static [&'static str],
    /// Units of u in order.
    pub input_units: &'static [&'static str],
    /// Units of the task coordinates.
    pub task_units: &'static [&'static str],
    /// Names of the task coordinates.
    pub task: &'static [&'static str],
    /// For a geometric pose task, the first rotation row.
    pub rotation: Option<usize>,
    /// The task coordinates that are angles, one bit each (`Kinematics::ANGLES`).
    pub angles: u64,
    /// Default parameter values, by name.
    pub params: fn() -> Vec<(&'static str, f64)>,
    /// Every generated function at a point, in f64.
    pub eval_f64: Evaluator,
    /// Every generated function at a point, in f32 (inputs rounded, outputs widened).
    pub eval_f32: Evaluator,
    /// One generated function alone, in f64 (see [`Model::evaluate`]).
    pub evaluate: Caller,
    /// Drawing geometry at q, in f64.
    pub sketch: fn(&[f64]) -> Result<Sketch, String>,
    /// The base's wheels.
    pub wheel_info: fn() -> WheelInfo,
    /// Every motor's command, in f64.
    pub wheel_commands: WheelCaller,
    /// t = f(q), G_p(q) (rows), H(q) and H̃(q) alone, in f64.
    pub parts: Parts,
    /// Runs a scenario on the model in f64.
    pub simulate_f64: Simulator,
    /// Runs a scenario on the model in f32.
    pub simulate_f32: Simulator,
    /// A law on the model in f64, stepped by hand.
    pub stepper: fn(&crate::scenario::ControlSpec) -> Box<dyn crate::sim::Stepper>,
}

/// A matrix as rows, or why it could not be evaluated.
pub type RowsResult = Result<Vec<Vec<f64>>, String>;

/// Single generated functions at q in f64, for finite differences that need one object.
#[derive(Clone, Copy)]
pub struct Parts {
    /// t = f(q).
    pub task: fn(&[f64]) -> Result<Vec<f64>, String>,
    /// G_p(q), rows.
    pub gp: fn(&[f64]) -> RowsResult,
    /// H(q) (false) or H̃(q) (true).
    pub h: fn(&[f64], bool) -> Result<f64, String>,
}

impl std::fmt::Debug for Parts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Parts")
    }
}

/// Simulates a scenario (already validated for this model), every row to the sink.
pub type Simulator = fn(&crate::scenario::Scenario, &mut dyn crate::sim::Sink) -> Result<(), String>;

impl Model for Entry {
    fn name(&self) -> &str {
        self.name
    }
    fn file(&self) -> &str {
        self.file
    }
    fn dims(&self) -> Dims {
        self.dims
    }
    fn configuration(&self) -> Vec<&str> {
        self.configuration.to_vec()
    }
    fn inputs(&self) -> Vec<&str> {
        self.inputs.to_vec()
    }
    fn configuration_units(&self) -> Vec<&str> {
        self.configuration_units.to_vec()
    }
    fn input_units(&self) -> Vec<&str> {
        self.input_units.to_vec()
    }
    fn task_units(&self) -> Vec<&str> {
        self.task_units.to_vec()
    }
    fn task(&self) -> Vec<&str> {
        self.task.to_vec()
    }
    fn rotation(&self) -> Option<usize> {
        self.rotation
    }
    fn params(&self) -> Vec<(&str, f64)> {
        (self.params)()
    }
    fn generated(&self) -> Option<&str> {
        self.generated
    }
    fn eval(&self, p: &Point, scalar: Scalar) -> Result<Objects, String> {
        match scalar {
            Scalar::F64 => (self.eval_f64)(p),
            Scalar::F32 => (self.eval_f32)(p),
        }
    }
    fn evaluate(
        &self,
        function: Function,
        q: &[f64],
        u_m: &[f64],
        u_p: &[f64],
        out: &mut Vec<f64>,
    ) -> Result<(), String> {
        check_inputs(function, self.dims, q, u_m, u_p)?;
        (self.evaluate)(function, 1, q, u_m, u_p, out)
    }
    fn evaluate_batch(
        &self,
        function: Function,
        n: usize,
        q: &[f64],
        u_m: &[f64],
        u_p: &[f64],
        out: &mut Vec<f64>,
    ) -> Result<(), String> {
        (self.evaluate)(function, n, q, u_m, u_p, out)
    }
    fn sketch(&self, q: &[f64]) -> Result<Sketch, String> {
        (self.sketch)(q)
    }
    fn wheel_info(&self) -> WheelInfo {
        (self.wheel_info)()
    }
    fn wheel_commands(&self, q: &[f64], u_p: &[f64], inputs: &WheelInputs) -> Result<WheelOutputs, String> {
        (self.wheel_commands)(q, u_p, inputs)
    }
    fn task_at(&self, q: &[f64]) -> Result<Vec<f64>, String> {
        (self.parts.task)(q)
    }
    fn gp_at(&self, q: &[f64]) -> Result<Vec<Vec<f64>>, String> {
        (self.parts.gp)(q)
    }
    fn h_at(&self, q: &[f64], bounded: bool) -> Result<f64, String> {
        (self.parts.h)(q, bounded)
    }
    fn simulate(
        &self,
        s: &crate::scenario::Scenario,
        scalar: Scalar,
        sink: &mut dyn crate::sim::Sink,
    ) -> Result<(), String> {
        match scalar {
            Scalar::F64 => (self.simulate_f64)(s, sink),
            Scalar::F32 => (self.simulate_f32)(s, sink),
        }
    }
    fn stepper(&self, spec: &crate::scenario::ControlSpec) -> Result<Box<dyn crate::sim::Stepper>, String> {
        Ok((self.stepper)(spec))
    }
}

/// The entry called `name` in `registry` (nmm's built-in models are `nmm::models::REGISTRY`,
/// searched by `nmm::registry::find`).
pub fn find_in(registry: &'static [Entry], name: &str) -> Option<&'static Entry> {
    registry.iter().find(|e| e.name == name)
}

/// A fixed-size vector from a slice, refusing a wrong length.
pub fn vector<T: RealField + Copy, const N: usize>(xs: &[f64], what: &str) -> Result<SVector<T, N>, String> {
    if xs.len() != N {
        return Err(format!("`{what}` needs {N} numbers, got {}", xs.len()));
    }
    Ok(SVector::from_fn(|i, _| nmm_runtime::nalgebra::convert(xs[i])))
}

/// A scalar as f64.
pub fn scalar<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

/// Entries of a vector as f64.
pub fn entries<T: RealField + Copy, const N: usize>(v: &SVector<T, N>) -> Vec<f64> {
    v.iter().map(|&x| scalar(x)).collect()
}

/// Rows of a matrix as f64.
pub fn rows<T: RealField + Copy, const R: usize, const C: usize>(m: &SMatrix<T, R, C>) -> Vec<Vec<f64>> {
    (0..R).map(|i| (0..C).map(|j| scalar(m[(i, j)])).collect()).collect()
}

/// Appends a matrix's entries, row-major, as f64.
pub fn push_rows<T: RealField + Copy, const R: usize, const C: usize>(out: &mut Vec<f64>, m: &SMatrix<T, R, C>) {
    for i in 0..R {
        out.extend((0..C).map(|j| scalar(m[(i, j)])));
    }
}

/// Entries of a matrix, row-major, as f64.
pub fn flat<T: RealField + Copy, const R: usize, const C: usize>(m: &SMatrix<T, R, C>) -> Vec<f64> {
    rows(m).concat()
}

/// The [`Entry`] of the generated module `$m` (a module name in scope), read from `$file`,
/// with its source `$generated` (`Option<&'static str>`) and, optionally, its operation
/// counts as `nmm ops` prints them (`Option<&'static str>`). The builder's registry file
/// calls it once per model; it can be used in a `static`.
#[macro_export]
macro_rules! registry_entry {
    ($m:ident, $file:expr, $generated:expr) => {
        $crate::registry_entry!($m, $file, $generated, None)
    };
    ($m:ident, $file:expr, $generated:expr, $ops:expr) => {{
        fn eval<T: $crate::runtime::nalgebra::RealField + Copy>(
            p: &$crate::registry::Point,
        ) -> Result<$crate::registry::Objects, String> {
            use $crate::registry::{entries, flat, rows, scalar, vector};
            let q = vector::<T, { $m::NQ }>(&p.q, "q")?;
            let u_m = vector::<T, { $m::NM }>(&p.u_m, "u_m")?;
            let u_p = vector::<T, { $m::MP }>(&p.u_p, "u_p")?;
            let k = $m::Params::<T>::default();
            let v = $m::velocity_terms(&q, &k);
            let g = $m::gradient_terms(&q, &k);
            let gb = $m::bounded_gradient_terms(&q, &k);
            let a = $m::acceleration_terms(&q, &u_m, &u_p, &k);
            Ok($crate::registry::Objects {
                f: entries(&$m::f(&q, &k)),
                jm: rows(&$m::jm(&q, &k)),
                jp: rows(&$m::jp(&q, &k)),
                gp: rows(&$m::gp(&q, &k)),
                jbar: rows(&$m::jbar(&q, &k)),
                dgp_dphi: $m::dgp_dphi(&q, &k).iter().map(|m| rows(m)).collect(),
                a: rows(&$m::a(&q, &u_p, &k)),
                b: entries(&$m::b(&q, &u_m, &u_p, &k)),
                h: scalar($m::h(&q, &k)),
                grad_h: entries(&$m::grad_h(&q, &k)),
                h_bounded: scalar($m::h_bounded(&q, &k)),
                grad_h_bounded: entries(&$m::grad_h_bounded(&q, &k)),
                wheel_angles: entries(&$m::wheel_angles(&q, &u_p, &k)),
                wheel_speeds: entries(&$m::wheel_speeds(&q, &u_p, &k)),
                fused: vec![
                    ("velocity_terms", "f", entries(&v.f)),
                    ("velocity_terms", "jm", flat(&v.jm)),
                    ("velocity_terms", "jpgp", flat(&v.jpgp)),
                    ("gradient_terms", "f", entries(&g.f)),
                    ("gradient_terms", "jm", flat(&g.jm)),
                    ("gradient_terms", "jpgp", flat(&g.jpgp)),
                    ("gradient_terms", "gp", flat(&g.gp)),
                    ("gradient_terms", "h", vec![scalar(g.h)]),
                    (
                        "gradient_terms",
                        "grad_h",
                        [entries(&g.grad_m), entries(&g.grad_p), entries(&g.grad_phi)].concat(),
                    ),
                    ("bounded_gradient_terms", "f", entries(&gb.f)),
                    ("bounded_gradient_terms", "jm", flat(&gb.jm)),
                    ("bounded_gradient_terms", "jpgp", flat(&gb.jpgp)),
                    ("bounded_gradient_terms", "gp", flat(&gb.gp)),
                    ("bounded_gradient_terms", "h_bounded", vec![scalar(gb.h)]),
                    (
                        "bounded_gradient_terms",
                        "grad_h_bounded",
                        [entries(&gb.grad_m), entries(&gb.grad_p), entries(&gb.grad_phi)].concat(),
                    ),
                    ("acceleration_terms", "f", entries(&a.f)),
                    ("acceleration_terms", "jm", flat(&a.jm)),
                    ("acceleration_terms", "jpgp", flat(&a.jpgp)),
                    ("acceleration_terms", "a_phi", flat(&a.a_phi)),
                    ("acceleration_terms", "b", entries(&a.b)),
                ],
            })
        }
        fn evaluate(
            function: $crate::registry::Function,
            n: usize,
            q: &[f64],
            u_m: &[f64],
            u_p: &[f64],
            out: &mut Vec<f64>,
        ) -> Result<(), String> {
            use $crate::registry::{batch_row, push_rows, Function as F};
            let d =
                $crate::registry::Dims { nq: $m::NQ, nm: $m::NM, np: $m::NP, nphi: $m::NPHI, mp: $m::MP, nt: $m::NT };
            $crate::registry::check_batch(function, d, n, q, u_m, u_p)?;
            let (reads_um, reads_up) = function.reads();
            let k = $m::Params::<f64>::default();
            out.clear();
            // One loop per function, so that each inlines into its own loop.
            macro_rules! each {
                (|$q:ident, $um:ident, $up:ident| $body:expr) => {
                    for i in 0..n {
                        let $q = batch_row::<{ $m::NQ }>(q, i);
                        let $um = if reads_um { batch_row::<{ $m::NM }>(u_m, i) } else { Default::default() };
                        let $up = if reads_up { batch_row::<{ $m::MP }>(u_p, i) } else { Default::default() };
                        $body;
                    }
                };
            }
            match function {
                F::F => each!(|q, _um, _up| push_rows(out, &$m::f(&q, &k))),
                F::Jm => each!(|q, _um, _up| push_rows(out, &$m::jm(&q, &k))),
                F::Jp => each!(|q, _um, _up| push_rows(out, &$m::jp(&q, &k))),
                F::Gp => each!(|q, _um, _up| push_rows(out, &$m::gp(&q, &k))),
                F::Jbar => each!(|q, _um, _up| push_rows(out, &$m::jbar(&q, &k))),
                F::DgpDphi => each!(|q, _um, _up| $m::dgp_dphi(&q, &k).iter().for_each(|m| push_rows(out, m))),
                F::A => each!(|q, _um, up| push_rows(out, &$m::a(&q, &up, &k))),
                F::B => each!(|q, um, up| push_rows(out, &$m::b(&q, &um, &up, &k))),
                F::H => each!(|q, _um, _up| out.push($m::h(&q, &k))),
                F::GradH => each!(|q, _um, _up| push_rows(out, &$m::grad_h(&q, &k))),
                F::HBounded => each!(|q, _um, _up| out.push($m::h_bounded(&q, &k))),
                F::GradHBounded => each!(|q, _um, _up| push_rows(out, &$m::grad_h_bounded(&q, &k))),
                F::WheelAngles => each!(|q, _um, up| push_rows(out, &$m::wheel_angles(&q, &up, &k))),
                F::WheelSpeeds => each!(|q, _um, up| push_rows(out, &$m::wheel_speeds(&q, &up, &k))),
            }
            Ok(())
        }
        fn sketch(q: &[f64]) -> Result<$crate::registry::Sketch, String> {
            let q = $crate::registry::vector::<f64, { $m::NQ }>(q, "q")?;
            let flat = $crate::registry::entries(&$m::sketch(&q, &$m::Params::default()));
            Ok($crate::registry::Sketch::from_flat(&flat, $m::SKETCH_BODY, $m::SKETCH_WHEELS, $m::SKETCH_LINK_POINTS))
        }
        fn params() -> Vec<(&'static str, f64)> {
            $m::PARAMS.to_vec()
        }
        fn wheel_info() -> $crate::registry::WheelInfo {
            let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
            $crate::registry::WheelInfo {
                wheels: names(&$m::WHEELS),
                kinds: names(&$m::WHEEL_KINDS),
                gamma: $m::WHEEL_GAMMA.to_vec(),
                castors: names(&$m::CASTORS),
                castor_angles: names(&$m::CASTOR_ANGLES),
                castor_geometry: $m::CASTOR_GEOMETRY.to_vec(),
                delta: ($m::DELTA_M, $m::DELTA_S),
                has_rates: $m::HAS_WHEEL_RATES,
                wheel_list: $m::WHEEL_LIST.to_string(),
            }
        }
        fn wheel_commands(
            q: &[f64],
            u_p: &[f64],
            w: &$crate::registry::WheelInputs,
        ) -> Result<$crate::registry::WheelOutputs, String> {
            use $crate::registry::{entries, vector};
            let q = vector::<f64, { $m::NQ }>(q, "q")?;
            let u_p = vector::<f64, { $m::MP }>(u_p, "u_p")?;
            let u_phi = vector::<f64, { $m::NPHI }>(&w.u_phi, "u_phi")?;
            let u_p_dot = if w.u_p_dot.is_empty() {
                Default::default()
            } else {
                vector::<f64, { $m::MP }>(&w.u_p_dot, "u_p_dot")?
            };
            let psi = vector::<f64, { $m::NCASTORS }>(&w.psi, "psi")?;
            let c = $m::wheel_commands(&q, &u_p, &u_phi, &u_p_dot, &psi, &$m::Params::default());
            Ok($crate::registry::WheelOutputs {
                angles: entries(&c.angles),
                speeds: entries(&c.speeds),
                rates: c.rates.map(|r| entries(&r)),
                steering_rates: entries(&c.steering_rates),
                castor_rates: entries(&c.castor_rates),
                castor_speeds: entries(&c.castor_speeds),
                singularity: c.singularity,
            })
        }
        fn task(q: &[f64]) -> Result<Vec<f64>, String> {
            let q = $crate::registry::vector::<f64, { $m::NQ }>(q, "q")?;
            Ok($crate::registry::entries(&$m::f(&q, &$m::Params::default())))
        }
        fn gp(q: &[f64]) -> Result<Vec<Vec<f64>>, String> {
            let q = $crate::registry::vector::<f64, { $m::NQ }>(q, "q")?;
            Ok($crate::registry::rows(&$m::gp(&q, &$m::Params::default())))
        }
        fn h(q: &[f64], bounded: bool) -> Result<f64, String> {
            let q = $crate::registry::vector::<f64, { $m::NQ }>(q, "q")?;
            let k = $m::Params::default();
            Ok(if bounded { $m::h_bounded(&q, &k) } else { $m::h(&q, &k) })
        }
        $crate::registry::Entry {
            name: $m::NAME,
            file: $file,
            generated: $generated,
            ops: $ops,
            dims: $crate::registry::Dims { nq: $m::NQ, nm: $m::NM, np: $m::NP, nphi: $m::NPHI, mp: $m::MP, nt: $m::NT },
            configuration: &$m::CONFIGURATION,
            inputs: &$m::INPUTS,
            configuration_units: &$m::CONFIGURATION_UNITS,
            input_units: &$m::INPUT_UNITS,
            task_units: &$m::TASK_UNITS,
            task: &$m::TASK,
            rotation: $m::ROTATION,
            angles: $m::ANGLES,
            params,
            sketch,
            wheel_info,
            wheel_commands,
            parts: $crate::registry::Parts { task, gp, h },
            eval_f64: eval::<f64>,
            eval_f32: eval::<f32>,
            evaluate,
            simulate_f64: |s, sink| {
                let w = $crate::sim::Wheels { info: wheel_info(), commands: &wheel_commands };
                $crate::sim::simulate(
                    &$m::Model::<f64>::default(),
                    s,
                    &$m::CONFIGURATION,
                    &$m::INPUTS,
                    &$m::TASK,
                    &w,
                    sink,
                )
            },
            simulate_f32: |s, sink| {
                let w = $crate::sim::Wheels { info: wheel_info(), commands: &wheel_commands };
                $crate::sim::simulate(
                    &$m::Model::<f32>::default(),
                    s,
                    &$m::CONFIGURATION,
                    &$m::INPUTS,
                    &$m::TASK,
                    &w,
                    sink,
                )
            },
            stepper: |spec| $crate::sim::stepper($m::Model::<f64>::default(), spec, &$m::CONFIGURATION, &$m::INPUTS),
        }
    }};
}
