//! Bases from their wheel lists (base kind `wheels`) against the paper's kinds, which are
//! derived by hand (docs/bases.md): the same G_p, wheel angles, rim speeds and steering rates at
//! random configurations, and the presets' closed forms (Ackermann's cot β, mecanum's signs).

use nmm::interpret::Interpreted;
use nmm::registry::{Model, Point, Scalar, WheelInputs};
use serde_json::{json, Value};

mod common;

/// `model` with its base replaced by `base`, through the interpreter.
fn with_base(model: &str, base: Value) -> Interpreted {
    let path = format!("models/{model}.json");
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    doc["base"] = base;
    Interpreted::from_text(&format!("{path} (as a wheel list)"), &doc.to_string()).unwrap_or_else(|e| panic!("{e}"))
}

fn builtin(name: &str) -> &'static nmm::registry::Entry {
    nmm::registry::find(name).unwrap_or_else(|| panic!("no built-in model {name}"))
}

/// Largest absolute difference.
fn diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "{a:?} against {b:?}");
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, |m, e| if e.is_nan() { f64::INFINITY } else { m.max(e) })
}

/// G_p, the wheels' angles, speeds and steering rates of `a` and `b` within 1e-12 at 300
/// random regular points (the wheels compared where both name them alike).
fn same_base(a: &dyn Model, b: &dyn Model, wheels: bool) -> f64 {
    assert_eq!(a.configuration(), b.configuration());
    assert_eq!(a.inputs(), b.inputs());
    let mut rng = common::Rng::new(42);
    let mut worst: f64 = 0.0;
    for _ in 0..300 {
        let p = common::random_point(b, &mut rng);
        let d = b.dims();
        let (oa, ob) = (a.eval(&p, Scalar::F64).unwrap(), b.eval(&p, Scalar::F64).unwrap());
        worst = worst.max(diff(&oa.gp.concat(), &ob.gp.concat()));
        if wheels {
            let w = WheelInputs { u_phi: rng.vec(d.nphi, -1.0, 1.0), u_p_dot: rng.vec(d.mp, -1.0, 1.0), psi: vec![] };
            let (ca, cb) = (a.wheel_commands(&p.q, &p.u_p, &w).unwrap(), b.wheel_commands(&p.q, &p.u_p, &w).unwrap());
            worst = worst.max(diff(&ca.angles, &cb.angles));
            worst = worst.max(diff(&ca.speeds, &cb.speeds));
            worst = worst.max(diff(&ca.steering_rates, &cb.steering_rates));
        }
    }
    worst
}

#[test]
fn car_like_front_drive_is_its_wheel_list() {
    let list = with_base(
        "car_2r",
        json!({ "kind": "wheels", "wheels": [
            { "name": "rear", "type": "fixed", "x": 0, "y": 0 },
            { "name": "front", "type": "steerable", "steering": "independent", "x": "l", "y": 0, "driven": true }
        ]}),
    );
    let e = same_base(&list, builtin("car_2r"), true);
    assert!(e <= 1e-12, "{e:e}");
}

#[test]
fn car_like_rear_drive_is_its_wheel_list() {
    let list = with_base(
        "car_2r_rear",
        json!({ "kind": "wheels", "wheels": [
            { "name": "rear", "type": "fixed", "x": 0, "y": 0, "driven": true },
            { "name": "front", "type": "steerable", "steering": "independent", "x": "l", "y": 0 }
        ]}),
    );
    let e = same_base(&list, builtin("car_2r_rear"), true);
    assert!(e <= 1e-12, "{e:e}");
}

#[test]
fn cycab_like_is_its_wheel_list() {
    let list = with_base(
        "cycab_3r",
        json!({ "kind": "wheels", "steering": ["phi_f", "phi_r"], "steering_inputs": ["omega_f", "omega_r"], "wheels": [
            { "name": "front", "type": "steerable", "steering": "independent", "x": "a", "y": 0, "driven": true },
            { "name": "rear", "type": "steerable", "steering": "independent", "x": "-b", "y": 0 }
        ]}),
    );
    let e = same_base(&list, builtin("cycab_3r"), true);
    assert!(e <= 1e-12, "{e:e}");
}

