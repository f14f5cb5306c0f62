//! Any model file at run time: the generator's derived, scheduled expressions evaluated by
//! nmm-codegen's interpreter ([`nmm_codegen::interpret`]), behind the same [`Model`]
//! interface as the generated code, so `nmm check`, `nmm eval` and `nmm run` work on a model
//! file without a rebuild.
//!
//! Simulation runs the runtime's laws themselves, which work on fixed-size matrices: the model
//! is wrapped in a [`Kinematics`] adapter for its dimensions, chosen from the set
//! [`supported`] lists (every shipped model is in it).

use std::path::Path;

use nmm_codegen::interpret::{Program, Tape};
use nmm_runtime::nalgebra::{SMatrix, SVector};
use nmm_runtime::{AccelerationTerms, GradientTerms, Kinematics, VelocityTerms};

use crate::registry::{check_inputs, Dims, Function, Model, Objects, Point, Scalar, Sketch};
use crate::scenario::{ControlSpec, Scenario};
use crate::sim::{Sink, Stepper};

/// A model file loaded at run time.
#[derive(Clone, Debug)]
pub struct Interpreted {
    program: Program,
    dims: Dims,
    params: Vec<f64>,
    configuration: Vec<String>,
    inputs: Vec<String>,
    task: Vec<String>,
}

impl Interpreted {
    /// Loads and derives the model file at `path`; errors are one located line.
    pub fn load(path: &Path) -> Result<Interpreted, String> {
        let text = nmm_codegen::write::read_model(path).map_err(|e| e.to_string())?;
        Interpreted::from_text(&path.display().to_string(), &text)
    }

    /// Loads the model in `text`, read from `file` (used in messages).
    pub fn from_text(file: &str, text: &str) -> Result<Interpreted, String> {
        let program = Program::load(file, text).map_err(|e| e.to_string())?;
        let d = program.dims();
        let r = &program.robot;
        let configuration = r.configuration().map(|v| v.name.clone()).collect();
        let inputs = r.inputs().map(|v| v.name.clone()).collect();
        let task = r.task.iter().map(|v| v.name.clone()).collect();
        Ok(Interpreted {
            dims: Dims { nq: d.nq, nm: d.nm, np: d.np, nphi: d.nphi, mp: d.mp, nt: d.nt },
            params: program.param_values(),
            configuration,
            inputs,
            task,
            program,
        })
    }

    /// The interpreter's program: one tape per generated function.
    pub fn program(&self) -> &Program {
        &self.program
    }

    fn tape(&self, name: &str) -> &Tape {
        // Every tape the module emitter makes exists; `functions` is one list for both.
        match self.program.function(name) {
            Some(t) => t,
            None => unreachable_tape(name),
        }
    }

    /// The outputs of the generated function `name` at (q, u_m, u_p).
    /// A geometric pose comes back as the generated code returns it: position and rotation
    /// vector.
    pub fn call(&self, name: &str, q: &[f64], u_m: &[f64], u_p: &[f64]) -> Vec<f64> {
        let tape = self.tape(name);
        let mut out = tape.eval_with(q, u_m, u_p, &self.params, kernel_sin_cos);
        if let Some(k) = tape.pose.filter(|k| k + 12 <= out.len()) {
            let r = |i: usize| [out[k + 3 + 3 * i], out[k + 4 + 3 * i], out[k + 5 + 3 * i]];
            let pose = nmm_runtime::so3::pose([out[k], out[k + 1], out[k + 2]], [r(0), r(1), r(2)]);
            out.splice(k..k + 12, pose.iter().copied());
        }
        out
    }

    fn check_q(&self, q: &[f64]) -> Result<(), String> {
        if q.len() == self.dims.nq {
            Ok(())
        } else {
            Err(format!("`q` needs {} numbers, got {}", self.dims.nq, q.len()))
        }
    }

    /// For a geometric pose task, the first of its three rotation rows.
    pub fn rotation(&self) -> Option<usize> {
        self.program.robot.orientation.as_ref().map(|o| o.row)
    }
}

/// The sine and cosine nmm's generated code uses (the builder's default, `Trig::Inline`).
fn kernel_sin_cos(x: f64) -> (f64, f64) {
    let [pair] = nmm_runtime::trig::sin_cos_f64([x]);
    pair
}

