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
    for e in nmm::models::REGISTRY {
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
