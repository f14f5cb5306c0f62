//! Substitution: expressions with some symbols replaced by other expressions, rebuilt through
//! the simplifying constructors (so `sin 0` folds to 0 and `x · 0` vanishes). A DAG → DAG
//! transform; the input expressions are left as they are.

use std::collections::HashMap;

use super::dag::{Graph, Id, Node, Sym};

/// `roots` with every symbol in `with` replaced by its expression.
pub fn substitute(g: &mut Graph, roots: &[Id], with: &HashMap<Sym, Id>) -> Vec<Id> {
    let mut new: HashMap<Id, Id> = HashMap::new();
    for id in g.cone(roots) {
        let at = |x: Id| new[&x];
        let node = g.node(id).clone();
        let out = match node {
            Node::Const(_) => id,
            Node::Sym(s) => with.get(&s).copied().unwrap_or(id),
            Node::Add(a, b) => g.add(at(a), at(b)),
            Node::Mul(a, b) => g.mul(at(a), at(b)),
            Node::Div(a, b) => g.div(at(a), at(b)),
            Node::Neg(a) => g.neg(at(a)),
            Node::PowI(a, n) => g.powi(at(a), n),
            Node::Pow(a, b) => g.pow(at(a), at(b)),
            Node::Atan2(y, x) => g.atan2(at(y), at(x)),
            Node::Call(f, a) => g.call(f, at(a)),
        };
        new.insert(id, out);
    }
    roots.iter().map(|r| new[r]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{Func, SymKind};

    #[test]
    fn substituting_zero_folds_the_trigonometry_away() {
        let mut g = Graph::new();
        let (x, t) = (g.declare("x", SymKind::Config(0)), g.declare("t", SymKind::Config(1)));
        let (s, c) = (g.call(Func::Sin, t), g.call(Func::Cos, t));
        let e = {
            let a = g.mul(x, c);
            let b = g.mul(x, s);
            g.add(a, b)
        };
        let Node::Sym(ts) = *g.node(t) else { unreachable!() };
        let zero = g.zero();
        let out = substitute(&mut g, &[e], &HashMap::from([(ts, zero)]))[0];
        assert_eq!(out, x, "x cos 0 + x sin 0 = x");
    }
}
