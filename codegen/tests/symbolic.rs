//! One-line cases for the symbolic core: parser, simplifier, derivative rules, sharing.

use nmm_codegen::expr::diff::{gradient, partial};
use nmm_codegen::expr::eval::eval;
use nmm_codegen::expr::parse::parse;
use nmm_codegen::expr::{Graph, Id, Sym, SymKind};

/// A graph with symbols x, y, z (values 0.7, -1.3, 2.1).
fn graph() -> (Graph, [Id; 3]) {
    let mut g = Graph::new();
    let ids =
        [g.declare("x", SymKind::Config(0)), g.declare("y", SymKind::Config(1)), g.declare("z", SymKind::Config(2))];
    (g, ids)
}

const VALUES: [f64; 3] = [0.7, -1.3, 2.1];

fn parse_in(g: &mut Graph, ids: [Id; 3], src: &str) -> Id {
    let resolve = |n: &str| ["x", "y", "z"].iter().position(|&s| s == n).map(|i| ids[i]);
    parse(src, g, &resolve).unwrap_or_else(|e| panic!("{src}: {e}"))
}

fn value(src: &str) -> f64 {
    let (mut g, ids) = graph();
    let e = parse_in(&mut g, ids, src);
    eval(&g, &[e], &|s: Sym| VALUES[s.0 as usize])[0]
}

/// Whether `a` and `b` build the same node.
fn same(a: &str, b: &str) -> bool {
    let (mut g, ids) = graph();
    parse_in(&mut g, ids, a) == parse_in(&mut g, ids, b)
}

fn error(src: &str) -> String {
    let (mut g, ids) = graph();
    let resolve = |n: &str| ["x", "y", "z"].iter().position(|&s| s == n).map(|i| ids[i]);
    parse(src, &mut g, &resolve).expect_err(src).to_string()
}

#[test]
fn precedence_and_associativity() {
    let (x, y, z) = (VALUES[0], VALUES[1], VALUES[2]);
    let cases: [(&str, f64); 10] = [
        ("x + y * z", x + y * z),
        ("(x + y) * z", (x + y) * z),
        ("x - y - z", x - y - z),
        ("x / y / z", x / y / z),
        ("-x^2", -(x * x)),
        ("2^3^2", 512.0),
        ("x^-2", 1.0 / (x * x)),
        ("-x * -y", x * y),
        ("atan2(y, x) + sqrt(z)", y.atan2(x) + z.sqrt()),
        ("ln(exp(z)) + abs(y) + tan(x) + 1.5e-1", z + y.abs() + x.tan() + 0.15),
    ];
    for (src, want) in cases {
        assert!((value(src) - want).abs() < 1e-14, "{src} = {}, want {want}", value(src));
    }
}

#[test]
fn parse_errors_point_at_the_column() {
    let cases = [
        ("x + ", "column 5: expected a number, a name or `(`, found end of expression"),
        ("x + w", "column 5: unknown name `w`"),
        ("sinh(x)", "column 1: unknown function `sinh` (known: sin cos tan sqrt exp ln abs atan2)"),
        ("(x", "column 3: expected `)`, found end of expression"),
        ("x y", "column 3: unexpected name `y` after a complete expression"),
        ("x $ y", "column 3: unexpected character `$`"),
        ("atan2(x)", "column 8: expected `,`, found `)`"),
    ];
    for (src, want) in cases {
        assert_eq!(error(src), want, "{src}");
    }
    let deep = format!("{}x{}", "(".repeat(300), ")".repeat(300));
    assert!(error(&deep).contains("nested deeper than"));
}

