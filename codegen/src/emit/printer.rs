//! Expression printing: a scheduled cone of nodes → `let` statements and inline expressions.

use std::collections::{BTreeMap, HashMap, HashSet};

use proc_macro2::{Ident, Literal, Span};

use super::ops::OpCount;
use super::syntax::{Expr, Pat, Stmt};
use crate::expr::{Func, Graph, Id, Node, SymKind};
use crate::optimize::Schedule;
use crate::Trig;

/// Binding strength of printed code: parentheses are added where a child binds looser.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Sum,
    Product,
    Unary,
    Atom,
}

struct Code {
    expr: Expr,
    prec: Prec,
}

/// An identifier of generated code.
pub fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

/// Name of the binding of a constant: `c_2`, `c_0_5`, `c_1e_m7`.
fn const_name(v: f64) -> String {
    let text = format!("{v}").replace('-', "m").replace(['.', '+'], "_");
    format!("c_{text}")
}

/// Prints the nodes of one function body.
pub struct Printer<'g> {
    g: &'g Graph,
    schedule: Schedule,
    /// Path of the runtime crate.
    runtime: &'g str,
    names: HashMap<Id, String>,
    consts: BTreeMap<u64, String>,
    /// Operations printed so far.
    pub ops: OpCount,
    temps: usize,
    uses_zero: bool,
    trig: Trig,
}

