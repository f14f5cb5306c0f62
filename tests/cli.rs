//! The `nmm` binary: its subcommands, and one-line errors with exit code 2 on bad input.

use std::io::Write;
use std::process::{Command, Output, Stdio};

fn nmm(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nmm"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("nmm runs");
    child.stdin.take().unwrap().write_all(stdin.as_bytes()).unwrap();
    child.wait_with_output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).unwrap()
}

#[test]
fn models_lists_every_model_with_its_dimensions_and_order() {
    let out = nmm(&["models"], "");
    assert!(out.status.success());
    let s = text(&out.stdout);
    for e in nmm::models::REGISTRY {
        assert!(s.contains(e.name) && s.contains(&e.configuration.join(", ")), "{s}");
    }
    assert!(s.contains("car_2r              6    2    1    1    2"), "{s}");
}

#[test]
fn eval_answers_every_line_and_reports_bad_lines_by_number() {
    let input = "{\"q\":[0.1,0.2,0.3,0.4,0.5,0.6],\"u_m\":[0.1,0.2],\"u_p\":[0.3]}\nnot json\n{\"q\":[1,2]}\n{\"q\":[0,0,0,0,0,0]}\n";
    let out = nmm(&["eval", "car_2r"], input);
    assert!(out.status.success());
    let lines: Vec<serde_json::Value> = text(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 4);
    for key in ["f", "jbar", "jm", "jp", "gp", "dgp_dphi", "a", "b", "h", "grad_h"] {
        assert!(lines[0].get(key).is_some(), "missing {key}");
    }
    assert_eq!(lines[0]["grad_h"].as_array().unwrap().len(), 6);
    assert_eq!(lines[0]["a"].as_array().unwrap()[0].as_array().unwrap().len(), 4);
    assert_eq!(lines[1]["line"], 2);
    assert!(lines[1]["error"].as_str().unwrap().starts_with("invalid JSON"));
    assert_eq!(lines[2]["error"], "`q` needs 6 numbers, got 2");
    // The same values as the library computes.
    let p = nmm::registry::Point { q: vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6], u_m: vec![0.1, 0.2], u_p: vec![0.3] };
    let o = (nmm::registry::find("car_2r").unwrap().eval_f64)(&p).unwrap();
    assert_eq!(lines[0]["h"].as_f64().unwrap(), o.h);
    assert_eq!(lines[0]["b"][1].as_f64().unwrap(), o.b[1]);
    assert!(lines[3]["f"].is_array());
}

#[test]
fn codegen_prints_the_generated_module() {
    let out = nmm(&["codegen", "car_2r"], "");
    assert!(out.status.success());
    assert_eq!(text(&out.stdout), nmm::registry::find("car_2r").unwrap().generated.unwrap());
    let out = nmm(&["codegen", "models/car_2r.json"], "");
    assert_eq!(text(&out.stdout), nmm::registry::find("car_2r").unwrap().generated.unwrap());
}

#[test]
fn ops_prints_a_table_of_every_function() {
    let out = nmm(&["ops", "car_2r"], "");
    assert!(out.status.success());
    let s = text(&out.stdout);
    for f in ["f ", "jbar", "a ", "b ", "h ", "grad_h", "acceleration_terms"] {
        assert!(s.lines().any(|l| l.starts_with(f)), "{f} missing:\n{s}");
    }
}

