//! Angle task coordinates (a planar pose's heading, Euler angles) are compared the short way:
//! a goal 0.2 rad away across ±π is reached by turning 0.2 rad, in every law.

use nmm::registry::{find, Model, Scalar};

/// Runs `law` on car_2r_pose from heading 3.04 rad towards heading −3.04 rad (2π − 6.08 ≈ 0.2 rad away
/// across π) at the same position; returns the largest |e_heading_ee| and the final one, and
/// the largest change of the heading on the way.
fn towards_minus(law: &str) -> (f64, f64, f64) {
    let m = find("car_2r_pose").unwrap();
    let mut q0 = vec![0.0; m.dims().nq];
    q0[4] = 3.04; // θ, the base's heading: the tool's heading is θ + θ1 + θ2.
    let t0 = nmm::check::task(m, &q0).unwrap();
    assert!((t0[2] - 3.04).abs() < 1e-12);
    let text = serde_json::json!({
        "model": "car_2r_pose",
        "law": serde_json::from_str::<serde_json::Value>(law).unwrap(),
        "filter": { "kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2 },
        "trajectory": { "kind": "fixed", "point": [t0[0], t0[1], -3.04] },
        "initial": q0,
        "duration": 20.0,
        "step": 0.001
    })
    .to_string();
    let s = nmm::scenario::parse("wrap.json", &text).unwrap_or_else(|e| panic!("{e}"));
    let mut log = nmm::sim::Log::default();
    m.simulate(&s, Scalar::F64, &mut log).unwrap();
    let e = log.column("e_heading_ee").unwrap();
    let heading = log.column("heading_ee").unwrap();
    let largest = e.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let turned = heading.iter().fold(0.0f64, |a, h| a.max((h - 3.04).abs()));
    (largest, e.last().unwrap().abs(), turned)
}

#[test]
fn angle_tasks_that_wrap_take_the_short_way() {
    for law in [
        r#"{ "kind": "pseudoinverse", "gain": 1.0 }"#,
        r#"{ "kind": "gradient", "gain": 1.0, "alpha": 1.0 }"#,
        r#"{ "kind": "dynamic", "kp": 1.0, "kd": 2.0, "dm": 1.0, "dp": 1.0 }"#,
    ] {
        let (largest, last, turned) = towards_minus(law);
        // Before: e = −6.08 rad, a full turn of the tool the long way round.
        assert!(largest <= 2.0 * std::f64::consts::PI - 6.08 + 1e-9, "{law}: |e| reached {largest}");
        assert!(last < 1e-3, "{law}: final |e| {last}");
        assert!(turned < 0.3, "{law}: the heading moved {turned} rad away from its start");
    }
}

#[test]
fn an_angle_error_is_wrapped_into_minus_pi_pi() {
    use nmm::runtime::so3::wrap_angle;
    let pi = std::f64::consts::PI;
    assert_eq!(wrap_angle(0.5f64), 0.5);
    assert_eq!(wrap_angle(-pi), -pi);
    assert!((wrap_angle(-6.08f64) - (2.0 * pi - 6.08)).abs() < 1e-15);
    assert!((wrap_angle(6.0 * pi + 0.1) - 0.1).abs() < 1e-12);
    assert!(wrap_angle(f64::NAN).is_nan());
    // Euler angles and a planar pose's heading wrap; positions and a geometric pose's rotation
    // rows (their own error) do not.
    let bits = |name: &str| find(name).map(|e| e.angles).unwrap();
    assert_eq!(bits("car_2r_pose"), 0b100);
    assert_eq!(bits("car_ur_pose"), 0b111000);
    assert_eq!(bits("panda_car"), 0);
    assert_eq!(bits("car_2r"), 0);
}
