//! Every model the loader accepts runs, whatever its dimensions: spatial arms of 5, 9 and 13
//! joints with a geometric pose task (σ_t = 6) on a car-like base (the 5-joint one also on a
//! Justin-like base with one steered wheel), none of them built in,
//! each under law (5), (8) and (10)+(11) through `nmm run FILE`. The interpreter runs them on
//! the runtime's laws with dynamically sized matrices (the generated models run the same
//! laws on fixed-size ones; tests/interpreter.rs compares the two).
//!
//! Regulating to a point near the start, away from singularities and without filtering, each
//! law makes the task error follow its linear closed-loop dynamics exactly: law (5) with gain
//! k gives e(t) = e₀ exp(−k t), law (10)+(11) with F_P = 1, F_D = 2 started at rest gives
//! e(t) = e₀ (1 + t) exp(−t). The runs must end at those errors.

use std::process::Command;

mod common;

fn nmm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nmm")).args(args).output().unwrap()
}

/// The task at `q` by `nmm eval FILE`.
fn task(model: &std::path::Path, q: &[f64]) -> Vec<f64> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nmm"))
        .args(["eval", model.to_str().unwrap()])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    writeln!(child.stdin.take().unwrap(), "{}", serde_json::json!({ "q": q })).unwrap();
    let out = child.wait_with_output().unwrap();
    let answer: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    answer["f"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn spatial_arms_of_5_9_and_13_joints_run_every_law_with_their_closed_loop_error() {
    let dir = common::Scratch::new("any-dims");
    std::fs::create_dir_all(&dir).unwrap();
    let laws = [
        ("law5", serde_json::json!({ "kind": "pseudoinverse", "gain": 1.0 })),
        ("law8", serde_json::json!({ "kind": "gradient", "gain": 1.0, "alpha": 0.25 })),
        ("law10", serde_json::json!({ "kind": "dynamic", "kp": 1.0, "kd": 2.0, "dm": 1.0, "dp": 1.0 })),
    ];
    let mut scenarios = Vec::new();
    // The 5-joint arm twice: on the car, and on a Justin-like base with one steered wheel of
    // three (as an SO-101 on such a base would be).
    for (n, base) in [(5, "car"), (5, "justin"), (9, "car"), (13, "car")] {
        let mut file: serde_json::Value = serde_json::from_str(&nmm_codegen::synthetic::spatial_chain(n)).unwrap();
        if base == "justin" {
            file["name"] = format!("chain_{n}_justin").into();
            file["parameters"] = serde_json::json!({ "wx": 0.4, "wy": 0.35 });
            file["base"] = serde_json::json!({ "kind": "justin_like", "steered": 1, "wheels": [
                { "x": "wx", "y": 0 }, { "x": "-wx", "y": "wy" }, { "x": "-wx", "y": "-wy" }
            ] });
        }
        let model = dir.join(format!("chain_{n}_{base}.json"));
        std::fs::write(&model, file.to_string()).unwrap();
        // Arm joints at 0.3 rad, the base at the origin, the wheel steered 0.1 rad.
        let mut q0 = vec![0.3; n];
        q0.extend([0.0, 0.0, 0.0, 0.1]);
        let f = task(&model, &q0);
        assert_eq!(f.len(), 6, "chain_{n}: a spatial pose");
        // 6 cm away in position, the same orientation.
        let mut point = f.clone();
        for (x, dx) in point.iter_mut().zip([0.05, 0.03, -0.02]) {
            *x += dx;
        }
        for (law, spec) in &laws {
            let name = format!("chain_{n}_{base}_{law}");
            let scenario = serde_json::json!({
                "name": name, "model": model.to_str().unwrap(), "law": spec,
                "filter": { "kind": "filtering", "epsilon": 0.05, "lambda_max": 0.05 },
                "trajectory": { "kind": "fixed", "point": point }, "initial": q0,
                "duration": 5.0, "step": 0.001
            });
            let file = dir.join(format!("{name}.json"));
            std::fs::write(&file, scenario.to_string()).unwrap();
            scenarios.push((n, *law, name, file));
        }
    }
    let out = dir.join("out");
    let mut args = vec!["run".to_string()];
    args.extend(scenarios.iter().map(|(.., f)| f.display().to_string()));
    args.extend(["--out".into(), out.display().to_string()]);
    let o = nmm(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e0 = (0.05f64 * 0.05 + 0.03 * 0.03 + 0.02 * 0.02).sqrt();
    for (n, law, name, _) in &scenarios {
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(name).join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["failed_steps"], 0, "{name}");
        assert!(summary["first_filtered"].is_null(), "{name}: the filter acted");
        let pose = &summary["pose_errors"];
        let (start, end) = (pose["max_position_m"].as_f64().unwrap(), pose["final_position_m"].as_f64().unwrap());
        assert!((start - e0).abs() < 1e-9, "{name}: starts {start} m away, not {e0}");
        let t: f64 = 5.0;
        let expected = if *law == "law10" { e0 * (1.0 + t) * (-t).exp() } else { e0 * (-t).exp() };
        // Law (8)'s null-space term leaves the task error alone; holding each command for 1 ms shifts
        // the exponential by well under 1 %.
        assert!((end / expected - 1.0).abs() < 0.01, "{name} ({n} joints): final error {end} m, expected {expected} m");
        assert!(pose["final_orientation_rad"].as_f64().unwrap() < 1e-5, "{name}: the orientation drifted");
    }
}
