//! Any model file at run time: the generator's derived, scheduled expressions evaluated by
//! nmm-codegen's interpreter ([`nmm_codegen::interpret`]), behind the same [`Model`]
//! interface as the generated code, so `nmm check`, `nmm eval` and `nmm run` work on a model
//! file without a rebuild.
//!
//! Simulation runs the runtime's laws themselves, generic over nalgebra's dimensions: the
//! model is wrapped in a [`Kinematics`] adapter whose every dimension is `Dyn`, so a model of
//! any size runs on the same code the generated models run on fixed-size matrices.

use std::path::Path;

use nmm_codegen::interpret::{Program, Tape};
use nmm_runtime::nalgebra::{DMatrix, DVector, Dyn};
use nmm_runtime::{AccelerationTerms, GradientTerms, Kinematics, Shape, VelocityTerms};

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

    fn wheel_info(&self) -> crate::registry::WheelInfo {
        let r = &self.program.robot;
        crate::registry::WheelInfo {
            wheels: r.wheels.iter().map(|w| w.name.clone()).collect(),
            kinds: r.wheels.iter().map(|w| w.kind.name().to_string()).collect(),
            gamma: r
                .wheels
                .iter()
                .map(|w| if let nmm_codegen::model::WheelKind::Swedish(g) = w.kind { g } else { 0.0 })
                .collect(),
            castors: r.castors.iter().map(|c| c.name.clone()).collect(),
            castor_angles: r.castors.iter().map(|c| c.angle.name.clone()).collect(),
            castor_geometry: r.castors.iter().map(|c| c.geometry).collect(),
            delta: r.base_class.unwrap_or((self.dims.mp, self.dims.nphi)),
            has_rates: self.program.function("wheel_rates").is_some(),
            wheel_list: r.base_expansion.clone().unwrap_or_default(),
        }
    }

    fn wheel_commands(
        &self,
        q: &[f64],
        u_p: &[f64],
        w: &crate::registry::WheelInputs,
    ) -> Result<crate::registry::WheelOutputs, String> {
        let d = self.dims;
        let ncastors = self.program.robot.castors.len();
        for (what, v, n) in
            [("q", q, d.nq), ("u_p", u_p, d.mp), ("u_phi", &w.u_phi[..], d.nphi), ("psi", &w.psi[..], ncastors)]
        {
            if v.len() != n {
                return Err(format!("`{what}` needs {n} numbers, got {}", v.len()));
            }
        }
        if !w.u_p_dot.is_empty() && w.u_p_dot.len() != d.mp {
            return Err(format!("`u_p_dot` needs {} numbers, got {}", d.mp, w.u_p_dot.len()));
        }
        let zero = vec![0.0; d.mp];
        let u_p_dot = if w.u_p_dot.is_empty() { &zero[..] } else { &w.u_p_dot[..] };
        let inputs = nmm_codegen::interpret::Inputs { q, u_m: &[], u_p, u_phi: &w.u_phi, u_p_dot, psi: &w.psi };
        let call =
            |name: &str| self.program.function(name).map(|t| t.eval_inputs(&inputs, &self.params, kernel_sin_cos));
        Ok(crate::registry::WheelOutputs {
            angles: call("wheel_angles").unwrap_or_default(),
            speeds: call("wheel_speeds").unwrap_or_default(),
            rates: call("wheel_rates"),
            steering_rates: call("steering_rates").unwrap_or_default(),
            castor_rates: call("castor_rates").unwrap_or_default(),
            castor_speeds: call("castor_speeds").unwrap_or_default(),
            singularity: call("base_singularity").and_then(|v| v.first().copied()).unwrap_or(f64::NAN),
        })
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

/// The interpreted model as a [`Kinematics`] for the runtime's laws, with every dimension
/// `Dyn`: the laws a generated model runs on fixed-size matrices run here on dynamically
/// sized ones, so any model the loader accepts simulates.
struct Dynamic {
    model: std::sync::Arc<Interpreted>,
    dims: Dims,
}

impl Dynamic {
    fn new(m: &Interpreted) -> Self {
        Dynamic { model: std::sync::Arc::new(m.clone()), dims: m.dims }
    }
}

/// `v` as a vector (NaN where `v` is shorter than `n`).
fn vector(v: &[f64], n: usize) -> DVector<f64> {
    DVector::from_fn(n, |i, _| v.get(i).copied().unwrap_or(f64::NAN))
}

/// `v` (row after row) as an `r` × `c` matrix (NaN where `v` is short).
fn matrix(v: &[f64], r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |i, j| v.get(i * c + j).copied().unwrap_or(f64::NAN))
}

