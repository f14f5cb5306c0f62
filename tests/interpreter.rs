//! The interpreter gives the generated code's numbers: every built-in model, loaded from its
//! model file at run time, against its compiled module, in every function and in whole runs.

use nmm::interpret::Interpreted;
use nmm::registry::{Model, Point, Scalar};

fn interpreted(e: &nmm::registry::Entry) -> Interpreted {
    Interpreted::load(std::path::Path::new(e.file)).unwrap_or_else(|err| panic!("{err}"))
}

/// Largest difference relative to max(1, |reference|).
fn diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| if x.to_bits() == y.to_bits() { 0.0 } else { (x - y).abs() / y.abs().max(1.0) })
        .fold(0.0, |m, e| if e.is_nan() { f64::INFINITY } else { m.max(e) })
}

#[test]
fn every_function_of_every_model_matches_the_generated_code() {
    for e in nmm::models::REGISTRY.iter() {
        let m = interpreted(e);
        assert_eq!(
            (m.name(), m.dims(), m.configuration(), m.inputs(), m.task()),
            (e.name, e.dims, e.configuration.to_vec(), e.inputs.to_vec(), e.task.to_vec())
        );
        let mut rng = nmm::check::Rng::new(21);
        for _ in 0..50 {
            let d = e.dims;
            let p = Point { q: rng.vec(d.nq, -3.0, 3.0), u_m: rng.vec(d.nm, -1.0, 1.0), u_p: rng.vec(d.mp, -1.0, 1.0) };
            let (a, b) = (m.eval(&p, Scalar::F64).unwrap(), e.eval(&p, Scalar::F64).unwrap());
            let flat = |o: &nmm::registry::Objects| {
                let mut v = [
                    o.f.clone(),
                    o.jm.concat(),
                    o.jp.concat(),
                    o.gp.concat(),
                    o.jbar.concat(),
                    o.dgp_dphi.concat().concat(),
                    o.a.concat(),
                    o.b.clone(),
                    vec![o.h],
                    o.grad_h.clone(),
                    o.wheel_angles.clone(),
                    o.wheel_speeds.clone(),
                ]
                .concat();
                v.extend(o.fused.iter().flat_map(|(_, _, x)| x.clone()));
                v
            };
            let err = diff(&flat(&a), &flat(&b));
            assert!(err <= 1e-15, "{}: interpreter and generated code differ by {err:e} at {p:?}", e.name);
            let (sa, sb) = (m.sketch(&p.q).unwrap(), e.sketch(&p.q).unwrap());
            assert_eq!(sa, sb, "{}: sketch", e.name);
        }
    }
}

#[test]
fn every_scenario_runs_the_same_through_the_interpreter() {
    let mut files: Vec<_> = std::fs::read_dir("scenarios").unwrap().map(|f| f.unwrap().path()).collect();
    files.sort();
    let mut worst = 0.0f64;
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let mut s = nmm::scenario::parse(&file.display().to_string(), &text).unwrap();
        // Ten seconds of each run: long enough for every law to steer, turn and filter.
        s.duration = s.duration.min(10.0);
        let e = nmm::registry::find(&s.model).unwrap();
        let m = interpreted(e);
        let (a, b) = (nmm::sim::run(&m, &s, Scalar::F64).unwrap(), nmm::sim::run(e, &s, Scalar::F64).unwrap());
        assert_eq!(a.columns, b.columns);
        assert_eq!(a.rows.len(), b.rows.len());
        for (ra, rb) in a.rows.iter().zip(&b.rows) {
            let err = diff(ra, rb);
            assert!(err <= 1e-12, "{}: interpreted and generated logs differ by {err:e} at t = {}", s.name, rb[0]);
            worst = worst.max(err);
        }
    }
    println!("worst difference between interpreted and generated logs: {worst:e}");
}

#[test]
fn f32_needs_the_generated_code() {
    let e = nmm::registry::find("car_2r").unwrap();
    let m = interpreted(e);
    let err = m.eval(&Point { q: vec![0.0; 6], u_m: vec![0.0; 2], u_p: vec![0.0] }, Scalar::F32).unwrap_err();
    assert!(err.contains("f64 only"), "{err}");
}

