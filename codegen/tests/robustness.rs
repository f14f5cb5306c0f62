//! Property tests: the expression parser and the model loader never panic. Every input ends
//! in a value or in a located error, for arbitrary strings and for mutated model files.

use proptest::prelude::*;
use serde_json::Value;

use nmm_codegen::expr::parse::parse;
use nmm_codegen::expr::{Graph, SymKind};

const CASES: u32 = 2000;

/// A fixed seed keeps `cargo test` deterministic; the fuzz targets (fuzz/) explore further.
/// Cases that once failed are replayed from robustness.proptest-regressions.
fn config() -> ProptestConfig {
    ProptestConfig {
        cases: CASES,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6e6d6d),
        ..ProptestConfig::default()
    }
}

fn parse_str(src: &str) -> Result<(), (usize, String)> {
    let mut g = Graph::new();
    let x = g.declare("x", SymKind::Config(0));
    let y = g.declare("y", SymKind::Config(1));
    let resolve = |n: &str| match n {
        "x" => Some(x),
        "y" => Some(y),
        _ => None,
    };
    parse(src, &mut g, &resolve).map(|_| ()).map_err(|e| (e.column, e.message))
}

fn check_parse(src: &str) -> Result<(), TestCaseError> {
    if let Err((column, message)) = parse_str(src) {
        prop_assert!(column >= 1 && column <= src.chars().count() + 1, "column {column} outside `{src}`");
        prop_assert!(!message.is_empty());
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn parser_never_panics_on_arbitrary_strings(src in any::<String>()) {
        check_parse(&src)?;
    }

    #[test]
    fn parser_never_panics_on_grammar_like_strings(src in "[xy0-9.eE+*/^(),\\- ]{0,60}|(sin|cos|atan2|sqrt|ln|exp|abs|tan|[xy(),+*/^-]|[0-9.]+){0,30}") {
        check_parse(&src)?;
    }
}

fn model_files() -> Vec<(String, Value)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    nmm_codegen::write::model_files(&dir)
        .unwrap()
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p.display().to_string(), serde_json::from_str(&text).unwrap())
        })
        .collect()
}

/// Every path in a document: object keys and array indices from the root.
fn paths(v: &Value, here: Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(here.clone());
    match v {
        Value::Object(m) => m.iter().for_each(|(k, c)| {
            let mut p = here.clone();
            p.push(Step::Key(k.clone()));
            paths(c, p, out);
        }),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, c)| {
            let mut p = here.clone();
            p.push(Step::Index(i));
            paths(c, p, out);
        }),
        _ => {}
    }
}

#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn at<'a>(v: &'a mut Value, path: &[Step]) -> &'a mut Value {
    path.iter().fold(v, |v, s| match s {
        Step::Key(k) => &mut v[k.as_str()],
        Step::Index(i) => &mut v[*i],
    })
}

#[derive(Clone, Debug)]
enum Mutation {
    Replace(Value),
    Remove,
    Rename(String),
}

fn values() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>().prop_map(|x| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)),
        prop_oneof![Just(0i64), Just(-1), Just(1), Just(i64::MAX)].prop_map(|n| Value::Number(n.into())),
        prop_oneof![
            Just("x"),
            Just("theta1"),
            Just("phi"),
            Just("l / 0"),
            Just("sin("),
            Just("rear"),
            Just("custom"),
            Just("planar"),
            Just("car_like"),
            Just(""),
            Just("q"),
            Just("v * x"),
            Just("1e400"),
            Just("l^l^l"),
        ]
        .prop_map(|s| Value::String(s.to_string())),
        Just(Value::Array(vec![])),
        Just(Value::Object(Default::default())),
        Just(serde_json::json!(["x", "y"])),
        Just(serde_json::json!([["cos(phi)"]])),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => values().prop_map(Mutation::Replace),
        1 => Just(Mutation::Remove),
        1 => prop_oneof![Just("kind"), Just("nmae"), Just("joints"), Just("x")].prop_map(|s| Mutation::Rename(s.to_string())),
    ]
}

fn mutate(doc: &mut Value, which: usize, m: &Mutation) {
    let mut all = Vec::new();
    paths(doc, Vec::new(), &mut all);
    let path = &all[which % all.len()];
    match (m, path.split_last()) {
        (Mutation::Replace(v), _) => *at(doc, path) = v.clone(),
        (Mutation::Remove, Some((Step::Key(k), parent))) => {
            if let Value::Object(o) = at(doc, parent) {
                o.remove(k);
            }
        }
        (Mutation::Remove, Some((Step::Index(i), parent))) => {
            if let Value::Array(a) = at(doc, parent) {
                a.remove(*i);
            }
        }
        (Mutation::Rename(new), Some((Step::Key(k), parent))) => {
            if let Value::Object(o) = at(doc, parent) {
                if let Some(v) = o.remove(k) {
                    o.insert(new.clone(), v);
                }
            }
        }
        _ => {}
    }
}

fn check_load(file: &str, text: &str) -> Result<(), TestCaseError> {
    if let Err(e) = nmm_codegen::generate(file, text) {
        prop_assert_eq!(&e.file, file);
        prop_assert!(!e.message.is_empty());
        prop_assert!(!e.to_string().contains('\n'), "one-line message: {}", e);
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn loader_never_panics_on_mutated_model_files(
        model in any::<prop::sample::Index>(),
        edits in prop::collection::vec((any::<usize>(), mutation()), 1..4),
    ) {
        let files = model_files();
        let (file, mut doc) = files[model.index(files.len())].clone();
        for (which, m) in &edits {
            mutate(&mut doc, *which, m);
        }
        check_load(&file, &doc.to_string())?;
    }

    #[test]
    fn loader_never_panics_on_corrupted_text(
        model in any::<prop::sample::Index>(),
        cuts in prop::collection::vec((any::<prop::sample::Index>(), any::<char>()), 1..6),
    ) {
        let files = model_files();
        let (file, doc) = &files[model.index(files.len())];
        let mut chars: Vec<char> = serde_json::to_string_pretty(doc).unwrap().chars().collect();
        for (at, c) in &cuts {
            let i = at.index(chars.len());
            chars[i] = *c;
        }
        check_load(file, &chars.into_iter().collect::<String>())?;
    }
}