impl Kinematics<f64, Dyn, Dyn, Dyn, Dyn, Dyn, Dyn> for Dynamic {
    // The simulator takes names from the model at run time; these are not used.
    const NAME: &'static str = "interpreted";
    const CONFIGURATION: &'static [&'static str] = &[];
    const TASK: &'static [&'static str] = &[];

    fn shape(&self) -> Shape<Dyn, Dyn, Dyn, Dyn, Dyn, Dyn> {
        let d = self.dims;
        Shape { nq: Dyn(d.nq), nt: Dyn(d.nt), nm: Dyn(d.nm), np: Dyn(d.np), nphi: Dyn(d.nphi), mp: Dyn(d.mp) }
    }
    fn task(&self, q: &DVector<f64>) -> DVector<f64> {
        vector(&self.model.call("f", q.as_slice(), &[], &[]), self.dims.nt)
    }
    fn rotation(&self) -> Option<usize> {
        self.model.rotation()
    }
    fn angles(&self) -> u64 {
        self.model.program.robot.angle_mask()
    }
    fn gp(&self, q: &DVector<f64>) -> DMatrix<f64> {
        matrix(&self.model.call("gp", q.as_slice(), &[], &[]), self.dims.np, self.dims.mp)
    }
    fn h(&self, q: &DVector<f64>) -> f64 {
        self.model.call("h", q.as_slice(), &[], &[]).first().copied().unwrap_or(f64::NAN)
    }
    fn velocity_terms(&self, q: &DVector<f64>) -> VelocityTerms<f64, Dyn, Dyn, Dyn> {
        let d = self.dims;
        let v = self.model.call("velocity_terms", q.as_slice(), &[], &[]);
        let (f, rest) = v.split_at(d.nt);
        let (jm, jpgp) = rest.split_at(d.nt * d.nm);
        VelocityTerms { f: vector(f, d.nt), jm: matrix(jm, d.nt, d.nm), jpgp: matrix(jpgp, d.nt, d.mp) }
    }
    fn gradient_terms(&self, q: &DVector<f64>) -> GradientTerms<f64, Dyn, Dyn, Dyn, Dyn, Dyn> {
        gradient_terms(&self.model.call("gradient_terms", q.as_slice(), &[], &[]), self.dims)
    }
    fn limits(&self) -> nmm_runtime::Limits<f64, Dyn, Dyn, Dyn> {
        let l = &self.model.program.robot.limits;
        let (lo, hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let arm = |pick: &dyn Fn(usize) -> f64| DVector::from_fn(l.arm.len(), |i, _| pick(i));
        let drive = |pick: &dyn Fn(usize) -> f64| DVector::from_fn(l.drive.len(), |i, _| pick(i));
        let steering = |pick: &dyn Fn(usize) -> f64| DVector::from_fn(l.steering.len(), |i, _| pick(i));
        nmm_runtime::Limits {
            arm_min: arm(&|i| l.arm[i].min.unwrap_or(lo)),
            arm_max: arm(&|i| l.arm[i].max.unwrap_or(hi)),
            arm_velocity: arm(&|i| l.arm[i].velocity.unwrap_or(hi)),
            arm_acceleration: arm(&|i| l.arm[i].acceleration.unwrap_or(hi)),
            drive_velocity: drive(&|i| l.drive[i].velocity.unwrap_or(hi)),
            drive_acceleration: drive(&|i| l.drive[i].acceleration.unwrap_or(hi)),
            steering_min: steering(&|i| l.steering[i].min.unwrap_or(lo)),
            steering_max: steering(&|i| l.steering[i].max.unwrap_or(hi)),
            steering_rate: steering(&|i| l.steering[i].velocity.unwrap_or(hi)),
        }
    }
    fn bounded_gradient_terms(&self, q: &DVector<f64>) -> GradientTerms<f64, Dyn, Dyn, Dyn, Dyn, Dyn> {
        gradient_terms(&self.model.call("bounded_gradient_terms", q.as_slice(), &[], &[]), self.dims)
    }
    fn acceleration_terms(
        &self,
        q: &DVector<f64>,
        u_m: &DVector<f64>,
        u_p: &DVector<f64>,
    ) -> AccelerationTerms<f64, Dyn, Dyn, Dyn, Dyn> {
        let d = self.dims;
        let v = self.model.call("acceleration_terms", q.as_slice(), u_m.as_slice(), u_p.as_slice());
        let (f, rest) = v.split_at(d.nt);
        let (jm, rest) = rest.split_at(d.nt * d.nm);
        let (jpgp, rest) = rest.split_at(d.nt * d.mp);
        let (a_phi, b) = rest.split_at(d.nt * d.nphi);
        AccelerationTerms {
            f: vector(f, d.nt),
            jm: matrix(jm, d.nt, d.nm),
            jpgp: matrix(jpgp, d.nt, d.mp),
            a_phi: matrix(a_phi, d.nt, d.nphi),
            b: vector(b, d.nt),
        }
    }
}

/// The fields of a fused `*gradient_terms` output, in order.
fn gradient_terms(v: &[f64], d: Dims) -> GradientTerms<f64, Dyn, Dyn, Dyn, Dyn, Dyn> {
    let (f, rest) = v.split_at(d.nt);
    let (jm, rest) = rest.split_at(d.nt * d.nm);
    let (jpgp, rest) = rest.split_at(d.nt * d.mp);
    let (gp, rest) = rest.split_at(d.np * d.mp);
    let (h, rest) = rest.split_at(1);
    let (grad_m, rest) = rest.split_at(d.nm);
    let (grad_p, grad_phi) = rest.split_at(d.np);
    GradientTerms {
        f: vector(f, d.nt),
        jm: matrix(jm, d.nt, d.nm),
        jpgp: matrix(jpgp, d.nt, d.mp),
        gp: matrix(gp, d.np, d.mp),
        h: h[0],
        grad_m: vector(grad_m, d.nm),
        grad_p: vector(grad_p, d.np),
        grad_phi: vector(grad_phi, d.nphi),
    }
}

fn simulate_dispatch(m: &Interpreted, s: &Scenario, sink: &mut dyn Sink) -> Result<(), String> {
    let commands = |q: &[f64], u_p: &[f64], w: &crate::registry::WheelInputs| m.wheel_commands(q, u_p, w);
    let wheels = crate::sim::Wheels { info: m.wheel_info(), commands: &commands };
    crate::sim::simulate(&Dynamic::new(m), s, &m.configuration(), &m.inputs(), &m.task(), &wheels, sink)
}

fn stepper_dispatch(m: &Interpreted, spec: &ControlSpec) -> Result<Box<dyn Stepper>, String> {
    let (configuration, inputs) = (m.configuration(), m.inputs());
    Ok(crate::sim::stepper(Dynamic::new(m), spec, &configuration, &inputs))
}