#[test]
fn models_without_a_scenario_run_the_same_through_the_interpreter() {
    // Law (10) with the paper's gains, regulating the task from q = 0.1 to 0.3 away, 5 s.
    let mut covered = std::collections::HashSet::new();
    for f in std::fs::read_dir("scenarios").unwrap() {
        let f = f.unwrap().path();
        let s = nmm::scenario::parse(&f.display().to_string(), &std::fs::read_to_string(&f).unwrap()).unwrap();
        covered.insert(s.model);
    }
    let mut ran = 0;
    for e in nmm::models::REGISTRY.iter().filter(|e| !covered.contains(e.name)) {
        let d = e.dims;
        let q0 = vec![0.1; d.nq];
        let t0 = nmm::check::task(e, &q0).unwrap();
        let point: Vec<f64> = t0.iter().map(|x| x + 0.3).collect();
        let text = serde_json::json!({
            "name": format!("{}_regulate", e.name), "model": e.name,
            "law": { "kind": "dynamic", "kp": 1.0, "kd": 2.0, "dm": 1.0, "dp": 1.0 },
            "filter": { "kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2 },
            "trajectory": { "kind": "fixed", "point": point }, "initial": q0, "duration": 5.0, "step": 0.001
        })
        .to_string();
        let s = nmm::scenario::parse("generated.json", &text).unwrap();
        let m = interpreted(e);
        let (a, b) = (nmm::sim::run(&m, &s, Scalar::F64).unwrap(), nmm::sim::run(e, &s, Scalar::F64).unwrap());
        for (ra, rb) in a.rows.iter().zip(&b.rows) {
            let err = diff(ra, rb);
            assert!(err <= 1e-12, "{}: interpreted and generated logs differ by {err:e} at t = {}", e.name, rb[0]);
        }
        assert_eq!(a.rows.len(), 5001);
        ran += 1;
    }
    assert!(ran >= 1, "car_2r_custom has no scenario, yet {ran} models ran");
}

#[test]
fn one_function_alone_equals_it_among_every_object() {
    use nmm::registry::Function;
    for e in nmm::models::REGISTRY.iter() {
        let m = interpreted(e);
        let mut rng = nmm::check::Rng::new(5);
        let d = e.dims;
        for _ in 0..5 {
            let p = Point { q: rng.vec(d.nq, -3.0, 3.0), u_m: rng.vec(d.nm, -1.0, 1.0), u_p: rng.vec(d.mp, -1.0, 1.0) };
            let o = e.eval(&p, Scalar::F64).unwrap();
            for f in Function::ALL {
                let all = match f {
                    Function::F => o.f.clone(),
                    Function::Jm => o.jm.concat(),
                    Function::Jp => o.jp.concat(),
                    Function::Gp => o.gp.concat(),
                    Function::Jbar => o.jbar.concat(),
                    Function::DgpDphi => o.dgp_dphi.concat().concat(),
                    Function::A => o.a.concat(),
                    Function::B => o.b.clone(),
                    Function::H => vec![o.h],
                    Function::GradH => o.grad_h.clone(),
                    Function::HBounded => vec![o.h_bounded],
                    Function::GradHBounded => o.grad_h_bounded.clone(),
                    Function::WheelAngles => o.wheel_angles.clone(),
                    Function::WheelSpeeds => o.wheel_speeds.clone(),
                };
                let (mut a, mut b) = (Vec::new(), Vec::new());
                e.evaluate(f, &p.q, &p.u_m, &p.u_p, &mut a).unwrap();
                m.evaluate(f, &p.q, &p.u_m, &p.u_p, &mut b).unwrap();
                assert_eq!(a, all, "{} {}: generated", e.name, f.name());
                assert!(diff(&b, &all) <= 1e-15, "{} {}: interpreted", e.name, f.name());
                assert_eq!(f.shape(d, a.len()).iter().product::<usize>(), a.len(), "{} {}", e.name, f.name());
            }
        }
        // Three points at once, u_m shared and u_p per point, equal the points one by one.
        let q: Vec<f64> = rng.vec(3 * d.nq, -3.0, 3.0);
        let (u_m, u_p) = (rng.vec(d.nm, -1.0, 1.0), rng.vec(3 * d.mp, -1.0, 1.0));
        for f in Function::ALL {
            let (mut batch, mut interpreted, mut one) = (Vec::new(), Vec::new(), Vec::new());
            e.evaluate_batch(f, 3, &q, &u_m, &u_p, &mut batch).unwrap();
            m.evaluate_batch(f, 3, &q, &u_m, &u_p, &mut interpreted).unwrap();
            let mut looped = Vec::new();
            for i in 0..3 {
                let up = &u_p[i * d.mp..(i + 1) * d.mp];
                e.evaluate(f, &q[i * d.nq..(i + 1) * d.nq], &u_m, up, &mut one).unwrap();
                looped.extend_from_slice(&one);
            }
            assert_eq!(batch, looped, "{} {}: batch", e.name, f.name());
            assert!(diff(&interpreted, &looped) <= 1e-15, "{} {}: interpreted batch", e.name, f.name());
        }
        let err = e.evaluate_batch(Function::B, 2, &vec![0.0; 2 * d.nq], &vec![0.0; d.nm], &[0.0; 7], &mut Vec::new());
        assert_eq!(err.unwrap_err(), format!("`u_p` needs {0} or 2 × {0} numbers, got 7", d.mp));
        let err = e.evaluate(Function::B, &vec![0.0; d.nq], &[1.0], &vec![0.0; d.mp], &mut Vec::new()).unwrap_err();
        assert_eq!(err, format!("`u_m` needs {} numbers, got 1", d.nm));
    }
}
