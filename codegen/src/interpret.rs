//! An interpreter of the generated functions: the same derived, scheduled expressions the
//! emitter prints, evaluated in f64 without compiling them.
//!
//! A [`Program`] holds one [`Tape`] per generated function (`f`, `jbar`, …, the fused
//! `*_terms`), each the function's cone of DAG nodes in topological order. Evaluation follows
//! the printed code operation for operation, including its one rewrite that changes rounding
//! (`x * (1/y)` with a single-use reciprocal is printed, and so evaluated, as `x / y`), so a
//! model run through the interpreter gives the generated code's numbers: the command line
//! uses it to load a model file it was not built with.
//!
//! ```
//! let text = std::fs::read_to_string("../models/car_2r.json").unwrap();
//! let program = nmm_codegen::interpret::Program::load("car_2r.json", &text).unwrap();
//! let f = program.function("f").unwrap();
//! let t = f.eval(&[0.0; 6], &[], &[], &program.param_values());
//! assert!((t[0] - (0.4 + 0.8 + 0.5)).abs() < 1e-15 && t[1] == 0.0);
//! ```

use std::collections::HashMap;

use crate::derive::{derive, Objects};
use crate::emit::function::{Arg, Value};
use crate::emit::module::functions;
use crate::expr::{Func, Graph, Id, Node, SymKind};
use crate::model::{load, Dims, Robot};
use crate::optimize::schedule;
use crate::Result;

/// One instruction of a tape: operands are indices of earlier slots.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Const(f64),
    Config(usize),
    ArmInput(usize),
    DriveInput(usize),
    SteerInput(usize),
    DriveRate(usize),
    Castor(usize),
    Param(usize),
    Add(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    Neg(u32),
    PowI(u32, i32),
    Pow(u32, u32),
    Atan2(u32, u32),
    Call(Func, u32),
}

/// The index among a value's entries where its geometric pose starts, if it has one.
fn pose_offset(value: &Value) -> Option<usize> {
    match value {
        Value::Pose(_) => Some(0),
        Value::Struct(_, fields) => {
            let mut at = 0;
            for (_, v) in fields {
                if let Some(k) = pose_offset(v) {
                    return Some(at + k);
                }
                let mut entries = Vec::new();
                v.entries(&mut entries);
                at += entries.len();
            }
            None
        }
        _ => None,
    }
}

/// The vectors a tape reads: configuration and inputs.
#[derive(Clone, Copy, Debug, Default)]
pub struct Inputs<'a> {
    /// q.
    pub q: &'a [f64],
    /// u_m.
    pub u_m: &'a [f64],
    /// u_p.
    pub u_p: &'a [f64],
    /// u_φ.
    pub u_phi: &'a [f64],
    /// u̇_p.
    pub u_p_dot: &'a [f64],
    /// The castor angles ψ.
    pub psi: &'a [f64],
}

/// One generated function as a straight-line program.
#[derive(Clone, Debug)]
pub struct Tape {
    /// The generated function's name.
    pub name: &'static str,
    /// Which of q, u_m, u_p it takes.
    pub takes_inputs: (bool, bool),
    /// Where a geometric pose's 12 raw outputs start (position, then the rotation matrix by
    /// rows), which the generated code returns as position and rotation vector.
    pub pose: Option<usize>,
    ops: Vec<Op>,
    outputs: Vec<u32>,
}

impl Tape {
    fn new(g: &Graph, name: &'static str, value: &Value, args: &[Arg]) -> Tape {
        let mut roots = Vec::new();
        value.entries(&mut roots);
        let s = schedule(g, &roots);
        let mut slot: HashMap<Id, u32> = HashMap::with_capacity(s.cone.len());
        let mut ops = Vec::with_capacity(s.cone.len());
        // `1/y` that the printer writes inline (not bound to a name), so that `x * (1/y)`
        // becomes `x / y`.
        let inline_reciprocal = |id: Id| match *g.node(id) {
            Node::Div(one, y) if !s.bound.contains(&id) && g.as_const(one) == Some(1.0) => Some(y),
            _ => None,
        };
        for &id in &s.cone {
            let at = |x: Id| slot[&x];
            let op = match *g.node(id) {
                Node::Const(bits) => Op::Const(f64::from_bits(bits)),
                Node::Sym(sym) => match g.symbol(sym).kind {
                    SymKind::Config(i) => Op::Config(i),
                    SymKind::ArmInput(i) => Op::ArmInput(i),
                    SymKind::DriveInput(i) => Op::DriveInput(i),
                    SymKind::Param(i) => Op::Param(i),
                    SymKind::SteerInput(i) => Op::SteerInput(i),
                    SymKind::DriveRate(i) => Op::DriveRate(i),
                    SymKind::Castor(i) => Op::Castor(i),
                },
                Node::Add(a, b) => Op::Add(at(a), at(b)),
                Node::Mul(a, b) => match (inline_reciprocal(b), inline_reciprocal(a)) {
                    (Some(y), _) => Op::Div(at(a), at(y)),
                    (None, Some(y)) => Op::Div(at(b), at(y)),
                    (None, None) => Op::Mul(at(a), at(b)),
                },
                Node::Div(a, b) => Op::Div(at(a), at(b)),
                Node::Neg(a) => Op::Neg(at(a)),
                Node::PowI(a, n) => Op::PowI(at(a), n),
                Node::Pow(a, b) => Op::Pow(at(a), at(b)),
                Node::Atan2(y, x) => Op::Atan2(at(y), at(x)),
                Node::Call(f, a) => Op::Call(f, at(a)),
            };
            slot.insert(id, ops.len() as u32);
            ops.push(op);
        }
        let outputs = roots.iter().map(|r| slot[r]).collect();
        let takes_inputs = (args.contains(&Arg::ArmInputs), args.contains(&Arg::DriveInputs));
        Tape { name, takes_inputs, pose: pose_offset(value), ops, outputs }
    }

