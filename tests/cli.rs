//! The `nmm` binary: its subcommands, and one-line errors with exit code 2 on bad input.

use std::io::Write;
use std::process::{Command, Output, Stdio};

mod common;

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
    for e in nmm::models::REGISTRY.iter() {
        assert!(s.contains(e.name) && s.contains(&e.configuration.join(", ")), "{s}");
    }
    assert!(s.contains("car_2r                  6    2    1    1    2"), "{s}");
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
    let cases: [&[&str]; 26] = [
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
        &["help", "extra"],
        &["run", "scenarios/paper_law5.json", "--log-every", "0"],
        &["check", "car_2r", "--points", "0"],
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
    let dir = common::Scratch::new("cli-run");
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
    for (figure, size) in [("errors.png", (1200, 450)), ("inputs.png", (900, 900)), ("motion.png", (1000, 1000))] {
        let png = std::fs::read(dir.join("paper_law10").join(figure)).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{figure} is a PNG");
        let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!((width, height), size, "{figure}");
        assert!(png.len() > 20_000, "{figure} has content");
    }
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
    let dirs: Vec<_> = (0..2).map(|i| common::Scratch::new(&format!("det-{i}"))).collect();
    for d in &dirs {
        assert!(nmm(&["run", file, "--out", d.to_str().unwrap()], "").status.success());
    }
    let read = |d: &std::path::Path| std::fs::read(d.join("paper_law8_alpha025/log.csv")).unwrap();
    assert!(read(&dirs[0]) == read(&dirs[1]), "log.csv differs between runs");
}

