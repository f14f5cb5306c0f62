//! A law stepped by hand (`Model::stepper`, what Python's `nmm.Law` wraps) gives the
//! simulator's commands: fed the logged configurations, every step's inputs equal the log's,
//! for generated and interpreted models, every law, with and without limits.

use nmm::registry::{Model, Scalar};
use nmm::runtime::nalgebra::SVector;
use nmm::runtime::{Line, Trajectory};
use nmm::scenario::{ControlSpec, TrajectorySpec};

fn replay(model: &dyn Model, file: &str) -> usize {
    let text = std::fs::read_to_string(file).unwrap();
    let mut s = nmm::scenario::parse(file, &text).unwrap();
    s.duration = s.duration.min(5.0);
    let TrajectorySpec::Line { start, end, accel_time, coast_time } = &s.trajectory else {
        panic!("{file}: not a line")
    };
    let line = Line::<f64, nmm::runtime::nalgebra::U2> {
        start: SVector::from_column_slice(start),
        end: SVector::from_column_slice(end),
        accel_time: *accel_time,
        coast_time: *coast_time,
    };
    let log = nmm::sim::run(model, &s, Scalar::F64).unwrap();
    let d = model.dims();
    let spec = ControlSpec { law: s.law.clone(), filter: s.filter, limits: s.limits.clone() };
    let mut law = model.stepper(&spec).unwrap();
    for row in &log.rows {
        let desired = line.at(row[0]);
        let q = &row[1..1 + d.nq];
        let step = law.step(q, desired.t.as_slice(), desired.t_dot.as_slice(), desired.t_ddot.as_slice(), s.step);
        assert_eq!(step.u, row[1 + d.nq..1 + d.nq + d.nu()], "{file} at t = {}", row[0]);
        assert!(!step.failed);
    }
    log.rows.len()
}

#[test]
fn stepping_by_hand_gives_the_simulators_commands() {
    for file in [
        "scenarios/paper_law5.json",
        "scenarios/paper_law8_line_search.json",
        "scenarios/paper_law10.json",
        "scenarios/car_2r_rear_law8_limits.json",
    ] {
        let name = nmm::scenario::parse(file, &std::fs::read_to_string(file).unwrap()).unwrap().model;
        let e = nmm::registry::find(&name).unwrap();
        assert_eq!(replay(e, file), 5001);
        let m = nmm::interpret::Interpreted::load(e.file.as_ref()).unwrap();
        assert_eq!(replay(&m, file), 5001);
    }
}

#[test]
fn a_bad_hand_step_is_refused_in_one_line() {
    let d = nmm::registry::find("car_2r").unwrap().dims;
    let z = [0.0; 2];
    assert_eq!(nmm::sim::check_step(d, &[0.0; 5], [&z, &z, &z], 1e-3).unwrap_err(), "`q` needs 6 numbers, got 5");
    assert_eq!(
        nmm::sim::check_step(d, &[0.0; 6], [&z, &z[..1], &z], 1e-3).unwrap_err(),
        "`t_dot` needs 2 numbers, got 1"
    );
    assert!(nmm::sim::check_step(d, &[0.0; 6], [&z, &z, &z], 0.0).unwrap_err().contains("positive"));
}

#[test]
fn a_non_finite_configuration_stops_the_robot() {
    let e = nmm::registry::find("car_2r").unwrap();
    let text = r#"{"law": {"kind": "dynamic", "kp": 1, "kd": 2, "dm": 1, "dp": 1}, "filter": {"kind": "damped", "lambda": 0.01}}"#;
    let info = nmm::scenario::ModelInfo {
        dims: e.dims,
        configuration: e.configuration.iter().map(|s| s.to_string()).collect(),
        inputs: e.inputs.iter().map(|s| s.to_string()).collect(),
        rotation: None,
    };
    let spec = nmm::scenario::parse_control("law", text, &info).unwrap();
    let mut law = e.stepper(&spec).unwrap();
    let step = law.step(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0], &[1.0, 1.0], &[0.0; 2], &[0.0; 2], 1e-3);
    assert!(step.failed && step.u.iter().all(|&u| u == 0.0) && step.sigma_min.is_nan());
    let err = nmm::scenario::parse_control("law", r#"{"law": {"kind": "dynamic", "kp": 1}}"#, &info).unwrap_err();
    assert!(err.to_string().starts_with("law: "), "{err}");
}