#[test]
fn simplification_at_construction() {
    let cases = [
        ("x + 0", "x"),
        ("0 * y + x", "x"),
        ("1 * x", "x"),
        ("x - x", "0"),
        ("-(-x)", "x"),
        ("x + x", "2 * x"),
        ("3 * x - x", "2 * x"),
        ("2 * 3 * x", "6 * x"),
        ("x * x", "x^2"),
        ("x / 1", "x"),
        ("x / x", "1"),
        ("x / 2", "0.5 * x"),
        ("(-x) * y", "-(x * y)"),
        ("sin(-x)", "-sin(x)"),
        ("cos(-x)", "cos(x)"),
        ("x * y", "y * x"),
        ("2 + 3", "5"),
        ("sqrt(x^2)", "abs(x)"),
    ];
    for (a, b) in cases {
        assert!(same(a, b), "{a} should simplify to {b}");
    }
}

#[test]
fn equal_subexpressions_are_one_node() {
    let (mut g, ids) = graph();
    let a = parse_in(&mut g, ids, "sin(x + y) * z");
    let n = g.len();
    let b = parse_in(&mut g, ids, "z * sin(y + x)");
    assert_eq!(a, b);
    assert_eq!(g.len(), n, "no new nodes for an expression already present");
}

#[test]
fn derivative_rules_against_differences() {
    let cases = [
        "x * y + z",
        "x / y",
        "sin(x) * cos(y)",
        "tan(x)",
        "sqrt(z) + exp(x)",
        "ln(z) * x^3",
        "atan2(y, x)",
        "abs(y) * x",
        "x^y",
        "z^0.3",
        "(x + y)^-2",
        "-(x * sin(y * z))",
        "sqrt(x^2 + y^2) * atan2(z, x / y) - exp(y * z) / (1 + x^2)",
    ];
    for src in cases {
        let (mut g, ids) = graph();
        let e = parse_in(&mut g, ids, src);
        for k in 0..3 {
            let d = partial(&mut g, &[e], Sym(k as u32))[0];
            let at =
                |dx: f64| eval(&g, &[e], &|s: Sym| VALUES[s.0 as usize] + if s.0 as usize == k { dx } else { 0.0 })[0];
            let h = 1e-4;
            let fd = (at(-2.0 * h) - 8.0 * at(-h) + 8.0 * at(h) - at(2.0 * h)) / (12.0 * h);
            let got = eval(&g, &[d], &|s: Sym| VALUES[s.0 as usize])[0];
            assert!((got - fd).abs() <= 1e-8 * fd.abs().max(1.0), "d({src})/d{k}: {got} vs {fd}");
        }
    }
}

#[test]
fn reverse_mode_gradients_equal_forward_mode_partials() {
    let cases =
        ["x * y + z", "x / y - sin(x * z)", "sqrt(z) * x^3 + atan2(y, x)", "(x + y)^-2 * exp(z) + abs(y) * x^y"];
    for src in cases {
        let (mut g, ids) = graph();
        let e = parse_in(&mut g, ids, src);
        let syms = [Sym(0), Sym(1), Sym(2)];
        let reverse = gradient(&mut g, e, &syms);
        let forward: Vec<Id> = syms.iter().map(|&s| partial(&mut g, &[e], s)[0]).collect();
        let at = |roots: &[Id]| eval(&g, roots, &|s: Sym| VALUES[s.0 as usize]);
        for (r, f) in at(&reverse).iter().zip(at(&forward)) {
            assert!((r - f).abs() <= 1e-14 * f.abs().max(1.0), "∇({src}): {r} vs {f}");
        }
    }
    // A symbol the expression does not use has gradient 0.
    let (mut g, ids) = graph();
    let e = parse_in(&mut g, ids, "x * y");
    let z = gradient(&mut g, e, &[Sym(2)])[0];
    assert_eq!(g.as_const(z), Some(0.0));
}

#[test]
fn derivatives_are_memoised_and_shared() {
    let (mut g, ids) = graph();
    let e = parse_in(&mut g, ids, "sin(x * y) + sin(x * y)^2");
    let d1 = partial(&mut g, &[e], Sym(0))[0];
    let n = g.len();
    let d2 = partial(&mut g, &[e], Sym(0))[0];
    assert_eq!(d1, d2);
    assert_eq!(g.len(), n, "differentiating again builds nothing new");
}
