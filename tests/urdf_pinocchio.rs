//! The URDF models against Pinocchio: forward kinematics and Jacobians of the generated code
//! agree to 1e-12 with the reference vectors that tests/urdf/reference.py computed with
//! Pinocchio at 200 random arm and base configurations per model.
//!
//! The task of these models is the geometric `spatial_pose`: the end effector's position and
//! the rotation vector r of its rotation, with ω (world axes) as the angular rows of J_m and
//! J_p. The rotation is compared as exp(\[r\]×), and the angular rows directly with Pinocchio's
//! LOCAL_WORLD_ALIGNED Jacobian. The same URDFs with the Euler-angle task (tests/euler/, loaded
//! by the interpreter) are compared too: the rotation as the matrix Rz Ry Rx of the angles,
//! the angular rows as ω = E(angles) · d(angles)/dq, so no comparison divides by cos(pitch).

// Index loops over matrix rows and columns read like the formulas.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use nmm::registry::{find, Model, Point};

/// Every model with a reference file; a new URDF model adds its file here.
const MODELS: &[&str] = &["panda_car", "ur5_justin", "tiago_diffdrive"];

fn rotation(yaw: f64, pitch: f64, roll: f64) -> [[f64; 3]; 3] {
    let ((sy, cy), (sp, cp), (sr, cr)) = (yaw.sin_cos(), pitch.sin_cos(), roll.sin_cos());
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// World angular velocity of Z-Y-X angles moving at (dyaw, dpitch, droll).
fn angular_velocity(yaw: f64, pitch: f64, rates: [f64; 3]) -> [f64; 3] {
    let ((sy, cy), (sp, cp)) = (yaw.sin_cos(), pitch.sin_cos());
    let [dy, dp, dr] = rates;
    [-sy * dp + cy * cp * dr, cy * dp + sy * cp * dr, dy - sp * dr]
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[derive(Default)]
struct Worst {
    position: f64,
    rotation: f64,
    linear: f64,
    angular: f64,
    base: f64,
}

/// The world rotation and the angular velocity of a column of J, from the task's rows.
fn orientation(e: &dyn Model, f: &[f64], column: impl Fn(usize) -> f64) -> ([[f64; 3]; 3], [f64; 3]) {
    let rates = [column(3), column(4), column(5)];
    if e.rotation() == Some(3) {
        let r = nmm::runtime::so3::exp(&nmm::runtime::nalgebra::Vector3::new(f[3], f[4], f[5]));
        return (std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])), rates);
    }
    let (yaw, pitch, roll) = (f[3], f[4], f[5]);
    (rotation(yaw, pitch, roll), angular_velocity(yaw, pitch, rates))
}

fn compare(model: &str, e: &dyn Model) -> (usize, Worst) {
    let path = format!("tests/urdf/{model}.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let d = e.dims();
    assert_eq!(doc["joints"].as_array().unwrap().len(), d.nm, "{model}: joints of the chain");
    let mut worst = Worst::default();
    let samples = doc["samples"].as_array().unwrap();
    for s in samples {
        let (arm, base) = (numbers(&s["arm"]), numbers(&s["base"]));
        let mut q = arm.clone();
        q.extend(&base);
        q.resize(d.nq, 0.0);
        let o = eval(e, &Point { q, u_m: vec![0.0; d.nm], u_p: vec![0.0; d.mp] });
        let (position, rot) = (numbers(&s["position"]), numbers(&s["rotation"]));
        let jac: Vec<Vec<f64>> = s["jacobian"].as_array().unwrap().iter().map(numbers).collect();
        let diff = |worst: &mut f64, a: f64, b: f64| *worst = worst.max((a - b).abs());

        for i in 0..3 {
            diff(&mut worst.position, o.f[i], position[i]);
        }
        let (r, _) = orientation(e, &o.f, |_| 0.0);
        for i in 0..9 {
            diff(&mut worst.rotation, r[i / 3][i % 3], rot[i]);
        }
        for k in 0..d.nm {
            for i in 0..3 {
                diff(&mut worst.linear, o.jm[i][k], jac[i][k]);
            }
            let (_, w) = orientation(e, &o.f, |i| o.jm[i][k]);
            for i in 0..3 {
                diff(&mut worst.angular, w[i], jac[3 + i][k]);
            }
        }
        // The base pose (x, y, θ) moves the whole arm rigidly: ∂/∂x, ∂/∂y translate it, ∂/∂θ
        // turns it about the vertical through (x, y).
        let (dx, dy) = (position[0] - base[0], position[1] - base[1]);
        let want_linear = [[1.0, 0.0, -dy], [0.0, 1.0, dx], [0.0, 0.0, 0.0]];
        let want_angular = [[0.0; 3], [0.0; 3], [0.0, 0.0, 1.0]];
        for k in 0..3 {
            for i in 0..3 {
                diff(&mut worst.base, o.jp[i][k], want_linear[i][k]);
            }
            let (_, w) = orientation(e, &o.f, |i| o.jp[i][k]);
            for i in 0..3 {
                diff(&mut worst.base, w[i], want_angular[k][i]);
            }
        }
    }
    (samples.len(), worst)
}

#[test]
fn urdf_models_match_pinocchio_to_1e_12() {
    for model in MODELS {
        let generated = find(model).unwrap_or_else(|| panic!("{model} is not a built-in model"));
        assert_eq!(generated.rotation, Some(3), "{model}: the built-in URDF models use the geometric task");
        let euler = nmm::interpret::Interpreted::load(std::path::Path::new(&format!("tests/euler/{model}_euler.json")))
            .unwrap_or_else(|e| panic!("{model}_euler: {e}"));
        for (form, m) in [("geometric", generated as &dyn Model), ("euler_zyx", &euler)] {
            let (n, w) = compare(model, m);
            report(&format!("{model} ({form})"), n, &w);
        }
    }
}

fn report(model: &str, n: usize, w: &Worst) {
    eprintln!(
            "{model}: {n} configurations; largest differences: position {:.1e}, rotation {:.1e}, J linear {:.1e}, J angular {:.1e}, base {:.1e}",
            w.position, w.rotation, w.linear, w.angular, w.base
        );
    assert!(n >= 200, "{model}: only {n} configurations");
    for (what, err) in [
        ("position", w.position),
        ("rotation", w.rotation),
        ("J linear", w.linear),
        ("J angular", w.angular),
        ("base", w.base),
    ] {
        assert!(err <= 1e-12, "{model}: {what} differs from Pinocchio by {err:e}");
    }
}

#[test]
fn the_comparison_notices_a_wrong_joint() {
    // The oracle must be able to fail: the same vectors against the model with one joint
    // value off by 1e-9 rad differ far above the tolerance.
    let path = "tests/urdf/panda_car.json";
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let s = &doc["samples"][0];
    let e = find("panda_car").unwrap();
    let d = e.dims;
    let mut q = numbers(&s["arm"]);
    q[3] += 1e-9;
    q.extend(numbers(&s["base"]));
    q.resize(d.nq, 0.0);
    let o = eval(e, &Point { q, u_m: vec![0.0; d.nm], u_p: vec![0.0; d.mp] });
    let position = numbers(&s["position"]);
    let err = (0..3).map(|i| (o.f[i] - position[i]).abs()).fold(0.0, f64::max);
    assert!(err > 1e-11, "a perturbed joint went unnoticed: {err:e}");
}