#[cold]
fn unreachable_tape(name: &str) -> ! {
    panic!("internal error: the interpreter has no function `{name}`")
}

fn rows(flat: &[f64], cols: usize) -> Vec<Vec<f64>> {
    if cols == 0 {
        return vec![Vec::new(); flat.len()];
    }
    flat.chunks(cols).map(<[f64]>::to_vec).collect()
}

impl Model for Interpreted {
    fn name(&self) -> &str {
        &self.program.robot.name
    }
    fn file(&self) -> &str {
        &self.program.robot.file
    }
    fn dims(&self) -> Dims {
        self.dims
    }
    fn configuration(&self) -> Vec<&str> {
        self.configuration.iter().map(String::as_str).collect()
    }
    fn inputs(&self) -> Vec<&str> {
        self.inputs.iter().map(String::as_str).collect()
    }
    fn configuration_units(&self) -> Vec<&str> {
        self.program.robot.config_units.clone()
    }
    fn input_units(&self) -> Vec<&str> {
        self.program.robot.input_units.clone()
    }
    fn task_units(&self) -> Vec<&str> {
        self.program.robot.task_units.clone()
    }
    fn task(&self) -> Vec<&str> {
        self.task.iter().map(String::as_str).collect()
    }
    fn rotation(&self) -> Option<usize> {
        Interpreted::rotation(self)
    }
    fn params(&self) -> Vec<(&str, f64)> {
        self.program.robot.params.iter().map(|p| (p.name.as_str(), p.value)).collect()
    }
    fn generated(&self) -> Option<&str> {
        None
    }

    fn eval(&self, p: &Point, scalar: Scalar) -> Result<Objects, String> {
        let d = self.dims;
        if scalar == Scalar::F32 {
            return Err("the interpreter evaluates in f64 only: f32 needs the generated code".to_string());
        }
        for (what, v, n) in [("q", &p.q, d.nq), ("u_m", &p.u_m, d.nm), ("u_p", &p.u_p, d.mp)] {
            if v.len() != n {
                return Err(format!("`{what}` needs {n} numbers, got {}", v.len()));
            }
        }
        let call = |name: &str| self.call(name, &p.q, &p.u_m, &p.u_p);
        let (nbar, nu) = (d.nm + d.mp, d.nm + d.mp + d.nphi);
        let dgp = call("dgp_dphi");
        let block = (d.np * d.mp).max(1);
        let v = call("velocity_terms");
        let g = call("gradient_terms");
        let gb = call("bounded_gradient_terms");
        let a = call("acceleration_terms");
        // Fused outputs are split by their fields' sizes, in the order the struct lists them.
        let split = |flat: &[f64], sizes: &[usize]| {
            let mut at = 0;
            sizes
                .iter()
                .map(|n| {
                    let part = flat[at..at + n].to_vec();
                    at += n;
                    part
                })
                .collect::<Vec<_>>()
        };
        let (nt, nm, mp) = (d.nt, d.nm, d.mp);
        let vs = split(&v, &[nt, nt * nm, nt * mp]);
        let gs = split(&g, &[nt, nt * nm, nt * mp, d.np * mp, 1, nm + d.np + d.nphi]);
        let gbs = split(&gb, &[nt, nt * nm, nt * mp, d.np * mp, 1, nm + d.np + d.nphi]);
        let as_ = split(&a, &[nt, nt * nm, nt * mp, nt * d.nphi, nt]);
        Ok(Objects {
            f: call("f"),
            jm: rows(&call("jm"), nm),
            jp: rows(&call("jp"), d.np),
            gp: rows(&call("gp"), mp),
            jbar: rows(&call("jbar"), nbar),
            dgp_dphi: if d.np * d.mp == 0 {
                vec![Vec::new(); d.nphi]
            } else {
                dgp.chunks(block).map(|m| rows(m, mp)).collect()
            },
            a: rows(&call("a"), nu),
            b: call("b"),
            h: call("h").first().copied().unwrap_or(f64::NAN),
            grad_h: call("grad_h"),
            h_bounded: call("h_bounded").first().copied().unwrap_or(f64::NAN),
            grad_h_bounded: call("grad_h_bounded"),
            wheel_angles: call("wheel_angles"),
            wheel_speeds: call("wheel_speeds"),
            fused: vec![
                ("velocity_terms", "f", vs[0].clone()),
                ("velocity_terms", "jm", vs[1].clone()),
                ("velocity_terms", "jpgp", vs[2].clone()),
                ("gradient_terms", "f", gs[0].clone()),
                ("gradient_terms", "jm", gs[1].clone()),
                ("gradient_terms", "jpgp", gs[2].clone()),
                ("gradient_terms", "gp", gs[3].clone()),
                ("gradient_terms", "h", gs[4].clone()),
                ("gradient_terms", "grad_h", gs[5].clone()),
                ("bounded_gradient_terms", "f", gbs[0].clone()),
                ("bounded_gradient_terms", "jm", gbs[1].clone()),
                ("bounded_gradient_terms", "jpgp", gbs[2].clone()),
                ("bounded_gradient_terms", "gp", gbs[3].clone()),
                ("bounded_gradient_terms", "h_bounded", gbs[4].clone()),
                ("bounded_gradient_terms", "grad_h_bounded", gbs[5].clone()),
                ("acceleration_terms", "f", as_[0].clone()),
                ("acceleration_terms", "jm", as_[1].clone()),
                ("acceleration_terms", "jpgp", as_[2].clone()),
                ("acceleration_terms", "a_phi", as_[3].clone()),
                ("acceleration_terms", "b", as_[4].clone()),
            ],
        })
    }

