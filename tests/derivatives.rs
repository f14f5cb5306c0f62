//! Every generated function of every model nmm's lib compiles against central finite
//! differences, at many random configurations: the tests file the builder writes (one test per
//! model and check, `nmm::derivative_tests!`), the same entry a user's crate includes, here in
//! its registry form: each model's entry is `nmm::models::REGISTRY`'s, the code the lib
//! compiled. The lib compiles the files of `models/` that `partition.rs` lists for no other
//! crate, so a new model file is covered with no change here; the built-in ones are checked by
//! the same tests file in `paper/tests/`, `catalog/tests/` and `robots/tests/`.

include!(concat!(env!("OUT_DIR"), "/nmm_tests.rs"));

#[test]
fn car_like_bases_sketch_both_wheels() {
    // The rolling check is only as good as the wheels it sees.
    for name in ["car_2r", "car_2r_rear"] {
        let e = nmm::registry::find(name).unwrap();
        let s = (e.sketch)(&[0.0, 0.0, 1.0, 2.0, 0.5, 0.3]).unwrap();
        assert_eq!(s.wheels.len(), 2, "{name}");
        let [fx, fy, fpsi] = s.wheels[1];
        assert!((fx - (1.0 + 0.7 * 0.5f64.cos())).abs() < 1e-15 && (fy - (2.0 + 0.7 * 0.5f64.sin())).abs() < 1e-15);
        assert!((fpsi - 0.8).abs() < 1e-15);
    }
}

#[test]
fn a_wrong_derivative_fails_its_check_with_a_located_message() {
    // The oracle must be able to fail: a model whose J̄ is off by a tenth in one entry.
    struct Wrong(&'static nmm::registry::Entry);
    impl nmm::registry::Model for Wrong {
        fn name(&self) -> &str {
            "wrong"
        }
        fn file(&self) -> &str {
            "wrong.json"
        }
        fn dims(&self) -> nmm::registry::Dims {
            self.0.dims
        }
        fn configuration(&self) -> Vec<&str> {
            self.0.configuration.to_vec()
        }
        fn inputs(&self) -> Vec<&str> {
            self.0.inputs.to_vec()
        }
        fn task(&self) -> Vec<&str> {
            self.0.task.to_vec()
        }
        fn params(&self) -> Vec<(&str, f64)> {
            (self.0.params)()
        }
        fn generated(&self) -> Option<&str> {
            None
        }
        fn eval(&self, p: &nmm::registry::Point, s: nmm::registry::Scalar) -> Result<nmm::registry::Objects, String> {
            let mut o = nmm::registry::Model::eval(self.0, p, s)?;
            o.jbar[1][2] += 0.1;
            Ok(o)
        }
        fn sketch(&self, q: &[f64]) -> Result<nmm::registry::Sketch, String> {
            (self.0.sketch)(q)
        }
        fn simulate(
            &self,
            _: &nmm::scenario::Scenario,
            _: nmm::registry::Scalar,
            _: &mut dyn nmm::sim::Sink,
        ) -> Result<(), String> {
            Err("not simulated".into())
        }
    }
    let wrong = Wrong(nmm::registry::find("car_2r").unwrap());
    let config = nmm::check::Config { points: 5, ..Default::default() };
    let err = nmm::check::run(&wrong, nmm::check::Check::Jbar, &config).unwrap_err();
    assert!(err.starts_with("wrong (wrong.json): J̄ entry 1 disagrees"), "{err}");
    assert!(err.contains("at q = [") && err.contains("got ") && err.contains("want "), "{err}");
}

#[test]
#[should_panic(expected = "models/car_2r.json: the registry has no entry for the model `car_2r_renamed`")]
fn a_model_missing_from_the_registry_fails_its_tests() {
    // The tests file looks each model up by name and file; one the registry lacks must fail.
    nmm::check::registry_entry(&nmm::models::REGISTRY, "car_2r_renamed", "models/car_2r.json");
}
