//! Actuator limits: every shipped scenario that uses them keeps every simulated input within
//! its bound and every joint and steering angle within its range at every step; law (8) with
//! the bounded measure and limits tracks on the bases where plain H drives the steering into a
//! pole; the paper's four runs with loose limits give the unlimited table; H̃ stays finite at
//! the pole where H does not.

use nmm::registry::{find, Model, Point, Scalar};
use nmm::scenario::{parse, LimitMode, LimitOverride, Scenario};
use nmm::summary::summarize;

fn scenario(file: &str) -> Scenario {
    parse(file, &std::fs::read_to_string(file).unwrap()).unwrap_or_else(|e| panic!("{e}"))
}

/// One variable's (or wheel's) limits in a model file: name, range, speed bound, rolling rate.
type FileLimit = (String, Option<(f64, f64)>, Option<f64>, Option<f64>);

/// The limits block of a model file, read independently of the generator.
fn file_limits(model_file: &str) -> Vec<FileLimit> {
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(model_file).unwrap()).unwrap();
    let Some(limits) = doc.get("limits").and_then(|l| l.as_object()) else { return Vec::new() };
    limits
        .iter()
        .map(|(name, l)| {
            let range = l.get("position").map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()));
            let rate = l.get("rate").and_then(|v| v.as_f64());
            (name.clone(), range, l.get("velocity").and_then(|v| v.as_f64()), rate)
        })
        .collect()
}

#[test]
fn no_shipped_scenario_with_limits_exceeds_a_bound_or_leaves_a_range() {
    let mut files: Vec<_> = std::fs::read_dir("scenarios").unwrap().map(|f| f.unwrap().path()).collect();
    files.sort();
    let mut checked = 0;
    for file in files {
        let s = scenario(file.to_str().unwrap());
        if s.limits.mode == LimitMode::None {
            continue;
        }
        let e = find(&s.model).unwrap();
        let log = nmm::sim::run(e, &s, Scalar::F64).unwrap();
        let col = |n: &str| log.columns.iter().position(|c| c == n);
        let d = e.dims;
        let wheels = e.wheel_info().wheels;
        for (name, range, speed, rate) in file_limits(e.file) {
            if wheels.contains(&name) {
                // A physical wheel's limits, on its own logged commands.
                let bounds =
                    [("angle", range), ("steering_rate", speed.map(|v| (-v, v))), ("rate", rate.map(|r| (-r, r)))];
                for (what, bound) in bounds {
                    let Some((lo, hi)) = bound else { continue };
                    let c = col(&format!("{name}_{what}")).unwrap_or_else(|| panic!("{}: no {name}_{what}", s.name));
                    for row in &log.rows {
                        let x = row[c];
                        assert!(
                            x >= lo - 1e-9 && x <= hi + 1e-9,
                            "{}: {name}_{what} = {x} outside [{lo}, {hi}] at t = {}",
                            s.name,
                            row[0]
                        );
                    }
                }
                continue;
            }
            // A speed bound applies to the variable's input: its own column for a driving input,
            // `<joint>_dot`-style inputs for joints and steering angles (the same index in u).
            let q_index = e.configuration.iter().position(|c| *c == name);
            let u_name = match q_index {
                Some(i) if i < d.nm => e.inputs[i].to_string(),
                Some(i) => e.inputs[d.nm + d.mp + (i - d.nm - d.np)].to_string(),
                None => name.clone(),
            };
            for row in &log.rows {
                if let Some(v) = speed {
                    let u = row[col(&u_name).unwrap()];
                    assert!(
                        u.abs() <= v * (1.0 + 1e-12),
                        "{}: |{u_name}| = {} > {v} at t = {}",
                        s.name,
                        u.abs(),
                        row[0]
                    );
                }
                if let (Some((lo, hi)), Some(i)) = (range, q_index) {
                    let q = row[col(e.configuration[i]).unwrap()];
                    assert!(
                        q >= lo - 1e-9 && q <= hi + 1e-9,
                        "{}: {name} = {q} outside [{lo}, {hi}] at t = {}",
                        s.name,
                        row[0]
                    );
                }
            }
        }
        checked += 1;
    }
    assert!(checked >= 7, "only {checked} scenarios with limits");
}

