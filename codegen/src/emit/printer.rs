//! Expression printing: a scheduled cone of nodes → `let` statements and inline expressions.

use std::collections::{BTreeMap, HashMap, HashSet};

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;

use super::ops::OpCount;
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
    tokens: TokenStream,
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
    names: HashMap<Id, Ident>,
    consts: BTreeMap<u64, Ident>,
    /// Operations printed so far.
    pub ops: OpCount,
    temps: usize,
    uses_zero: bool,
    trig: Trig,
}

impl<'g> Printer<'g> {
    /// A printer of the nodes `schedule` plans.
    pub fn new(g: &'g Graph, schedule: Schedule, trig: Trig) -> Printer<'g> {
        Printer {
            g,
            schedule,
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
    pub fn bindings(&mut self) -> Vec<TokenStream> {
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
                stmts.push(quote! { let (#sn, #cn) = #arg.sin_cos(); });
                self.names.insert(s, sn);
                self.names.insert(c, cn);
                continue;
            }
            let code = self.expr(id).tokens;
            let name = self.fresh();
            stmts.push(quote! { let #name = #code; });
            self.names.insert(id, name);
        }
        stmts
    }

    /// Every sine and cosine of the function from as few calls as their dependencies allow:
    /// the angles that depend on no other sine or cosine in the first call, those that depend
    /// on the first call's results in the second, and so on (one call in every shipped model).
    /// Each call is preceded by the bindings its angles need.
    fn batched_trig(&mut self, stmts: &mut Vec<TokenStream>) {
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
        let function = ident(if self.trig == Trig::Libm { "libm_sin_cos" } else { "sin_cos" });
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
                    let code = self.expr(id).tokens;
                    let name = self.fresh();
                    stmts.push(quote! { let #name = #code; });
                    self.names.insert(id, name);
                }
            }
            let args: Vec<TokenStream> = batch.iter().map(|a| self.code(a.0).tokens).collect();
            let mut pairs = Vec::new();
            for &(_, sin, cos) in &batch {
                self.ops.call("sin_cos");
                let mut half = |node: Option<Id>| match node {
                    Some(id) => {
                        let name = self.fresh();
                        self.names.insert(id, name.clone());
                        quote!(#name)
                    }
                    None => quote!(_),
                };
                let (s, c) = (half(sin), half(cos));
                pairs.push(quote!((#s, #c)));
            }
            stmts.push(quote! { let [#(#pairs),*] = ::nmm_runtime::trig::#function([#(#args),*]); });
        }
    }

    /// The value of an output entry: a name, or the inline expression.
    pub fn entry(&mut self, id: Id) -> TokenStream {
        if let Some(0.0) = self.g.as_const(id) {
            self.uses_zero = true;
            return quote!(zero);
        }
        self.code(id).tokens
    }

    /// Statements that must precede the bindings: constants and `zero`.
    pub fn preamble(&self) -> Vec<TokenStream> {
        let mut out = Vec::new();
        if self.uses_zero {
            out.push(quote! { let zero = T::zero(); });
        }
        for (&bits, name) in &self.consts {
            let lit = Literal::f64_unsuffixed(f64::from_bits(bits));
            out.push(quote! { let #name: T = ::nmm_runtime::nalgebra::convert(#lit); });
        }
        out
    }

    fn fresh(&mut self) -> Ident {
        let name = ident(&format!("t{}", self.temps));
        self.temps += 1;
        name
    }

    /// A node as code: its name if it has one, otherwise its expression.
    fn code(&mut self, id: Id) -> Code {
        if let Some(name) = self.names.get(&id) {
            return Code { tokens: quote!(#name), prec: Prec::Atom };
        }
        match *self.g.node(id) {
            Node::Const(bits) => {
                let v = f64::from_bits(bits);
                let name = self.constant(v.abs());
                if v < 0.0 {
                    self.ops.neg += 1;
                    return Code { tokens: quote!(-#name), prec: Prec::Unary };
                }
                Code { tokens: quote!(#name), prec: Prec::Atom }
            }
            Node::Sym(s) => {
                let name = ident(&self.g.symbol(s).name);
                Code { tokens: quote!(#name), prec: Prec::Atom }
            }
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

    fn atom(&mut self, id: Id) -> TokenStream {
        let c = self.code(id);
        wrap(c, Prec::Atom)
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
                let tokens = match (na, nb) {
                    (false, false) => {
                        let (l, r) = (wrap(ca, Prec::Sum), wrap(cb, Prec::Product));
                        quote!(#l + #r)
                    }
                    (false, true) => {
                        let (l, r) = (wrap(ca, Prec::Sum), wrap(cb, Prec::Product));
                        quote!(#l - #r)
                    }
                    (true, false) => {
                        let (l, r) = (wrap(cb, Prec::Sum), wrap(ca, Prec::Product));
                        quote!(#l - #r)
                    }
                    (true, true) => {
                        self.ops.neg += 1;
                        let (l, r) = (wrap(ca, Prec::Unary), wrap(cb, Prec::Product));
                        quote!(-#l - #r)
                    }
                };
                Code { tokens, prec: Prec::Sum }
            }
            Node::Mul(a, b) if self.inline_reciprocal(b).is_some() || self.inline_reciprocal(a).is_some() => {
                // x * (1/y) with the reciprocal used once: x / y.
                let (x, y) = match self.inline_reciprocal(b) {
                    Some(y) => (a, y),
                    None => (b, self.inline_reciprocal(a).unwrap_or(a)),
                };
                self.ops.div += 1;
                let (l, r) = (self.code(x), self.code(y));
                let (l, r) = (wrap(l, Prec::Product), wrap(r, Prec::Unary));
                Code { tokens: quote!(#l / #r), prec: Prec::Product }
            }
            Node::Mul(a, b) => {
                self.ops.mul += 1;
                let (l, r) = (self.code(a), self.code(b));
                let (l, r) = (wrap(l, Prec::Product), wrap(r, Prec::Unary));
                Code { tokens: quote!(#l * #r), prec: Prec::Product }
            }
            Node::Div(one, b) if self.g.as_const(one) == Some(1.0) => {
                self.ops.div += 1;
                let r = wrap(self.code(b), Prec::Unary);
                Code { tokens: quote!(T::one() / #r), prec: Prec::Product }
            }
            Node::Div(a, b) => {
                self.ops.div += 1;
                let (l, r) = (self.code(a), self.code(b));
                let (l, r) = (wrap(l, Prec::Product), wrap(r, Prec::Unary));
                Code { tokens: quote!(#l / #r), prec: Prec::Product }
            }
            Node::Neg(a) => {
                self.ops.neg += 1;
                let x = self.code(a);
                let x = wrap(x, Prec::Unary);
                Code { tokens: quote!(-#x), prec: Prec::Unary }
            }
            Node::PowI(a, 2) => {
                self.ops.mul += 1;
                let x = self.atom(a);
                Code { tokens: quote!(#x * #x), prec: Prec::Product }
            }
            Node::PowI(a, n) => {
                self.ops.call("powi");
                let x = self.atom(a);
                let n = Literal::i32_unsuffixed(n);
                Code { tokens: quote!(#x.powi(#n)), prec: Prec::Atom }
            }
            Node::Pow(a, b) => {
                self.ops.call("powf");
                let (x, y) = (self.atom(a), self.code(b).tokens);
                Code { tokens: quote!(#x.powf(#y)), prec: Prec::Atom }
            }
            Node::Atan2(y, x) => {
                self.ops.call("atan2");
                let (y, x) = (self.atom(y), self.code(x).tokens);
                Code { tokens: quote!(#y.atan2(#x)), prec: Prec::Atom }
            }
            // The runtime's √ is the FPU's instruction on hard-float ARM, where the scalar's
            // own would be a software routine.
            Node::Call(Func::Sqrt, a) => {
                self.ops.call(Func::Sqrt.name());
                let x = self.code(a).tokens;
                Code { tokens: quote!(::nmm_runtime::sqrt::sqrt(#x)), prec: Prec::Atom }
            }
            Node::Call(f, a) => {
                self.ops.call(f.name());
                let x = self.atom(a);
                let method = ident(match f {
                    Func::Sin => "sin",
                    Func::Cos => "cos",
                    Func::Tan => "tan",
                    Func::Sqrt => unreachable!("printed above"),
                    Func::Exp => "exp",
                    Func::Ln => "ln",
                    Func::Abs => "abs",
                });
                Code { tokens: quote!(#x.#method()), prec: Prec::Atom }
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
                    return (true, Code { tokens: quote!(#name), prec: Prec::Atom });
                }
                _ => {}
            }
        }
        (false, self.code(id))
    }

    /// The name of a constant, bound once per function.
    fn constant(&mut self, v: f64) -> Ident {
        self.consts.entry(v.to_bits()).or_insert_with(|| ident(&const_name(v))).clone()
    }
}

fn wrap(c: Code, at_least: Prec) -> TokenStream {
    let t = c.tokens;
    if c.prec >= at_least {
        t
    } else {
        quote!((#t))
    }
}