#[test]
fn justin_like_with_one_steered_wheel_is_its_wheel_list() {
    let follower = |n: &str, x: &str, y: &str| json!({ "name": n, "type": "steerable", "steering": "follows_motion", "x": x, "y": y, "driven": true });
    let list = with_base(
        "justin_steer1_2r",
        json!({ "kind": "wheels", "wheels": [
            { "name": "wheel_1", "type": "steerable", "steering": "independent", "x": "wx", "y": 0, "driven": true },
            follower("wheel_2", "-wx", "wy"),
            follower("wheel_3", "-wx", "-wy")
        ]}),
    );
    let e = same_base(&list, builtin("justin_steer1_2r"), true);
    assert!(e <= 1e-12, "{e:e}");
}

#[test]
fn justin_like_with_two_steered_wheels_is_its_wheel_list() {
    let wheel = |n: &str, how: &str, x: &str, y: &str| json!({ "name": n, "type": "steerable", "steering": how, "x": x, "y": y, "driven": n == "wheel_1" });
    let list = with_base(
        "justin_7dof",
        json!({ "kind": "wheels", "wheels": [
            wheel("wheel_1", "independent", "wx", "wy"),
            wheel("wheel_2", "independent", "-wx", "-wy"),
            wheel("wheel_3", "coordinated", "wx", "-wy"),
            wheel("wheel_4", "coordinated", "-wx", "wy")
        ]}),
    );
    let e = same_base(&list, builtin("justin_7dof"), true);
    assert!(e <= 1e-12, "{e:e}");
}

#[test]
fn differential_drive_is_its_preset() {
    let list = with_base("diffdrive_2r", json!({ "kind": "wheels", "preset": "differential", "track": "track" }));
    let e = same_base(&list, builtin("diffdrive_2r"), true);
    assert!(e <= 1e-12, "{e:e}");
}

#[test]
fn ackermann_is_a_car_for_every_track() {
    for (drive, model) in [("front", "car_2r"), ("rear", "car_2r_rear")] {
        for track in [0.0001, 0.3, 0.5, 1.2] {
            let list = with_base(
                model,
                json!({ "kind": "wheels", "preset": "ackermann", "wheelbase": "l", "track": track, "drive": drive }),
            );
            let e = same_base(&list, builtin(model), false);
            assert!(e <= 1e-12, "{model}, track {track}: {e:e}");
        }
    }
}

#[test]
fn dual_ackermann_is_a_cycab_for_every_track() {
    for track in [0.0001, 0.4, 1.0] {
        let list = with_base(
            "cycab_3r",
            json!({ "kind": "wheels", "preset": "dual_ackermann", "front_axle": "a", "rear_axle": "b", "track": track, "drive": "front" }),
        );
        let e = same_base(&list, builtin("cycab_3r"), false);
        assert!(e <= 1e-12, "track {track}: {e:e}");
    }
}