#[test]
fn bad_arguments_get_one_line_and_exit_code_2() {
    let cases: [&[&str]; 23] = [
        &["frobnicate"],
        &["eval"],
        &["eval", "no_such_model"],
        &["eval", "car_2r", "extra"],
        &["codegen", "missing.json"],
        &["ops", "tests/bad_models/bad_drive.json"],
        &["models", "extra"],
        &["run"],
        &["run", "scenarios/no_such.json"],
        &["run", "scenarios/paper_law5.json", "--out"],
        &["run", "tests/bad_scenarios/unknown_law.json"],
        &["run", "tests/bad_scenarios/bad_gain.json"],
        &["run", "tests/bad_scenarios/malformed.json"],
        &["run", "tests/bad_scenarios/huge_number.json"],
        &["run", "--frobnicate", "scenarios/paper_law5.json"],
        &["run", "scenarios/paper_law5.json", "--out", "a", "b"],
        &["figures", "--out"],
        &["figures", "scenarios/no_such.json"],
        &["ops"],
        &["codegen", "no_such_model"],
        &["codegen", "a", "b"],
        &["eval", "tests/bad_models/bad_drive.json"],
        &["--version-please"],
    ];
    for args in cases {
        let out = nmm(args, "");
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("nmm: error: "), "{args:?}: {err}");
    }
}

#[test]
fn a_bad_scenario_names_the_file_and_the_field() {
    let out = nmm(&["run", "tests/bad_scenarios/bad_gain.json"], "");
    assert_eq!(
        text(&out.stderr),
        "nmm: error: tests/bad_scenarios/bad_gain.json: at `law.gain`: expected 2 numbers, found 3\n"
    );
    let out = nmm(&["run", "tests/bad_scenarios/unknown_law.json"], "");
    assert_eq!(
        text(&out.stderr),
        "nmm: error: tests/bad_scenarios/unknown_law.json: at `law.kind`: unknown law `pseudo` (known: pseudoinverse, gradient, dynamic)\n"
    );
}

#[test]
fn run_writes_the_log_and_the_summary() {
    let dir = std::env::temp_dir().join(format!("nmm-cli-run-{}", std::process::id()));
    let out = nmm(&["run", "scenarios/paper_law10.json", "--out", dir.to_str().unwrap()], "");
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("paper_law10/log.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in ["t", "theta1", "phi", "theta1_dot", "v", "omega", "x_ee_d", "x_ee", "e_x_ee", "H", "sqrt_det_aat"] {
        assert!(header.split(',').any(|c| c == col), "{col} missing from {header}");
    }
    assert_eq!(csv.lines().count(), 30_002, "header and one row per step from 0 to 30 s");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("paper_law10/summary.json")).unwrap()).unwrap();
    assert!(summary["final_error"].as_f64().unwrap() < 1e-4);
    assert!(text(&out.stdout).contains("paper_law10"));
    for (figure, size) in [("errors.png", (1200, 450)), ("inputs.png", (900, 700)), ("motion.png", (1000, 1000))] {
        let png = std::fs::read(dir.join("paper_law10").join(figure)).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{figure} is a PNG");
        let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!((width, height), size, "{figure}");
        assert!(png.len() > 20_000, "{figure} has content");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_same_scenario_gives_a_bitwise_identical_log() {
    let file = "scenarios/paper_law8_alpha025.json";
    let s = nmm::scenario::parse(file, &std::fs::read_to_string(file).unwrap()).unwrap();
    let e = nmm::registry::find(&s.model).unwrap();
    let (a, b) = (
        nmm::sim::run(e, &s, nmm::registry::Scalar::F64).unwrap(),
        nmm::sim::run(e, &s, nmm::registry::Scalar::F64).unwrap(),
    );
    assert_eq!(a.columns, b.columns);
    let bits = |l: &nmm::sim::Log| l.rows.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    // And across processes: two runs of the binary write the same log.csv.
    let dirs: Vec<_> =
        (0..2).map(|i| std::env::temp_dir().join(format!("nmm-det-{}-{i}", std::process::id()))).collect();
    for d in &dirs {
        assert!(nmm(&["run", file, "--out", d.to_str().unwrap()], "").status.success());
    }
    let read = |d: &std::path::Path| std::fs::read(d.join("paper_law8_alpha025/log.csv")).unwrap();
    assert!(read(&dirs[0]) == read(&dirs[1]), "log.csv differs between runs");
    for d in &dirs {
        std::fs::remove_dir_all(d).unwrap();
    }
}
