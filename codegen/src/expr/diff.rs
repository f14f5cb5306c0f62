//! Symbolic differentiation: forward-mode directional derivatives on the DAG.
//!
//! `d e = Σ_s (∂e/∂s) · seed(s)` is built node by node over the cone of `e` in topological
//! order, so there is no recursion and every shared subexpression is differentiated once.
//! A partial derivative is the special case of a single seed equal to one.

use std::collections::HashMap;

use super::dag::{Func, Graph, Id, Node, Sym};

/// Directional derivative of every root along `seeds` (symbols not listed have seed 0).
pub fn directional(g: &mut Graph, roots: &[Id], seeds: &[(Sym, Id)]) -> Vec<Id> {
    let seed_of: HashMap<Sym, Id> = seeds.iter().copied().collect();
    let cone = g.cone(roots);
    let mut d: HashMap<Id, Id> = HashMap::with_capacity(cone.len());
    let zero = g.zero();
    for id in cone {
        let node = g.node(id).clone();
        let dn = |d: &HashMap<Id, Id>, x: Id| d.get(&x).copied().unwrap_or(zero);
        let value = match node {
            Node::Const(_) => zero,
            Node::Sym(s) => seed_of.get(&s).copied().unwrap_or(zero),
            Node::Add(a, b) => {
                let (da, db) = (dn(&d, a), dn(&d, b));
                g.add(da, db)
            }
            Node::Neg(a) => {
                let da = dn(&d, a);
                g.neg(da)
            }
            Node::Mul(a, b) => {
                let (da, db) = (dn(&d, a), dn(&d, b));
                let l = g.mul(da, b);
                let r = g.mul(a, db);
                g.add(l, r)
            }
            Node::Div(a, b) => {
                // d(a/b) = (da - (a/b) db) / b
                let (da, db) = (dn(&d, a), dn(&d, b));
                let t = g.mul(id, db);
                let n = g.sub(da, t);
                g.div(n, b)
            }
            Node::PowI(a, n) => {
                let da = dn(&d, a);
                let p = g.powi(a, n - 1);
                let c = g.constant(f64::from(n));
                let cp = g.mul(c, p);
                g.mul(cp, da)
            }
            Node::Pow(a, b) => {
                // d(a^b) = a^b (db ln a + b da / a)
                let (da, db) = (dn(&d, a), dn(&d, b));
                let ln_a = g.call(Func::Ln, a);
                let l = g.mul(db, ln_a);
                let bda = g.mul(b, da);
                let r = g.div(bda, a);
                let s = g.add(l, r);
                g.mul(id, s)
            }
            Node::Call(f, a) => {
                let da = dn(&d, a);
                let factor = call_factor(g, f, a, id);
                g.mul(factor, da)
            }
            Node::Atan2(y, x) => {
                // d atan2(y, x) = (x dy - y dx) / (x² + y²)
                let (dy, dx) = (dn(&d, y), dn(&d, x));
                let l = g.mul(x, dy);
                let r = g.mul(y, dx);
                let n = g.sub(l, r);
                let x2 = g.powi(x, 2);
                let y2 = g.powi(y, 2);
                let den = g.add(x2, y2);
                g.div(n, den)
            }
        };
        d.insert(id, value);
    }
    roots.iter().map(|r| d[r]).collect()
}

/// Partial derivatives `∂root/∂sym` of every root.
pub fn partial(g: &mut Graph, roots: &[Id], sym: Sym) -> Vec<Id> {
    let one = g.one();
    directional(g, roots, &[(sym, one)])
}

/// f'(a) for the call `id` = f(a), written with `id` where that is shorter (tan, sqrt, exp).
fn call_factor(g: &mut Graph, f: Func, a: Id, id: Id) -> Id {
    match f {
        Func::Sin => g.call(Func::Cos, a),
        Func::Cos => {
            let s = g.call(Func::Sin, a);
            g.neg(s)
        }
        Func::Tan => {
            let t2 = g.powi(id, 2);
            let one = g.one();
            g.add(one, t2)
        }
        Func::Sqrt => {
            let half = g.constant(0.5);
            g.div(half, id)
        }
        Func::Exp => id,
        Func::Ln => {
            let one = g.one();
            g.div(one, a)
        }
        Func::Abs => g.div(a, id),
    }
}

/// ∂node/∂child for each child of `id` (one entry per occurrence).
fn local_partials(g: &mut Graph, id: Id) -> Vec<(Id, Id)> {
    let node = g.node(id).clone();
    match node {
        Node::Const(_) | Node::Sym(_) => Vec::new(),
        Node::Add(a, b) => {
            let one = g.one();
            vec![(a, one), (b, one)]
        }
        Node::Neg(a) => {
            let m = g.constant(-1.0);
            vec![(a, m)]
        }
        Node::Mul(a, b) => vec![(a, b), (b, a)],
        Node::Div(a, b) => {
            // ∂(a/b)/∂a = 1/b, ∂(a/b)/∂b = −(a/b)/b.
            let one = g.one();
            let inv = g.div(one, b);
            let q = g.div(id, b);
            vec![(a, inv), (b, g.neg(q))]
        }
        Node::PowI(a, n) => {
            let p = g.powi(a, n - 1);
            let c = g.constant(f64::from(n));
            vec![(a, g.mul(c, p))]
        }
        Node::Pow(a, b) => {
            // ∂/∂a = b a^b / a, ∂/∂b = a^b ln a.
            let ba = g.mul(b, id);
            let ln_a = g.call(Func::Ln, a);
            vec![(a, g.div(ba, a)), (b, g.mul(id, ln_a))]
        }
        Node::Call(f, a) => {
            let factor = call_factor(g, f, a, id);
            vec![(a, factor)]
        }
        Node::Atan2(y, x) => {
            // ∂/∂y = x / (x² + y²), ∂/∂x = −y / (x² + y²).
            let (x2, y2) = (g.powi(x, 2), g.powi(y, 2));
            let den = g.add(x2, y2);
            let dy = g.div(x, den);
            let ny = g.neg(y);
            vec![(y, dy), (x, g.div(ny, den))]
        }
    }
}

/// Gradient of one scalar `root` with respect to `syms`, in reverse mode: adjoints flow from
/// the root to the leaves over its cone once, so the cost is one pass however many symbols
/// there are (forward mode takes one pass per symbol).
pub fn gradient(g: &mut Graph, root: Id, syms: &[Sym]) -> Vec<Id> {
    let cone = g.cone(&[root]);
    let mut adjoint: HashMap<Id, Id> = HashMap::with_capacity(cone.len());
    adjoint.insert(root, g.one());
    for &id in cone.iter().rev() {
        let Some(&a) = adjoint.get(&id) else { continue };
        for (child, partial) in local_partials(g, id) {
            let t = g.mul(a, partial);
            let sum = match adjoint.get(&child) {
                Some(&acc) => g.add(acc, t),
                None => t,
            };
            adjoint.insert(child, sum);
        }
    }
    let zero = g.zero();
    syms.iter()
        .map(|&s| {
            cone.iter()
                .find(|&&id| matches!(g.node(id), Node::Sym(x) if *x == s))
                .and_then(|id| adjoint.get(id))
                .copied()
                .unwrap_or(zero)
        })
        .collect()
}