#[test]
fn ackermann_front_wheels_meet_at_the_rear_axle() {
    // cot β_FR − cot β_FL = w / L and cot β = cot φ ∓ w / (2L).
    let m = builtin("ackermann_ur5");
    let (l, w) = (0.6, 0.5);
    let info = m.wheel_info();
    let at = |n: &str| info.wheels.iter().position(|x| x == n).unwrap();
    for phi in [-0.55, -0.3, -0.01, 0.02, 0.2, 0.59] {
        let mut q = vec![0.0; m.dims().nq];
        *q.last_mut().unwrap() = phi;
        let c = m.wheel_commands(&q, &[1.0], &WheelInputs { u_phi: vec![0.0], ..Default::default() }).unwrap();
        let cot = |b: f64| 1.0 / b.tan();
        let (fl, fr) = (c.angles[at("front_left")], c.angles[at("front_right")]);
        assert!((cot(fl) - (cot(phi) - w / (2.0 * l))).abs() < 1e-9, "{phi}");
        assert!((cot(fr) - (cot(phi) + w / (2.0 * l))).abs() < 1e-9, "{phi}");
        // The rear wheels roll at v ∓ ω w/2, ω = tan φ / L: the inner one slower.
        let omega = phi.tan() / l;
        assert!((c.speeds[at("rear_left")] - (1.0 - omega * w / 2.0)).abs() < 1e-12);
        assert!((c.speeds[at("rear_right")] - (1.0 + omega * w / 2.0)).abs() < 1e-12);
        let rates = c.rates.unwrap();
        assert!((rates[at("rear_left")] - c.speeds[at("rear_left")] / 0.1).abs() < 1e-12);
    }
}

#[test]
fn mecanum_x_strafes_left_with_the_front_left_wheel_backwards() {
    let m = builtin("mecanum_2r");
    let info = m.wheel_info();
    assert_eq!(info.wheels, ["front_left", "front_right", "rear_left", "rear_right"]);
    let (a, b) = (0.25, 0.2);
    let q = vec![0.0; m.dims().nq];
    for u in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.3, -0.7, 0.2]] {
        let c = m.wheel_commands(&q, &u, &WheelInputs::default()).unwrap();
        let [vx, vy, w] = u;
        // Lynch and Park, Modern Robotics §13.2, r φ̇ for the X pattern.
        let want = [vx - vy - (a + b) * w, vx + vy + (a + b) * w, vx + vy - (a + b) * w, vx - vy + (a + b) * w];
        assert!(diff(&c.speeds, &want) < 1e-12, "{u:?}: {:?} against {want:?}", c.speeds);
    }
}

#[test]
fn a_castor_trails_its_axis_and_swivels_towards_the_motion() {
    let m = builtin("diffdrive_castors_2r");
    let d = m.dims();
    let q = vec![0.0; d.nq];
    // Driving forward with the castors across the motion (ψ = π/2): they turn back towards it.
    let c = m.wheel_commands(&q, &[1.0, 0.0], &WheelInputs { psi: vec![1.5, 1.5], ..Default::default() }).unwrap();
    assert!(c.castor_rates.iter().all(|r| *r < 0.0), "{:?}", c.castor_rates);
    // Aligned with the motion (ψ = 0): no swivel, the rim speed is the speed.
    let c = m.wheel_commands(&q, &[1.0, 0.0], &WheelInputs { psi: vec![0.0, 0.0], ..Default::default() }).unwrap();
    assert!(diff(&c.castor_rates, &[0.0, 0.0]) < 1e-15 && diff(&c.castor_speeds, &[1.0, 1.0]) < 1e-15);
    // Turning on the spot: ψ̇ = n·v_A / d − ω with v_A = ω J A.
    let c = m.wheel_commands(&q, &[0.0, 1.0], &WheelInputs { psi: vec![0.0, 0.0], ..Default::default() }).unwrap();
    let want = [0.25 / 0.03 - 1.0, 0.25 / 0.03 - 1.0];
    assert!(diff(&c.castor_rates, &want) < 1e-12, "{:?}", c.castor_rates);
}