    fn evaluate(
        &self,
        function: Function,
        q: &[f64],
        u_m: &[f64],
        u_p: &[f64],
        out: &mut Vec<f64>,
    ) -> Result<(), String> {
        let d = self.dims;
        check_inputs(function, d, q, u_m, u_p)?;
        let (reads_um, reads_up) = function.reads();
        let (zm, zp) = (vec![0.0; d.nm], vec![0.0; d.mp]);
        let v = self.call(function.name(), q, if reads_um { u_m } else { &zm }, if reads_up { u_p } else { &zp });
        out.clear();
        out.extend(v);
        Ok(())
    }

    fn task_at(&self, q: &[f64]) -> Result<Vec<f64>, String> {
        self.check_q(q)?;
        Ok(self.call("f", q, &[], &[]))
    }
    fn gp_at(&self, q: &[f64]) -> Result<Vec<Vec<f64>>, String> {
        self.check_q(q)?;
        Ok(rows(&self.call("gp", q, &[], &[]), self.dims.mp))
    }
    fn h_at(&self, q: &[f64], bounded: bool) -> Result<f64, String> {
        self.check_q(q)?;
        let h = self.call(if bounded { "h_bounded" } else { "h" }, q, &[], &[]);
        Ok(h.first().copied().unwrap_or(f64::NAN))
    }

    fn sketch(&self, q: &[f64]) -> Result<Sketch, String> {
        if q.len() != self.dims.nq {
            return Err(format!("`q` needs {} numbers, got {}", self.dims.nq, q.len()));
        }
        let s = &self.program.robot.sketch;
        let flat = self.call("sketch", q, &[], &[]);
        Ok(Sketch::from_flat(&flat, s.body.is_some(), s.wheels.len(), s.links.len()))
    }

    fn can_simulate(&self, scalar: Scalar) -> Result<(), String> {
        if scalar == Scalar::F32 {
            return Err(format!(
                "{}: f32 runs need the generated code (the interpreter evaluates in f64); add the model to a crate's models and rebuild",
                self.name()
            ));
        }
        if !simulable(self.dims) {
            return Err(cannot_simulate(self));
        }
        Ok(())
    }

    fn simulate(&self, s: &Scenario, scalar: Scalar, sink: &mut dyn Sink) -> Result<(), String> {
        self.can_simulate(scalar)?;
        simulate_dispatch(self, s, sink)
    }

    fn stepper(&self, spec: &ControlSpec) -> Result<Box<dyn Stepper>, String> {
        stepper_dispatch(self, spec)
    }
}

/// The interpreted model as a [`Kinematics`] of fixed dimensions, for the runtime's laws.
struct Fixed<const NQ: usize, const NT: usize, const NM: usize, const NP: usize, const NPHI: usize, const MP: usize>(
    std::sync::Arc<Interpreted>,
);

fn vector<const N: usize>(v: &[f64]) -> SVector<f64, N> {
    SVector::from_fn(|i, _| v.get(i).copied().unwrap_or(f64::NAN))
}

fn matrix<const R: usize, const C: usize>(v: &[f64]) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|i, j| v.get(i * C + j).copied().unwrap_or(f64::NAN))
}