    /// The function's outputs, in the order of the generated function's value (vectors in
    /// order, matrices row by row, struct fields in order).
    pub fn eval(&self, q: &[f64], u_m: &[f64], u_p: &[f64], params: &[f64]) -> Vec<f64> {
        self.eval_with(q, u_m, u_p, params, f64::sin_cos)
    }

    /// [`Tape::eval`] with sine and cosine from `sin_cos`, the routine the generated code
    /// calls (nmm-runtime's kernel for [`crate::Trig::Inline`]), so that the two agree to
    /// the bit.
    pub fn eval_with(
        &self,
        q: &[f64],
        u_m: &[f64],
        u_p: &[f64],
        params: &[f64],
        sin_cos: fn(f64) -> (f64, f64),
    ) -> Vec<f64> {
        self.eval_inputs(&Inputs { q, u_m, u_p, ..Inputs::default() }, params, sin_cos)
    }

    /// [`Tape::eval_with`] with every input a generated function may read (the wheel
    /// commands read u_φ, u̇_p and the castor angles ψ); a missing entry reads NaN.
    pub fn eval_inputs(&self, inputs: &Inputs<'_>, params: &[f64], sin_cos: fn(f64) -> (f64, f64)) -> Vec<f64> {
        let Inputs { q, u_m, u_p, u_phi, u_p_dot, psi } = *inputs;
        let mut v: Vec<f64> = Vec::with_capacity(self.ops.len());
        let get = |xs: &[f64], i: usize| xs.get(i).copied().unwrap_or(f64::NAN);
        for op in &self.ops {
            let x = |i: u32| v[i as usize];
            let value = match *op {
                Op::Const(c) => c,
                Op::Config(i) => get(q, i),
                Op::ArmInput(i) => get(u_m, i),
                Op::DriveInput(i) => get(u_p, i),
                Op::SteerInput(i) => get(u_phi, i),
                Op::DriveRate(i) => get(u_p_dot, i),
                Op::Castor(i) => get(psi, i),
                Op::Param(i) => get(params, i),
                Op::Add(a, b) => x(a) + x(b),
                Op::Mul(a, b) => x(a) * x(b),
                Op::Div(a, b) => x(a) / x(b),
                Op::Neg(a) => -x(a),
                // The printer writes x² as x * x; powi(2) rounds the same.
                Op::PowI(a, 2) => x(a) * x(a),
                Op::PowI(a, n) => x(a).powi(n),
                Op::Pow(a, b) => x(a).powf(x(b)),
                Op::Atan2(y, z) => x(y).atan2(x(z)),
                Op::Call(f, a) => {
                    let a = x(a);
                    match f {
                        Func::Sin => sin_cos(a).0,
                        Func::Cos => sin_cos(a).1,
                        Func::Tan => a.tan(),
                        Func::Sqrt => a.sqrt(),
                        Func::Exp => a.exp(),
                        Func::Ln => a.ln(),
                        Func::Abs => a.abs(),
                    }
                }
            };
            v.push(value);
        }
        self.outputs.iter().map(|&i| v[i as usize]).collect()
    }

    /// Instructions on the tape.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Whether the tape is empty (a function of no nodes).
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }
}

/// Every generated function of a model, ready to evaluate.
#[derive(Clone, Debug)]
pub struct Program {
    /// The validated model.
    pub robot: Robot,
    /// One tape per generated function, in module order.
    pub tapes: Vec<Tape>,
}

impl Program {
    /// Loads, derives and schedules a model file's functions (`file` names it in messages).
    pub fn load(file: &str, text: &str) -> Result<Program> {
        let mut robot = load(file, text)?;
        let objects: Objects = derive(&mut robot);
        let tapes =
            functions(&robot, &objects).iter().map(|f| Tape::new(&robot.graph, f.name, &f.value, &f.args)).collect();
        Ok(Program { robot, tapes })
    }

    /// The tape of the generated function `name`.
    pub fn function(&self, name: &str) -> Option<&Tape> {
        self.tapes.iter().find(|t| t.name == name)
    }

    /// The model file's parameter values, in declaration order.
    pub fn param_values(&self) -> Vec<f64> {
        self.robot.params.iter().map(|p| p.value).collect()
    }

    /// Dimensions in the paper's notation.
    pub fn dims(&self) -> Dims {
        self.robot.dims()
    }
}