impl<'g> Printer<'g> {
    /// A printer of the nodes `schedule` plans, for code that reaches the runtime crate
    /// through `runtime`.
    pub fn new(g: &'g Graph, schedule: Schedule, trig: Trig, runtime: &'g str) -> Printer<'g> {
        Printer {
            g,
            schedule,
            runtime,
            names: HashMap::new(),
            consts: BTreeMap::new(),
            ops: OpCount::default(),
            temps: 0,
            uses_zero: false,
            trig,
        }
    }

    /// The symbols of a given kind that the function reads, by index.
    pub fn symbols_used(&self, pick: impl Fn(SymKind) -> Option<usize>) -> BTreeMap<usize, String> {
        self.schedule
            .cone
            .iter()
            .filter_map(|&id| match self.g.node(id) {
                Node::Sym(s) => {
                    let sym = self.g.symbol(*s);
                    pick(sym.kind).map(|i| (i, sym.name.clone()))
                }
                _ => None,
            })
            .collect()
    }

    /// `let` statements for every bound node, in topological order.
    pub fn bindings(&mut self) -> Vec<Stmt> {
        let mut stmts = Vec::new();
        if self.trig != Trig::Std {
            self.batched_trig(&mut stmts);
        }
        let cone = self.schedule.cone.clone();
        for id in cone {
            if !self.schedule.bound.contains(&id) || self.names.contains_key(&id) {
                continue;
            }
            if let Some(&(s, c)) = self.schedule.sincos.get(&id) {
                let Node::Call(_, x) = *self.g.node(s) else { continue };
                let arg = self.atom(x);
                let (sn, cn) = (self.fresh(), self.fresh());
                self.ops.call("sin_cos");
                let pat = Pat::Tuple(vec![Pat::Name(sn.clone()), Pat::Name(cn.clone())]);
                stmts.push(Stmt { pat: Some(pat), value: Expr::method(arg, "sin_cos", Vec::new()) });
                self.names.insert(s, sn);
                self.names.insert(c, cn);
                continue;
            }
            self.bind(id, &mut stmts);
        }
        stmts
    }

    /// `let t = expression;` for `id`, which is named `t` from then on.
    fn bind(&mut self, id: Id, stmts: &mut Vec<Stmt>) {
        let value = self.expr(id).expr;
        let name = self.fresh();
        stmts.push(Stmt { pat: Some(Pat::Name(name.clone())), value });
        self.names.insert(id, name);
    }

    /// Every sine and cosine of the function from as few calls as their dependencies allow:
    /// the angles that depend on no other sine or cosine in the first call, those that depend
    /// on the first call's results in the second, and so on (one call in every shipped model).
    /// Each call is preceded by the bindings its angles need.
    fn batched_trig(&mut self, stmts: &mut Vec<Stmt>) {
        let cone = self.schedule.cone.clone();
        // (angle, sin, cos) in topological order, and each node's nesting depth of trig calls.
        let mut angles: Vec<(Id, Option<Id>, Option<Id>)> = Vec::new();
        let mut depth: HashMap<Id, usize> = HashMap::new();
        for &id in &cone {
            let node = self.g.node(id);
            let below = node.children().map(|c| depth.get(&c).copied().unwrap_or(0)).max().unwrap_or(0);
            let trig = match *node {
                Node::Call(Func::Sin, x) => Some((x, true)),
                Node::Call(Func::Cos, x) => Some((x, false)),
                _ => None,
            };
            depth.insert(id, below + usize::from(trig.is_some()));
            if let Some((x, is_sin)) = trig {
                let slot = match angles.iter().position(|a| a.0 == x) {
                    Some(i) => i,
                    None => {
                        angles.push((x, None, None));
                        angles.len() - 1
                    }
                };
                if is_sin {
                    angles[slot].1 = Some(id);
                } else {
                    angles[slot].2 = Some(id);
                }
            }
        }
        let levels = angles.iter().map(|a| depth[&a.0]).max().map_or(0, |m| m + 1);
        let function = if self.trig == Trig::Libm { "libm_sin_cos" } else { "sin_cos" };
        let function = format!("{}::trig::{function}", self.runtime);
        for level in 0..levels {
            let batch: Vec<_> = angles.iter().copied().filter(|a| depth[&a.0] == level).collect();
            if batch.is_empty() {
                continue;
            }
            // The bindings inside the angles' expressions, in topological order.
            let mut needed = HashSet::new();
            let mut stack: Vec<Id> = batch.iter().map(|a| a.0).collect();
            while let Some(id) = stack.pop() {
                if !self.names.contains_key(&id) && needed.insert(id) {
                    stack.extend(self.g.node(id).children());
                }
            }
            for &id in &cone {
                if needed.contains(&id) && self.schedule.bound.contains(&id) && !self.names.contains_key(&id) {
                    self.bind(id, stmts);
                }
            }
            let args: Vec<Expr> = batch.iter().map(|a| self.code(a.0).expr).collect();
            let mut pairs = Vec::new();
            for &(_, sin, cos) in &batch {
                self.ops.call("sin_cos");
                let mut half = |node: Option<Id>| match node {
                    Some(id) => {
                        let name = self.fresh();
                        self.names.insert(id, name.clone());
                        Pat::Name(name)
                    }
                    None => Pat::Wild,
                };
                let (s, c) = (half(sin), half(cos));
                pairs.push(Pat::Tuple(vec![s, c]));
            }
            let value = Expr::Call(function.clone(), vec![Expr::Array(args)]);
            stmts.push(Stmt { pat: Some(Pat::Slice(pairs)), value });
        }
    }

    /// The value of an output entry: a name, or the inline expression.
    pub fn entry(&mut self, id: Id) -> Expr {
        if let Some(0.0) = self.g.as_const(id) {
            self.uses_zero = true;
            return Expr::Word("zero".to_string());
        }
        self.code(id).expr
    }

    /// A path into the runtime crate: `sqrt::sqrt` → `::nmm_runtime::sqrt::sqrt`.
    pub fn runtime_path(&self, item: &str) -> String {
        format!("{}::{item}", self.runtime)
    }

    /// Statements that must precede the bindings: constants and `zero`.
    pub fn preamble(&self) -> Vec<Stmt> {
        let mut out = Vec::new();
        if self.uses_zero {
            out.push(Stmt {
                pat: Some(Pat::Name("zero".to_string())),
                value: Expr::Call("T::zero".to_string(), Vec::new()),
            });
        }
        let convert = self.runtime_path("nalgebra::convert");
        for (&bits, name) in &self.consts {
            let lit = Literal::f64_unsuffixed(f64::from_bits(bits)).to_string();
            out.push(Stmt {
                pat: Some(Pat::Typed(Box::new(Pat::Name(name.clone())), "T")),
                value: Expr::Call(convert.clone(), vec![Expr::Word(lit)]),
            });
        }
        out
    }

    fn fresh(&mut self) -> String {
        let name = format!("t{}", self.temps);
        self.temps += 1;
        name
    }

    /// A node as code: its name if it has one, otherwise its expression.
    fn code(&mut self, id: Id) -> Code {
        if let Some(name) = self.names.get(&id) {
            return Code { expr: Expr::Word(name.clone()), prec: Prec::Atom };
        }
        match *self.g.node(id) {
            Node::Const(bits) => {
                let v = f64::from_bits(bits);
                let name = Expr::Word(self.constant(v.abs()));
                if v < 0.0 {
                    self.ops.neg += 1;
                    return Code { expr: Expr::Neg(Box::new(name)), prec: Prec::Unary };
                }
                Code { expr: name, prec: Prec::Atom }
            }
            Node::Sym(s) => Code { expr: Expr::Word(self.g.symbol(s).name.clone()), prec: Prec::Atom },
            _ => self.expr(id),
        }
    }

    /// `y` if `id` is an unnamed `1 / y`.
    fn inline_reciprocal(&self, id: Id) -> Option<Id> {
        match *self.g.node(id) {
            Node::Div(one, y) if !self.names.contains_key(&id) && self.g.as_const(one) == Some(1.0) => Some(y),
            _ => None,
        }
    }

    fn atom(&mut self, id: Id) -> Expr {
        let c = self.code(id);
        wrap(c, Prec::Atom)
    }

    /// `l op r` with each side parenthesized below the precedence it needs.
    fn binary(&mut self, l: Code, op: &'static str, r: Code, left: Prec, right: Prec) -> Expr {
        Expr::binary(wrap(l, left), op, wrap(r, right))
    }

    /// The expression of a node, ignoring any name it has.
    fn expr(&mut self, id: Id) -> Code {
        let node = self.g.node(id).clone();
        match node {
            Node::Const(_) | Node::Sym(_) => self.code(id),
            Node::Add(a, b) => {
                self.ops.add += 1;
                // A negated term is subtracted: a + (-b) is printed a - b at no extra cost.
                let ((na, ca), (nb, cb)) = (self.signed(a), self.signed(b));
                let expr = match (na, nb) {
                    (false, false) => self.binary(ca, "+", cb, Prec::Sum, Prec::Product),
                    (false, true) => self.binary(ca, "-", cb, Prec::Sum, Prec::Product),
                    (true, false) => self.binary(cb, "-", ca, Prec::Sum, Prec::Product),
                    (true, true) => {
                        self.ops.neg += 1;
                        let l = Code { expr: Expr::Neg(Box::new(wrap(ca, Prec::Unary))), prec: Prec::Unary };
                        self.binary(l, "-", cb, Prec::Sum, Prec::Product)
                    }
                };
                Code { expr, prec: Prec::Sum }
            }
            Node::Mul(a, b) if self.inline_reciprocal(b).is_some() || self.inline_reciprocal(a).is_some() => {
                // x * (1/y) with the reciprocal used once: x / y.
                let (x, y) = match self.inline_reciprocal(b) {
                    Some(y) => (a, y),
                    None => (b, self.inline_reciprocal(a).unwrap_or(a)),
                };
                self.ops.div += 1;
                let (l, r) = (self.code(x), self.code(y));
                Code { expr: self.binary(l, "/", r, Prec::Product, Prec::Unary), prec: Prec::Product }
            }
            Node::Mul(a, b) => {
                self.ops.mul += 1;
                let (l, r) = (self.code(a), self.code(b));
                Code { expr: self.binary(l, "*", r, Prec::Product, Prec::Unary), prec: Prec::Product }
            }
            Node::Div(one, b) if self.g.as_const(one) == Some(1.0) => {
                self.ops.div += 1;
                let r = self.code(b);
                let one = Code { expr: Expr::Call("T::one".to_string(), Vec::new()), prec: Prec::Atom };
                Code { expr: self.binary(one, "/", r, Prec::Product, Prec::Unary), prec: Prec::Product }
            }
            Node::Div(a, b) => {
                self.ops.div += 1;
                let (l, r) = (self.code(a), self.code(b));
                Code { expr: self.binary(l, "/", r, Prec::Product, Prec::Unary), prec: Prec::Product }
            }
            Node::Neg(a) => {
                self.ops.neg += 1;
                let x = self.code(a);
                Code { expr: Expr::Neg(Box::new(wrap(x, Prec::Unary))), prec: Prec::Unary }
            }
            Node::PowI(a, 2) => {
                self.ops.mul += 1;
                let x = self.atom(a);
                Code { expr: Expr::binary(x.clone(), "*", x), prec: Prec::Product }
            }
            Node::PowI(a, n) => {
                self.ops.call("powi");
                let x = self.atom(a);
                let n = Expr::Word(Literal::i32_unsuffixed(n).to_string());
                Code { expr: Expr::method(x, "powi", vec![n]), prec: Prec::Atom }
            }
            Node::Pow(a, b) => {
                self.ops.call("powf");
                let (x, y) = (self.atom(a), self.code(b).expr);
                Code { expr: Expr::method(x, "powf", vec![y]), prec: Prec::Atom }
            }
            Node::Atan2(y, x) => {
                self.ops.call("atan2");
                let (y, x) = (self.atom(y), self.code(x).expr);
                Code { expr: Expr::method(y, "atan2", vec![x]), prec: Prec::Atom }
            }
            // The runtime's √ is the FPU's instruction on hard-float ARM, where the scalar's
            // own would be a software routine.
            Node::Call(Func::Sqrt, a) => {
                self.ops.call(Func::Sqrt.name());
                let x = self.code(a).expr;
                Code { expr: Expr::Call(self.runtime_path("sqrt::sqrt"), vec![x]), prec: Prec::Atom }
            }
            Node::Call(f, a) => {
                self.ops.call(f.name());
                let x = self.atom(a);
                let method = match f {
                    Func::Sin => "sin",
                    Func::Cos => "cos",
                    Func::Tan => "tan",
                    Func::Sqrt => unreachable!("printed above"),
                    Func::Exp => "exp",
                    Func::Ln => "ln",
                    Func::Abs => "abs",
                };
                Code { expr: Expr::method(x, method, Vec::new()), prec: Prec::Atom }
            }
        }
    }

    /// A term split into its sign and magnitude: unnamed negations and negative constants
    /// are negative.
    fn signed(&mut self, id: Id) -> (bool, Code) {
        if !self.names.contains_key(&id) {
            match *self.g.node(id) {
                Node::Neg(x) => return (true, self.code(x)),
                Node::Const(bits) if f64::from_bits(bits) < 0.0 => {
                    let name = self.constant(-f64::from_bits(bits));
                    return (true, Code { expr: Expr::Word(name), prec: Prec::Atom });
                }
                _ => {}
            }
        }
        (false, self.code(id))
    }

    /// The name of a constant, bound once per function.
    fn constant(&mut self, v: f64) -> String {
        self.consts.entry(v.to_bits()).or_insert_with(|| const_name(v)).clone()
    }
}

fn wrap(c: Code, at_least: Prec) -> Expr {
    if c.prec >= at_least {
        c.expr
    } else {
        Expr::Paren(Box::new(c.expr))
    }
}