impl<const NQ: usize, const NT: usize, const NM: usize, const NP: usize, const NPHI: usize, const MP: usize>
    Kinematics<f64, NQ, NT, NM, NP, NPHI, MP> for Fixed<NQ, NT, NM, NP, NPHI, MP>
{
    // The simulator takes names from the model at run time; these are not used.
    const NAME: &'static str = "interpreted";
    const CONFIGURATION: [&'static str; NQ] = [""; NQ];
    const TASK: [&'static str; NT] = [""; NT];

    fn task(&self, q: &SVector<f64, NQ>) -> SVector<f64, NT> {
        vector(&self.0.call("f", q.as_slice(), &[], &[]))
    }
    fn rotation(&self) -> Option<usize> {
        self.0.rotation()
    }
    fn gp(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NP, MP> {
        matrix(&self.0.call("gp", q.as_slice(), &[], &[]))
    }
    fn h(&self, q: &SVector<f64, NQ>) -> f64 {
        self.0.call("h", q.as_slice(), &[], &[]).first().copied().unwrap_or(f64::NAN)
    }
    fn velocity_terms(&self, q: &SVector<f64, NQ>) -> VelocityTerms<f64, NT, NM, MP> {
        let v = self.0.call("velocity_terms", q.as_slice(), &[], &[]);
        let (f, rest) = v.split_at(NT);
        let (jm, jpgp) = rest.split_at(NT * NM);
        VelocityTerms { f: vector(f), jm: matrix(jm), jpgp: matrix(jpgp) }
    }
    fn gradient_terms(&self, q: &SVector<f64, NQ>) -> GradientTerms<f64, NT, NM, NP, NPHI, MP> {
        gradient_terms(&self.0.call("gradient_terms", q.as_slice(), &[], &[]))
    }
    fn limits(&self) -> nmm_runtime::Limits<f64, NM, MP, NPHI> {
        let l = &self.0.program.robot.limits;
        let (lo, hi) = (f64::NEG_INFINITY, f64::INFINITY);
        nmm_runtime::Limits {
            arm_min: SVector::from_fn(|i, _| l.arm[i].min.unwrap_or(lo)),
            arm_max: SVector::from_fn(|i, _| l.arm[i].max.unwrap_or(hi)),
            arm_velocity: SVector::from_fn(|i, _| l.arm[i].velocity.unwrap_or(hi)),
            arm_acceleration: SVector::from_fn(|i, _| l.arm[i].acceleration.unwrap_or(hi)),
            drive_velocity: SVector::from_fn(|i, _| l.drive[i].velocity.unwrap_or(hi)),
            drive_acceleration: SVector::from_fn(|i, _| l.drive[i].acceleration.unwrap_or(hi)),
            steering_min: SVector::from_fn(|i, _| l.steering[i].min.unwrap_or(lo)),
            steering_max: SVector::from_fn(|i, _| l.steering[i].max.unwrap_or(hi)),
            steering_rate: SVector::from_fn(|i, _| l.steering[i].velocity.unwrap_or(hi)),
        }
    }
    fn bounded_gradient_terms(&self, q: &SVector<f64, NQ>) -> GradientTerms<f64, NT, NM, NP, NPHI, MP> {
        gradient_terms(&self.0.call("bounded_gradient_terms", q.as_slice(), &[], &[]))
    }
    fn acceleration_terms(
        &self,
        q: &SVector<f64, NQ>,
        u_m: &SVector<f64, NM>,
        u_p: &SVector<f64, MP>,
    ) -> AccelerationTerms<f64, NT, NM, NPHI, MP> {
        let v = self.0.call("acceleration_terms", q.as_slice(), u_m.as_slice(), u_p.as_slice());
        let (f, rest) = v.split_at(NT);
        let (jm, rest) = rest.split_at(NT * NM);
        let (jpgp, rest) = rest.split_at(NT * MP);
        let (a_phi, b) = rest.split_at(NT * NPHI);
        AccelerationTerms { f: vector(f), jm: matrix(jm), jpgp: matrix(jpgp), a_phi: matrix(a_phi), b: vector(b) }
    }
}

/// The fields of a fused `*gradient_terms` output, in order.
fn gradient_terms<const NT: usize, const NM: usize, const NP: usize, const NPHI: usize, const MP: usize>(
    v: &[f64],
) -> GradientTerms<f64, NT, NM, NP, NPHI, MP> {
    let (f, rest) = v.split_at(NT);
    let (jm, rest) = rest.split_at(NT * NM);
    let (jpgp, rest) = rest.split_at(NT * MP);
    let (gp, rest) = rest.split_at(NP * MP);
    let (h, rest) = rest.split_at(1);
    let (grad_m, rest) = rest.split_at(NM);
    let (grad_p, grad_phi) = rest.split_at(NP);
    GradientTerms {
        f: vector(f),
        jm: matrix(jm),
        jpgp: matrix(jpgp),
        gp: matrix(gp),
        h: h[0],
        grad_m: vector(grad_m),
        grad_p: vector(grad_p),
        grad_phi: vector(grad_phi),
    }
}

/// Dimensions (μ_m, μ_φ, μ_p, σ_t) the interpreter can simulate, ν_p = 3: those of nmm's
/// built-in models and small arms on every base kind (`interpreter_dims.rs` lists them). Each
/// needs its own instance of the laws (they work on fixed-size matrices), which costs build time.
pub fn supported_dims() -> Vec<(usize, usize, usize, usize)> {
    let mut out = Vec::new();
    macro_rules! collect {
        ($(($nm:literal $nphi:literal $mp:literal $nt:literal))*) => {
            { $( out.push(($nm, $nphi, $mp, $nt)); )* }
        };
    }
    include!("interpreter_dims.rs");
    out
}

/// Whether the interpreter can simulate a model of these dimensions.
pub fn supported(d: Dims) -> bool {
    d.np == 3 && supported_dims().contains(&(d.nm, d.nphi, d.mp, d.nt))
}

fn simulate_dispatch(m: &Interpreted, s: &Scenario, sink: &mut dyn Sink) -> Result<(), String> {
    let d = m.dims;
    macro_rules! collect {
        ($(($nm:literal $nphi:literal $mp:literal $nt:literal))*) => {{
            $(
                if d.np == 3 && (d.nm, d.nphi, d.mp, d.nt) == ($nm, $nphi, $mp, $nt) {
                    let fixed = Fixed::<{ $nm + 3 + $nphi }, $nt, $nm, 3, $nphi, $mp>(std::sync::Arc::new(m.clone()));
                    return crate::sim::simulate(&fixed, s, &m.configuration(), &m.inputs(), &m.task(), sink);
                }
            )*
        }};
    }
    include!("interpreter_dims.rs");
    Err(cannot_simulate(m))
}

fn stepper_dispatch(m: &Interpreted, spec: &ControlSpec) -> Result<Box<dyn Stepper>, String> {
    let d = m.dims;
    let (configuration, inputs) = (m.configuration(), m.inputs());
    macro_rules! collect {
        ($(($nm:literal $nphi:literal $mp:literal $nt:literal))*) => {{
            $(
                if d.np == 3 && (d.nm, d.nphi, d.mp, d.nt) == ($nm, $nphi, $mp, $nt) {
                    let fixed = Fixed::<{ $nm + 3 + $nphi }, $nt, $nm, 3, $nphi, $mp>(std::sync::Arc::new(m.clone()));
                    return Ok(crate::sim::stepper(fixed, spec, &configuration, &inputs));
                }
            )*
        }};
    }
    include!("interpreter_dims.rs");
    Err(cannot_simulate(m))
}

/// Whether the dimensions are among those the interpreter's simulation is instantiated for.
fn simulable(d: Dims) -> bool {
    macro_rules! collect {
        ($(($nm:literal $nphi:literal $mp:literal $nt:literal))*) => {{
            $(
                if d.np == 3 && (d.nm, d.nphi, d.mp, d.nt) == ($nm, $nphi, $mp, $nt) {
                    return true;
                }
            )*
        }};
    }
    include!("interpreter_dims.rs");
    false
}

fn cannot_simulate(m: &Interpreted) -> String {
    let d = m.dims;
    format!(
        "{}: the interpreter cannot simulate these dimensions (μ_m = {}, μ_φ = {}, μ_p = {}, σ_t = {}; it can: nmm's built-in models' and arms of 1–4 joints on every base kind with σ_t = 2 or 3); add the model to a crate's models to run it as generated code",
        m.name(),
        d.nm,
        d.nphi,
        d.mp,
        d.nt
    )
}
