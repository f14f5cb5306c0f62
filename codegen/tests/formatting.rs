//! The emitter's own layout of function bodies gives the text prettyplease gives, on every
//! model file, on long synthetic chains and with another runtime path and trigonometry.

use nmm_codegen::{generate_with, synthetic, Formatter, Options, Trig};

/// Both formatters on one model; on a difference, the first differing lines.
fn same_text(file: &str, text: &str, options: Options) {
    let layout = generate_with(file, text, &Options { formatter: Formatter::Layout, ..options.clone() }).unwrap();
    let reference = generate_with(file, text, &Options { formatter: Formatter::Prettyplease, ..options }).unwrap();
    if layout.code != reference.code {
        let (a, b): (Vec<&str>, Vec<&str>) = (layout.code.lines().collect(), reference.code.lines().collect());
        let at = a.iter().zip(&b).position(|(x, y)| x != y).unwrap_or(a.len().min(b.len()));
        let context = |lines: &[&str]| lines[at.saturating_sub(3)..(at + 4).min(lines.len())].join("\n");
        panic!(
            "{file}: the layout differs from prettyplease at line {}:\n--- layout\n{}\n--- prettyplease\n{}",
            at + 1,
            context(&a),
            context(&b)
        );
    }
}

#[test]
fn every_model_file_reads_as_prettyplease_prints_it() {
    let mut files: Vec<_> = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../models"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(files.len() >= 14);
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        same_text(&path.to_string_lossy(), &text, Options::default());
    }
}

#[test]
fn long_chains_and_other_options_read_the_same() {
    for n in [1, 7, 12] {
        same_text("models/spatial.json", &synthetic::spatial_chain(n), Options::default());
        same_text("models/planar.json", &synthetic::planar_chain(n), Options::default());
    }
    let other = Options { runtime: "::nmm::runtime".to_string(), trig: Trig::Std, ..Options::default() };
    same_text("models/spatial.json", &synthetic::spatial_chain(6), other);
    let libm = Options {
        runtime: "crate::a_much_longer_path::to_the::runtime".to_string(),
        trig: Trig::Libm,
        ..Options::default()
    };
    same_text("models/planar.json", &synthetic::planar_chain(9), libm);
}

/// Random expressions over long names, for lines that break in every construct.
fn expression() -> impl proptest::strategy::Strategy<Value = String> {
    use proptest::prelude::*;
    let leaf = prop_oneof![
        Just("shoulder_pitch".to_string()),
        Just("x".to_string()),
        Just("heading_y".to_string()),
        Just("phi".to_string()),
        Just("gain_k".to_string()),
        (-1e3f64..1e3).prop_map(|v| format!("({v})")),
        Just("1e-7".to_string()),
    ];
    leaf.prop_recursive(7, 96, 3, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone(), prop_oneof![Just("+"), Just("-"), Just("*"), Just("/")])
                .prop_map(|(a, b, op)| format!("({a} {op} {b})")),
            inner.clone().prop_map(|a| format!("-({a})")),
            (
                inner.clone(),
                prop_oneof![Just("sin"), Just("cos"), Just("sqrt"), Just("exp"), Just("ln"), Just("abs"), Just("tan")]
            )
                .prop_map(|(a, f)| format!("{f}({a})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("atan2({a}, {b})")),
            (inner.clone(), prop_oneof![Just("2"), Just("3"), Just("-2"), Just("1.5")])
                .prop_map(|(a, n)| format!("({a})^{n}")),
            (inner.clone(), inner).prop_map(|(a, b)| format!("({a})^({b})")),
        ]
    })
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 64, ..proptest::prelude::ProptestConfig::default() })]

    #[test]
    fn random_expressions_read_as_prettyplease_prints_them(e1 in expression(), e2 in expression(), g in expression()) {
        let model = format!(
            r#"{{
  "name": "random_{n}",
  "parameters": {{ "gain_k": 2.0 }},
  "arm": {{ "kind": "custom", "joints": [{{ "name": "shoulder_pitch" }}] }},
  "base": {{ "kind": "custom", "pose": ["x", "heading_y"], "steering": ["phi"], "drive_inputs": ["v"],
            "steering_inputs": ["w"], "gp_columns": [["cos(phi) * {g}", "sin(phi)"]] }},
  "task": {{ "kind": "custom", "outputs": [
      {{ "name": "out1", "expr": "{e1}" }},
      {{ "name": "out2", "expr": "{e2}" }} ] }}
}}"#,
            n = e1.len()
        );
        // Expressions the loader refuses (a task that ignores the base, a constant division by
        // zero) have nothing to format.
        proptest::prop_assume!(nmm_codegen::generate("models/random.json", &model).is_ok());
        same_text("models/random.json", &model, Options::default());
    }
}
