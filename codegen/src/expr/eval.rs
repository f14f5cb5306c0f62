//! Numerical evaluation of expressions in f64, for tests and for checking models.

use super::dag::{Func, Graph, Id, Node, Sym};

/// Values of `roots`, with every symbol's value given by `env`.
pub fn eval(g: &Graph, roots: &[Id], env: &dyn Fn(Sym) -> f64) -> Vec<f64> {
    let mut value = vec![f64::NAN; g.len()];
    for id in g.cone(roots) {
        let v = |x: Id| value[x.index()];
        value[id.index()] = match *g.node(id) {
            Node::Const(bits) => f64::from_bits(bits),
            Node::Sym(s) => env(s),
            Node::Add(a, b) => v(a) + v(b),
            Node::Mul(a, b) => v(a) * v(b),
            Node::Div(a, b) => v(a) / v(b),
            Node::Neg(a) => -v(a),
            Node::PowI(a, n) => v(a).powi(n),
            Node::Pow(a, b) => v(a).powf(v(b)),
            Node::Atan2(y, x) => v(y).atan2(v(x)),
            Node::Call(f, a) => match f {
                Func::Sin => v(a).sin(),
                Func::Cos => v(a).cos(),
                Func::Tan => v(a).tan(),
                Func::Sqrt => v(a).sqrt(),
                Func::Exp => v(a).exp(),
                Func::Ln => v(a).ln(),
                Func::Abs => v(a).abs(),
            },
        };
    }
    roots.iter().map(|r| value[r.index()]).collect()
}