#[test]
fn law8_with_the_bounded_measure_and_limits_tracks_where_h_drives_into_a_pole() {
    for name in ["car_2r_rear", "cycab_3r", "justin_7dof"] {
        let plain = scenario(&format!("scenarios/{name}_law8.json"));
        let bounded = scenario(&format!("scenarios/{name}_law8_bounded.json"));
        let e = find(name).unwrap();
        let run = |s: &Scenario| summarize(&nmm::sim::run(e, s, Scalar::F64).unwrap(), e.inputs, e.dims.nm, e.dims.mp);
        let (p, b) = (run(&plain), run(&bounded));
        assert!(
            p.max_steering_rate > 100.0,
            "{name}: plain H no longer drives into the pole ({})",
            p.max_steering_rate
        );
        assert!(b.tracking_lost.is_none() && b.final_error < 1e-3, "{name}: bounded measure lost tracking: {b:?}");
        assert!(b.max_steering_rate <= 2.0, "{name}: steering rate {}", b.max_steering_rate);
        assert_eq!(b.failed_steps, 0);
    }
}

#[test]
fn the_paper_runs_with_loose_limits_give_the_unlimited_table() {
    for file in ["paper_law5", "paper_law8", "paper_law8_alpha025", "paper_law10"] {
        let s = scenario(&format!("scenarios/{file}.json"));
        let e = find(&s.model).unwrap();
        let mut loose = s.clone();
        loose.limits.mode = LimitMode::Law;
        for name in ["theta1", "theta2", "phi", "v"] {
            let position = (name != "v").then_some((-100.0, 100.0));
            let acceleration = (name != "phi").then_some(1e4);
            loose.limits.overrides.push(LimitOverride {
                name: name.into(),
                position,
                velocity: Some(100.0),
                acceleration,
            });
        }
        let run = |s: &Scenario| summarize(&nmm::sim::run(e, s, Scalar::F64).unwrap(), e.inputs, e.dims.nm, e.dims.mp);
        let (a, b) = (run(&s), run(&loose));
        let printed = |x: &nmm::summary::Summary| {
            format!(
                "{:.4} {:.4} {:.2e} {:.2} {:?} {:?}",
                x.rms_error,
                x.final_error,
                x.min_h,
                x.min_h_time,
                x.tracking_lost.map(|t| format!("{t:.2}")),
                x.first_filtered.map(|t| format!("{t:.2}"))
            )
        };
        assert_eq!(printed(&a), printed(&b), "{file}");
        assert_eq!(b.min_scale, 1.0, "{file}: loose limits never scale the task");
    }
}

#[test]
fn the_bounded_measure_is_finite_at_the_pole_of_a_rear_drive_car() {
    let e = find("car_2r_rear").unwrap();
    for phi in [1.5, 1.57, std::f64::consts::FRAC_PI_2 - 1e-7] {
        let o = e
            .eval(&Point { q: vec![0.3, 0.8, 0.0, 0.0, 0.2, phi], u_m: vec![0.0; 2], u_p: vec![0.0] }, Scalar::F64)
            .unwrap();
        assert!(o.h_bounded.is_finite() && o.h_bounded < 2.0, "H̃ = {} at φ = {phi}", o.h_bounded);
        assert!(o.grad_h_bounded.iter().all(|g| g.is_finite() && g.abs() < 10.0), "∇H̃ = {:?}", o.grad_h_bounded);
        if phi > 1.57 {
            assert!(o.h > 1e3, "H = {} should blow up at the pole", o.h);
        }
    }
}

#[test]
fn in_f32_the_limited_runs_reach_the_same_conclusions() {
    for name in ["car_2r_rear", "cycab_3r", "justin_7dof"] {
        let s = scenario(&format!("scenarios/{name}_law8_bounded.json"));
        let e = find(name).unwrap();
        let b = summarize(&nmm::sim::run(e, &s, Scalar::F32).unwrap(), e.inputs, e.dims.nm, e.dims.mp);
        assert!(b.tracking_lost.is_none() && b.final_error < 1e-3 && b.failed_steps == 0, "{name} in f32: {b:?}");
        assert!(b.max_steering_rate <= 2.0 * (1.0 + 1e-6), "{name} in f32: steering rate {}", b.max_steering_rate);
    }
}
