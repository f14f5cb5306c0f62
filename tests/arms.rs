//! The built-in arm and task kinds against independent formulas: the generated task maps of
//! the DH models are compared with closed forms and with a numeric product of 4×4
//! Denavit–Hartenberg matrices written here.

mod common;

use common::*;
use nmm::registry::{find, Point};
use nmm::runtime::nalgebra::{Matrix4, Vector4};

fn task_at(model: &str, q: &[f64]) -> Vec<f64> {
    let e = find(model).unwrap();
    let d = e.dims;
    eval(e, &Point { q: q.to_vec(), u_m: vec![0.0; d.nm], u_p: vec![0.0; d.mp] }).f
}

fn close(got: &[f64], want: &[f64], what: &str) {
    let err = got.iter().zip(want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(err < 1e-12, "{what}: got {got:?}, want {want:?}");
}

/// Standard DH: Rz(θ) Tz(d) Tx(a) Rx(α).
fn dh_standard(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(ct, -st * ca, st * sa, a * ct, st, ct * ca, -ct * sa, a * st, 0.0, sa, ca, d, 0.0, 0.0, 0.0, 1.0)
}

/// The base frame on the ground: rotation θ about the vertical at (x, y, 0).
fn base(x: f64, y: f64, theta: f64) -> Matrix4<f64> {
    let (s, c) = theta.sin_cos();
    Matrix4::new(c, -s, 0.0, x, s, c, 0.0, y, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
}

#[test]
fn the_anthropomorphic_arm_in_modified_dh_matches_its_closed_form() {
    // car_3r_spatial: mount (d, 0, h); p = (c1 r, s1 r, d1 + a2 s2 + a3 s23), r = a2 c2 + a3 c23.
    let (d, h, d1, a2, a3) = (0.35, 0.3, 0.25, 0.5, 0.4);
    let mut rng = Rng::new(11);
    for _ in 0..200 {
        let q = rng.vec(7, -3.0, 3.0);
        let (q1, q2, q3, x, y, theta) = (q[0], q[1], q[2], q[3], q[4], q[5]);
        let r = a2 * q2.cos() + a3 * (q2 + q3).cos();
        let (px, py, pz) = (d + q1.cos() * r, q1.sin() * r, h + d1 + a2 * q2.sin() + a3 * (q2 + q3).sin());
        let (s, c) = theta.sin_cos();
        close(&task_at("car_3r_spatial", &q), &[x + c * px - s * py, y + s * px + c * py, pz], "car_3r_spatial");
    }
}

#[test]
fn the_seven_dof_arm_in_standard_dh_matches_a_numeric_product() {
    // justin_7dof: the LWR-like table of models/justin_7dof.json.
    let half_pi = std::f64::consts::FRAC_PI_2;
    let table = [
        (0.31, half_pi),
        (0.0, -half_pi),
        (0.4, -half_pi),
        (0.0, half_pi),
        (0.39, half_pi),
        (0.0, -half_pi),
        (0.078, 0.0),
    ];
    let mut rng = Rng::new(12);
    for _ in 0..200 {
        let q = rng.vec(12, -3.0, 3.0);
        let mount = Matrix4::new_translation(&nmm::runtime::nalgebra::Vector3::new(0.0, 0.0, 0.7));
        let mut t = base(q[7], q[8], q[9]) * mount;
        for (k, &(d, alpha)) in table.iter().enumerate() {
            t *= dh_standard(q[k], d, 0.0, alpha);
        }
        let p = t * Vector4::new(0.0, 0.0, 0.0, 1.0);
        close(&task_at("justin_7dof", &q), &[p.x, p.y, p.z], "justin_7dof");
    }
    // Straight up at q_m = 0: the mount height plus every link offset.
    let up = task_at("justin_7dof", &[0.0; 12]);
    close(&up, &[0.0, 0.0, 0.7 + 0.31 + 0.4 + 0.39 + 0.078], "justin_7dof at q_m = 0");
}

#[test]
fn the_ur_arm_with_its_parallel_joints_matches_a_numeric_product() {
    // car_ur_pose: a UR arm in standard DH (models/car_ur_pose.json), whose joints 2–4 are
    // parallel (α = 0) and whose first joint turns about the vertical like the base: the
    // generator turns each such run once by the sum of its angles, the product here joint by
    // joint. Position and the Z-Y-X Euler angles of the tool.
    let half_pi = std::f64::consts::FRAC_PI_2;
    let (d, h) = (0.45, 0.5);
    let table = [
        (0.089, 0.0, half_pi),
        (0.0, -0.425, 0.0),
        (0.0, -0.392, 0.0),
        (0.109, 0.0, half_pi),
        (0.095, 0.0, -half_pi),
        (0.082, 0.0, 0.0),
    ];
    let mut rng = Rng::new(13);
    for _ in 0..200 {
        let q = rng.vec(10, -3.0, 3.0);
        let mount = Matrix4::new_translation(&nmm::runtime::nalgebra::Vector3::new(d, 0.0, h));
        let mut t = base(q[6], q[7], q[8]) * mount;
        for (k, &(dk, a, alpha)) in table.iter().enumerate() {
            t *= dh_standard(q[k], dk, a, alpha);
        }
        let (yaw, pitch, roll) = (t[(1, 0)].atan2(t[(0, 0)]), (-t[(2, 0)]).asin(), t[(2, 1)].atan2(t[(2, 2)]));
        let got = task_at("car_ur_pose", &q);
        close(&got[..3], &[t[(0, 3)], t[(1, 3)], t[(2, 3)]], "car_ur_pose position");
        // The angles away from pitch ±π/2, where yaw and roll lose their digits.
        if pitch.abs() < 1.4 {
            let wrap = |a: f64| (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            let diff: Vec<f64> = got[3..].iter().zip([yaw, pitch, roll]).map(|(g, w)| wrap(g - w)).collect();
            close(&diff, &[0.0; 3], "car_ur_pose Euler angles");
        }
    }
}

#[test]
fn the_planar_pose_task_adds_the_heading_of_the_end_effector() {
    let mut rng = Rng::new(13);
    for _ in 0..100 {
        let q = rng.vec(6, -3.0, 3.0);
        let pose = task_at("car_2r_pose", &q);
        close(&pose[..2], &task_at("car_2r", &q), "position as car_2r");
        close(&pose[2..], &[q[4] + q[0] + q[1]], "heading θ + θ1 + θ2");
    }
}