#[test]
fn the_wheel_commands_of_the_interpreter_are_the_generated_ones() {
    for name in ["ackermann_ur5", "swerve_2r", "diffdrive_castors_2r", "mecanum_2r", "justin_steer1_2r"] {
        let e = builtin(name);
        let m = Interpreted::load(std::path::Path::new(e.file)).unwrap();
        let d = e.dims;
        let mut rng = common::Rng::new(7);
        for _ in 0..50 {
            let p = Point { q: rng.vec(d.nq, -3.0, 3.0), u_m: vec![0.0; d.nm], u_p: rng.vec(d.mp, -1.0, 1.0) };
            let w = WheelInputs {
                u_phi: rng.vec(d.nphi, -1.0, 1.0),
                u_p_dot: rng.vec(d.mp, -1.0, 1.0),
                psi: rng.vec(e.wheel_info().castors.len(), -3.0, 3.0),
            };
            let (a, b) = (m.wheel_commands(&p.q, &p.u_p, &w).unwrap(), e.wheel_commands(&p.q, &p.u_p, &w).unwrap());
            assert_eq!(a, b, "{name}");
        }
        assert_eq!(m.wheel_info(), e.wheel_info(), "{name}");
    }
}

/// A model whose wheel commands are off in one place: the wheel checks must fail, naming it.
struct Mutated {
    inner: &'static nmm::registry::Entry,
    mutate: fn(&mut nmm::registry::WheelOutputs),
}

impl Model for Mutated {
    fn name(&self) -> &str {
        "mutated"
    }
    fn file(&self) -> &str {
        "mutated.json"
    }
    fn dims(&self) -> nmm::registry::Dims {
        self.inner.dims
    }
    fn configuration(&self) -> Vec<&str> {
        self.inner.configuration.to_vec()
    }
    fn inputs(&self) -> Vec<&str> {
        self.inner.inputs.to_vec()
    }
    fn task(&self) -> Vec<&str> {
        self.inner.task.to_vec()
    }
    fn params(&self) -> Vec<(&str, f64)> {
        (self.inner.params)()
    }
    fn generated(&self) -> Option<&str> {
        None
    }
    fn eval(&self, p: &Point, s: Scalar) -> Result<nmm::registry::Objects, String> {
        Model::eval(self.inner, p, s)
    }
    fn sketch(&self, q: &[f64]) -> Result<nmm::registry::Sketch, String> {
        (self.inner.sketch)(q)
    }
    fn wheel_info(&self) -> nmm::registry::WheelInfo {
        self.inner.wheel_info()
    }
    fn wheel_commands(&self, q: &[f64], u_p: &[f64], w: &WheelInputs) -> Result<nmm::registry::WheelOutputs, String> {
        let mut c = self.inner.wheel_commands(q, u_p, w)?;
        (self.mutate)(&mut c);
        Ok(c)
    }
    fn simulate(&self, _: &nmm::scenario::Scenario, _: Scalar, _: &mut dyn nmm::sim::Sink) -> Result<(), String> {
        Err("not simulated".into())
    }
}

fn wheels_check(model: &str, mutate: fn(&mut nmm::registry::WheelOutputs)) -> String {
    let m = Mutated { inner: builtin(model), mutate };
    let config = nmm::check::Config { points: 5, ..Default::default() };
    nmm::check::run(&m, nmm::check::Check::Wheels, &config).map(|_| String::new()).unwrap_or_else(|e| e)
}

#[test]
fn the_wheel_checks_catch_a_wrong_steering_rate_a_slipping_wheel_and_a_slipping_castor() {
    // Unchanged, they pass.
    assert_eq!(wheels_check("ackermann_ur5", |_| {}), "");
    assert_eq!(wheels_check("diffdrive_castors_2r", |_| {}), "");
    let e = wheels_check("ackermann_ur5", |c| c.steering_rates[2] *= 1.1);
    assert!(e.starts_with("mutated: wheel `front_left`: steering rate"), "{e}");
    let e = wheels_check("ackermann_ur5", |c| c.angles[3] += 0.01);
    assert!(e.starts_with("mutated: wheel `front_right` slips: Campion's"), "{e}");
    let e = wheels_check("ackermann_ur5", |c| c.speeds[0] = -c.speeds[0]);
    assert!(e.starts_with("mutated: wheel `rear_left` slips"), "{e}");
    let e = wheels_check("diffdrive_castors_2r", |c| c.castor_rates[1] = -c.castor_rates[1]);
    assert!(e.starts_with("mutated: castor `castor_right` slips"), "{e}");
    let e = wheels_check("diffdrive_castors_2r", |c| c.castor_speeds[0] *= 0.9);
    assert!(e.starts_with("mutated: castor `castor_left` slips"), "{e}");
}

