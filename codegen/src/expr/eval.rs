//! Numerical evaluation of expressions in f64, for tests and for checking models.

use super::dag::{Func, Graph, Id, Node, Sym};

/// Values of `roots`, with every symbol's value given by `env`.
pub fn eval(g: &Graph, roots: &[Id], env: &dyn Fn(Sym) -> f64) -> Vec<f64> {
    let mut value = vec![f64::NAN; g.len()];
    eval_cone(g, &g.cone(roots), &mut value, env);
    roots.iter().map(|r| value[r.index()]).collect()
}

/// Evaluates the nodes of `cone` (in topological order, as [`Graph::cone`] gives them) into
/// `value` (indexed by node): for evaluating one cone at many points without rebuilding it.
pub fn eval_cone(g: &Graph, cone: &[Id], value: &mut [f64], env: &dyn Fn(Sym) -> f64) {
    for &id in cone {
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
}

/// The value of the first node among the cones of `roots` that depends on parameters (and
/// constants) only and is not finite, at the parameter values `params` (by index): a model
/// whose generated code would divide by zero, or take a root or logarithm out of range,
/// whatever the configuration.
pub fn non_finite_parameter_part(g: &Graph, roots: &[Id], params: &[f64]) -> Option<f64> {
    let cone = g.cone(roots);
    let mut value: Vec<Option<f64>> = vec![None; g.len()];
    for id in cone {
        let v = |x: Id| value[x.index()];
        let both = |a: Id, b: Id, f: fn(f64, f64) -> f64| Some(f(v(a)?, v(b)?));
        let here = match *g.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            Node::Sym(s) => match g.symbol(s).kind {
                super::dag::SymKind::Param(i) => params.get(i).copied(),
                _ => None,
            },
            Node::Add(a, b) => both(a, b, |x, y| x + y),
            Node::Mul(a, b) => both(a, b, |x, y| x * y),
            Node::Div(a, b) => both(a, b, |x, y| x / y),
            Node::Neg(a) => v(a).map(|x| -x),
            Node::PowI(a, n) => v(a).map(|x| x.powi(n)),
            Node::Pow(a, b) => both(a, b, f64::powf),
            Node::Atan2(y, x) => both(y, x, f64::atan2),
            Node::Call(f, a) => v(a).map(|x| f.apply(x)),
        };
        if let Some(x) = here {
            if !x.is_finite() {
                return Some(x);
            }
        }
        value[id.index()] = here;
    }
    None
}