#[test]
fn every_bad_scenario_gives_its_expected_message_and_writes_nothing() {
    let out_dir = common::Scratch::new("bad-scenarios");
    let mut files: Vec<_> = std::fs::read_dir("tests/bad_scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    assert!(files.len() >= 12, "only {} bad scenarios", files.len());
    for file in &files {
        let expected = std::fs::read_to_string(file.with_extension("expected")).unwrap();
        let out = nmm(&["run", file.to_str().unwrap(), "--out", out_dir.to_str().unwrap()], "");
        assert_eq!(out.status.code(), Some(2), "{}", file.display());
        assert_eq!(text(&out.stderr), expected, "{}", file.display());
    }
    assert!(!out_dir.exists(), "a refused scenario wrote into --out");
    assert!(!std::path::Path::new("/tmp/nmm-escape").exists(), "a scenario name escaped --out");
}

#[test]
fn failed_steps_are_visible_in_the_table_the_log_and_the_exit_code() {
    let dir = common::Scratch::new("failing");
    let out = nmm(&["run", "tests/scenarios/failing_steps.json", "--out", dir.to_str().unwrap()], "");
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.lines().any(|l| l.starts_with("nmm: failing_steps: ") && l.contains(" steps failed (first at t = ")),
        "{err}"
    );
    let table = text(&out.stdout);
    let row = table.lines().find(|l| l.starts_with("failing_steps")).unwrap();
    let header = table.lines().next().unwrap();
    assert!(header.contains("failed"), "{header}");
    let csv = std::fs::read_to_string(dir.join("failing_steps/log.csv")).unwrap();
    let columns: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| columns.iter().position(|c| *c == name).unwrap();
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect();
    let failed: Vec<&Vec<f64>> = rows.iter().filter(|r| r[col("failed")] == 1.0).collect();
    assert!(!failed.is_empty() && failed.len() < rows.len(), "{row}");
    assert!(row.split_whitespace().any(|w| w == failed.len().to_string()), "{row}");
    for r in &failed {
        // The robot is stopped; its error is the true one (NaN where the task is NaN), never a
        // fabricated zero, and the inversion reports nothing.
        assert_eq!((r[col("theta1_dot")], r[col("v")], r[col("omega")]), (0.0, 0.0, 0.0));
        assert!(r[col("e_norm")] != 0.0 && r[col("sigma_min")].is_nan());
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("failing_steps/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["failed_steps"].as_u64().unwrap() as usize, failed.len());
    // A scenario that expects failures exits 0 with the same table entry.
    let out = nmm(&["run", "tests/scenarios/expected_failures.json", "--out", dir.to_str().unwrap()], "");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}

/// `nmm` with raw (possibly non-UTF-8) arguments.
fn nmm_os(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nmm")).args(args).output().expect("nmm runs")
}

#[test]
fn overflowing_values_end_in_a_table_not_a_panic() {
    // A fixed point at 1e308 from x = -1e308: every error overflows, every step fails (as the
    // scenario expects), and the figures clip what they cannot draw.
    let dir = common::Scratch::new("huge");
    let out = nmm(&["run", "tests/scenarios/huge_values.json", "--out", dir.to_str().unwrap()], "");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("huge_values"));
    assert!(dir.join("huge_values/motion.png").exists());
}

#[test]
fn non_utf8_arguments_are_paths_or_one_line_errors() {
    use std::os::unix::ffi::OsStrExt;
    let bad = std::ffi::OsStr::from_bytes(b"\xff.json");
    for cmd in ["codegen", "ops", "eval", "check"] {
        let out = nmm_os(&[std::ffi::OsStr::new(cmd), bad]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {err}");
        assert!(
            err.starts_with("nmm: error: ") && err.contains(".json: cannot read") && err.lines().count() == 1,
            "{cmd}: {err}"
        );
    }
    let out = nmm_os(&[std::ffi::OsStr::new("run"), bad]);
    assert_eq!(out.status.code(), Some(2));
    let out = nmm_os(&[std::ffi::OsStr::new("models"), std::ffi::OsStr::new("--out"), bad]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
}

#[test]
fn eval_answers_the_lines_after_a_non_utf8_line() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nmm"))
        .args(["eval", "car_2r"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let good = b"{\"q\":[0,0,0,0,0,0]}\n";
    let input = [&good[..], b"\xff\xfe not utf-8\n", &good[..]].concat();
    child.stdin.take().unwrap().write_all(&input).unwrap();
    let out = child.wait_with_output().unwrap();
    let lines: Vec<serde_json::Value> = text(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 3);
    assert!(lines[0].get("f").is_some() && lines[2].get("f").is_some());
    assert_eq!(lines[1]["line"], 2);
    assert!(lines[1]["error"].as_str().unwrap().starts_with("not UTF-8"));
}

#[test]
fn only_regular_model_files_of_bounded_size_are_read() {
    let dir = common::Scratch::new("files");
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("fifo.json");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let big = dir.join("big.json");
    std::fs::write(&big, vec![b' '; (1 << 20) + 1]).unwrap();
    for (file, message) in [
        (fifo.to_str().unwrap(), "not a regular file"),
        ("/dev/zero", "not a regular file"),
        (big.to_str().unwrap(), "larger than the limit of 1048576 bytes"),
    ] {
        let out = nmm(&["check", file], "");
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(message) && err.lines().count() == 1, "{file}: {err}");
    }
}

#[test]
fn a_long_run_streams_its_log_in_bounded_memory() {
    // 1e6 steps (1000 s at 1 kHz) under a 200 MB address-space limit: the whole log in memory
    // took 722 MB of it; streamed, the run needs the same memory as a short one.
    let dir = common::Scratch::new("long");
    std::fs::create_dir_all(&dir).unwrap();
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("scenarios/paper_law10.json").unwrap()).unwrap();
    s["name"] = "long".into();
    s["duration"] = 1000.0.into();
    s["trajectory"] = serde_json::json!({ "kind": "fixed", "point": [2.0, 1.0] });
    let file = dir.join("long.json");
    std::fs::write(&file, s.to_string()).unwrap();
    let script = format!(
        "ulimit -v 200000 && exec {} run {} --out {} --log-every 1000",
        env!("CARGO_BIN_EXE_nmm"),
        file.display(),
        dir.display()
    );
    let out = Command::new("sh").arg("-c").arg(&script).output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("long/log.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 1001, "header, every 1000th of 1,000,001 rows");
    assert!(csv.lines().last().unwrap().starts_with("1000,"), "the last row is kept");
}

#[test]
fn a_scenario_the_interpreter_cannot_run_is_refused_before_any_run_starts() {
    // A model file asked to run in f32: the interpreter evaluates in f64 only.
    let dir = common::Scratch::new("refuse-first");
    std::fs::create_dir_all(&dir).unwrap();
    let mut model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("models/car_2r.json").unwrap()).unwrap();
    model["name"] = "five".into();
    model["arm"]["joints"] = (1..=5).map(|i| serde_json::json!({ "name": format!("q{i}"), "length": 0.3 })).collect();
    model.as_object_mut().unwrap().remove("limits");
    std::fs::write(dir.join("five.json"), model.to_string()).unwrap();
    let scenario = serde_json::json!({
        "model": "five.json",
        "law": { "kind": "dynamic", "kp": 1.0, "kd": 2.0, "dm": 1.0, "dp": 1.0 },
        "filter": { "kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2 },
        "trajectory": { "kind": "fixed", "point": [1.0, 0.5] },
        "duration": 1.0,
        "step": 0.001
    });
    std::fs::write(dir.join("five_law10.json"), scenario.to_string()).unwrap();
    let out = dir.join("out");
    let o = nmm(
        &[
            "run",
            "scenarios/paper_law8.json",
            dir.join("five_law10.json").to_str().unwrap(),
            "--f32",
            "--out",
            out.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("five_law10: five: f32 runs need the generated code") && err.lines().count() == 1, "{err}");
    assert!(!out.exists(), "a run was written before the refusal");
}

#[test]
fn the_built_in_models_and_the_case_study_work_from_any_folder() {
    // As after `cargo install`: the working folder holds none of the repository's files.
    let dir = common::Scratch::new("elsewhere");
    std::fs::create_dir_all(&dir).unwrap();
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_nmm")).args(args).current_dir(&dir).output().unwrap();
    let ops = run(&["ops", "car_2r"]);
    assert!(ops.status.success(), "{}", text(&ops.stderr));
    let here = nmm(&["ops", "car_2r"], "");
    assert_eq!(text(&ops.stdout), text(&here.stdout), "the built listing differs from one made from the file");
    assert!(text(&ops.stdout).contains("acceleration_terms"));
    let bare = run(&[]);
    assert!(bare.status.success(), "{}", text(&bare.stderr));
    for name in ["paper_law5", "paper_law8", "paper_law8_alpha025", "paper_law10"] {
        assert!(dir.join("out").join(name).join("report.html").is_file(), "{name} not run");
    }
    assert!(dir.join("out/index.html").is_file());
}

#[test]
fn eval_refuses_a_key_given_twice() {
    // As in model and scenario files: the last one would win silently.
    let input = "{\"q\":[0,0,0,0,0,0],\"q\":[1,1,1,1,1,1]}\n{\"q\":[0,0,0,0,0,0],\"u_phi\":[0.5]}\n";
    let out = nmm(&["eval", "car_2r"], input);
    assert!(out.status.success());
    let lines: Vec<serde_json::Value> = text(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let error = lines[0]["error"].as_str().unwrap();
    assert!(error.starts_with("invalid JSON at line 1 column") && error.ends_with("duplicate key `q`"), "{error}");
    // The next line is answered, with the wheels' commands.
    assert_eq!(lines[1]["wheels"], serde_json::json!(["rear", "front"]));
    assert_eq!(lines[1]["steering_rates"][1], 0.5);
}

#[test]
fn nmm_check_passes_a_model_whose_task_exceeds_its_inputs() {
    // σ_t = 3 > μ_m + μ_p = 2: the loader accepts it (law (10) runs it) and H ≡ 0; the check
    // used to fail it ("H̃ exceeds the product of column norms", "got NaN, want NaN").
    let out = nmm(&["check", "tests/oversized/car_1r_pose.json", "--points", "40"], "");
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", text(&out.stderr));
    assert!(stdout.contains("skipped: σ_t = 3 > μ_m + μ_p = 2: H and H̃ vanish (checked)"), "{stdout}");
    assert!(stdout.contains("every check passed"), "{stdout}");
}

#[test]
fn a_custom_bases_steering_has_no_unit_it_did_not_declare() {
    // inputs.png and the report label panels by these units: a custom base's steering input
    // was labelled rad/s although its model file says nothing of units.
    let custom = nmm::registry::find("car_2r_custom").unwrap();
    assert_eq!(custom.input_units.last(), Some(&""));
    assert_eq!(custom.configuration_units.last(), Some(&""));
    let car = nmm::registry::find("car_2r").unwrap();
    assert_eq!((car.input_units.last(), car.configuration_units.last()), (Some(&"rad/s"), Some(&"rad")));
}