#[test]
fn a_run_logs_every_wheel_and_integrates_the_castors() {
    let m = builtin("diffdrive_castors_2r");
    let file = "scenarios/diffdrive_castors_2r_law10.json";
    let s = nmm::scenario::parse(file, &std::fs::read_to_string(file).unwrap()).unwrap();
    let mut log = nmm::sim::Log::default();
    m.simulate(&s, Scalar::F64, &mut log).unwrap();
    for c in [
        "left_angle",
        "left_steering_rate",
        "left_speed",
        "left_rate",
        "right_rate",
        "psi_castor_left",
        "castor_left_swivel_rate",
        "castor_right_speed",
    ] {
        assert!(log.columns.iter().any(|x| x == c), "{c} missing from {:?}", log.columns);
    }
    let col = |n: &str| log.columns.iter().position(|x| x == n).unwrap();
    let (t, psi, rate, v) = (col("t"), col("psi_castor_left"), col("castor_left_swivel_rate"), col("v"));
    // ψ integrates its logged rate, from 0.
    let mut want = 0.0;
    for pair in log.rows.windows(2) {
        want += (pair[1][t] - pair[0][t]) * pair[0][rate];
        assert!((pair[1][psi] - want).abs() < 1e-12);
    }
    // Driven forward for long, a castor trails: it ends up nearly aligned with its motion.
    let last = log.rows.last().unwrap();
    assert!(last[v].abs() < 1e-3 || last[psi].cos().abs() > 0.5, "{last:?}");
    // The rim speed of the left wheel is the rotation rate times its radius.
    let (speed, r) = (col("left_speed"), col("left_rate"));
    assert!(log.rows.iter().all(|row| (row[speed] - 0.1 * row[r]).abs() < 1e-12));
}

/// The largest |entry| of a column of a run of `scenario` through the interpreter.
fn run_max(scenario: &str, columns: &[&str]) -> Vec<f64> {
    let s = nmm::load::scenario_file(std::path::Path::new(scenario)).unwrap_or_else(|e| panic!("{e}"));
    let mut log = nmm::sim::Log::default();
    s.model.get().simulate(&s.scenario, Scalar::F64, &mut log).unwrap();
    columns
        .iter()
        .map(|c| {
            let i = log.columns.iter().position(|x| x == c).unwrap_or_else(|| panic!("no column {c}"));
            log.rows.iter().map(|r| r[i].abs()).fold(0.0, f64::max)
        })
        .collect()
}

#[test]
fn a_wheel_limit_holds_the_inner_front_wheel_where_a_steering_limit_does_not() {
    // Law (8) pulls the steering to the end of its range (docs/limits.md): with φ ≤ 0.6 alone
    // the inner front wheel turns to 0.77 rad; with the wheels' own ±0.6 it stays inside.
    let wheels = ["phi", "front_left_angle", "front_right_angle"];
    let phi_only = run_max("tests/wheels/ackermann_2r_law8.json", &wheels);
    assert!(phi_only[0] > 0.6 - 1e-9 && phi_only[1] > 0.75, "{phi_only:?}");
    let limited = run_max("tests/wheels/ackermann_2r_wheel_limits_law8.json", &wheels);
    assert!(limited[1] <= 0.6 + 1e-9 && limited[2] <= 0.6 + 1e-9, "{limited:?}");
    assert!(limited[1] > 0.6 - 1e-3, "the limit is reached: {limited:?}");
    assert!(limited[0] < 0.49, "{limited:?}");
}
