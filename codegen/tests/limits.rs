//! Generator limits: deep nesting and very large expressions end in a result or a clear
//! error, never a stack overflow or a hang.

fn model_with_task(expr: &str) -> String {
    format!(
        r#"{{ "name": "big", "arm": {{ "kind": "custom", "joints": [{{ "name": "a" }}] }},
  "base": {{ "kind": "custom", "pose": ["x", "y"], "steering": ["phi"], "drive_inputs": ["v"],
            "steering_inputs": ["w"], "gp_columns": [["cos(phi)", "sin(phi)"]] }},
  "task": {{ "kind": "custom", "outputs": [{{ "name": "out", "expr": "{expr}" }}] }} }}"#
    )
}

#[test]
fn nesting_10000_deep_is_refused_with_a_located_error() {
    for expr in [
        format!("{}a{}", "(".repeat(10_000), ")".repeat(10_000)),
        format!("{}a", "-".repeat(10_000)),
        format!("a{}", "^a".repeat(10_000)),
        format!("{}a{}", "sin(".repeat(10_000), ")".repeat(10_000)),
    ] {
        let err = nmm_codegen::generate("models/big.json", &model_with_task(&expr)).unwrap_err();
        assert_eq!(err.path, "task.outputs[0].expr");
        assert!(err.message.contains("nested deeper than 256 levels"), "{}", err.message);
    }
}

#[test]
fn a_chain_of_10000_operations_generates_without_deep_recursion() {
    // Left-associative sums and products are parsed iteratively, but they build a DAG that is
    // 10,000 nodes deep; differentiation, scheduling and printing must all cope.
    let terms: Vec<String> = (1..=10_000).map(|k| format!("{k} * a * x")).collect();
    let sum = terms.join(" + ");
    let g = nmm_codegen::generate("models/big.json", &model_with_task(&sum));
    // Like terms fold: the whole sum is one multiple of a * x.
    let g = g.unwrap();
    assert!(g.code.contains("50005000"), "the sum of 1..10000 is folded");

    let chain: String = (1..=10_000).fold("a".to_string(), |acc, k| format!("{acc} * x + {k}"));
    let start = std::time::Instant::now();
    let g = nmm_codegen::generate("models/big.json", &model_with_task(&chain)).unwrap();
    assert!(start.elapsed().as_secs() < 30, "took {:?}", start.elapsed());
    // Inline expressions are cut into bindings; no line of the output nests deeply.
    let deepest = g.code.lines().map(|l| l.matches('(').count()).max().unwrap_or(0);
    assert!(deepest < 64, "a line with {deepest} parentheses");
}

#[test]
fn deeply_nested_json_is_refused() {
    let doc = format!("{}{}", "[".repeat(10_000), "]".repeat(10_000));
    let err = nmm_codegen::generate("models/big.json", &doc).unwrap_err();
    assert!(err.message.starts_with("invalid JSON"), "{}", err.message);
}

#[test]
fn too_many_task_coordinates_are_refused() {
    let outputs: Vec<String> = (0..13).map(|i| format!(r#"{{ "name": "o{i}", "expr": "a + {i} * x" }}"#)).collect();
    let doc = model_with_task("a").replace(r#"[{ "name": "out", "expr": "a" }]"#, &format!("[{}]", outputs.join(",")));
    let err = nmm_codegen::generate("models/big.json", &doc).unwrap_err();
    assert_eq!(err.to_string(), "models/big.json: at `task`: 13 task coordinates; at most 12 are supported");
}

/// A car-like base with an n-link planar arm (as `nmm scaling` builds it).
#[test]
fn jbar_a_b_and_the_fused_steps_grow_linearly_with_the_arm() {
    let ops = |n: usize, f: &str| {
        let g = nmm_codegen::generate("models/scaling.json", &nmm_codegen::synthetic::planar_chain(n)).unwrap();
        g.ops.iter().find(|(name, _)| *name == f).unwrap().1.total()
    };
    for f in ["jbar", "a", "b", "acceleration_terms", "gradient_terms"] {
        let (n4, n8, n16) = (ops(4, f), ops(8, f), ops(16, f));
        // Linear: the same cost per link from 4 to 8 links as from 8 to 16.
        assert_eq!(n16 - n8, 2 * (n8 - n4), "{f}: {n4}, {n8}, {n16} ops for 4, 8, 16 links");
    }
}

#[test]
fn a_spatial_pose_chain_grows_linearly_h_and_its_gradient_included() {
    // σ_t = 6, the geometric pose: J's columns read off the chain, H by LDLᵀ, ∇H in reverse
    // mode. Linear: the same cost per six joints from 6 to 12 as from 12 to 24 (within 10 %).
    let ops =
        |n: usize| nmm_codegen::generate("models/scaling.json", &nmm_codegen::synthetic::spatial_chain(n)).unwrap().ops;
    let (a, b, c) = (ops(6), ops(12), ops(24));
    for f in ["jm", "b", "h", "grad_h", "gradient_terms", "acceleration_terms"] {
        let total =
            |o: &[(&str, nmm_codegen::emit::OpCount)]| o.iter().find(|(n, _)| *n == f).unwrap().1.total() as f64;
        let (n6, n12, n24) = (total(&a), total(&b), total(&c));
        let ratio = (n24 - n12) / (2.0 * (n12 - n6));
        assert!((0.9..=1.1).contains(&ratio), "{f}: {n6}, {n12}, {n24} ops for 6, 12, 24 joints");
    }
}

#[test]
fn an_expression_longer_than_the_limit_is_refused_without_echoing_it() {
    let expr = "a+".repeat(nmm_codegen::model::load::MAX_EXPR / 2) + "a";
    let err = nmm_codegen::generate("models/big.json", &model_with_task(&expr)).unwrap_err();
    assert_eq!(err.path, "task.outputs[0].expr");
    assert_eq!(
        err.message,
        format!("an expression of {} bytes: longer than {}", expr.len(), nmm_codegen::model::load::MAX_EXPR)
    );
}
