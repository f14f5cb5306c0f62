//! Orientation on SO(3): the geometric `spatial_pose` task where the Euler-angle form is
//! singular. The derivative checks at configurations whose tool x axis is vertical (Z-Y-X
//! pitch = ±π/2 exactly, and 1e-6 rad from it), and the scenarios that turn the tool through
//! it and carry it through a pick and place, pinned: no loss, no failed step, error bounds.
//! The same crossing with the Euler-angle task is pinned too, for what the README says of it.

use nmm::check::{self, Check, Config, Rng};
use nmm::registry::{find, Model, Point, Scalar};
use nmm::runtime::nalgebra::{Matrix3, Vector3};
use nmm::summary::{Summarizer, Summary};

const MODELS: [&str; 3] = ["panda_car", "ur5_justin", "tiago_diffdrive"];

fn rotation(t: &[f64]) -> Matrix3<f64> {
    nmm::runtime::so3::exp(&Vector3::new(t[3], t[4], t[5]))
}

/// Random configurations driven by Gauss–Newton on the arm joints (with J_m's angular rows)
/// until the tool frame's x axis is `tilt` rad from the vertical.
fn tool_x_vertical(m: &dyn Model, wanted: usize, tilt: f64) -> Vec<Point> {
    let d = m.dims();
    let mut rng = Rng::new(11);
    let mut points = Vec::new();
    while points.len() < wanted {
        let mut p = check::random_point(m, &mut rng).unwrap();
        let down = if rotation(&check::task(m, &p.q).unwrap())[(2, 0)] > 0.0 { 1.0 } else { -1.0 };
        let target = Vector3::new(tilt.sin(), 0.0, down * tilt.cos());
        for _ in 0..60 {
            let o = check::eval(m, &p).unwrap();
            let x_axis = rotation(&o.f).column(0).into_owned();
            let omega = x_axis.cross(&target);
            if omega.norm() < 1e-16 {
                break;
            }
            // q̇_m = J_ωᵀ (J_ω J_ωᵀ)⁻¹ ω turns the x axis towards the target.
            let jw = |i: usize, k: usize| o.jm[3 + i][k];
            let gram = Matrix3::from_fn(|i, j| (0..d.nm).map(|k| jw(i, k) * jw(j, k)).sum::<f64>());
            let Some(inverse) = gram.try_inverse() else { break };
            let s = inverse * omega;
            for k in 0..d.nm {
                p.q[k] += (0..3).map(|i| jw(i, k) * s[i]).sum::<f64>();
            }
        }
        let x_axis = rotation(&check::task(m, &p.q).unwrap()).column(0).into_owned();
        let angle = x_axis.cross(&target).norm().atan2(x_axis.dot(&target));
        if angle < 1e-14 && check::eval(m, &p).unwrap().h >= check::H_MIN {
            points.push(p);
        }
    }
    points
}

#[test]
fn derivative_checks_hold_at_pitch_pi_2_and_1e_6_from_it() {
    for name in MODELS {
        let m = find(name).unwrap();
        for tilt in [0.0, 1e-6] {
            let points = tool_x_vertical(m, 8, tilt);
            for p in &points {
                // Z-Y-X pitch = −asin(R₂₀): exactly ±π/2 to rounding at tilt 0.
                let r20 = rotation(&check::task(m, &p.q).unwrap())[(2, 0)];
                assert!((r20.abs() - tilt.cos()).abs() < 1e-14, "{name}: R₂₀ = {r20}");
            }
            for c in [Check::TaskJacobians, Check::Jbar, Check::AccelerationMap, Check::Manipulability, Check::Fused] {
                let report = check::run_at(m, c, &points, &Config::default())
                    .unwrap_or_else(|e| panic!("{name} at tilt {tilt}: {e}"));
                assert!(report.worst.iter().all(|w| w.error < 1e-6), "{name}: {report:?}");
            }
        }
    }
}

#[test]
fn the_checks_fail_on_a_wrong_angular_row() {
    // The oracle can fail: an angular column of J_m off by a rotation of its axis is caught.
    let m = find("ur5_justin").unwrap();
    let p = &tool_x_vertical(m, 1, 0.0)[0];
    let o = check::eval(m, p).unwrap();
    let here = check::task(m, &p.q).unwrap();
    let shifted = |s: f64| {
        let mut q = p.q.clone();
        q[2] += s;
        check::local(m, check::task(m, &q).unwrap(), &here)
    };
    let fd = check::d1(shifted, check::H1);
    let mut wrong = check::column(&o.jm, 2);
    (wrong[3], wrong[4]) = (wrong[4], -wrong[3]);
    assert!(check::rel_err(&check::column(&o.jm, 2), &fd) < 1e-9);
    assert!(check::rel_err(&wrong, &fd) > 1e-2);
}

fn run(file: &str, model: &dyn Model) -> Summary {
    let text = std::fs::read_to_string(file).unwrap();
    let s = nmm::scenario::parse_with(file, &text, &|_| {
        Ok(nmm::scenario::ModelInfo {
            dims: model.dims(),
            configuration: model.configuration().iter().map(|s| s.to_string()).collect(),
            inputs: model.inputs().iter().map(|s| s.to_string()).collect(),
            rotation: model.rotation(),
        })
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let d = model.dims();
    let mut summary = Summarizer::new(&model.inputs(), d.nm, d.mp);
    model.simulate(&s, Scalar::F64, &mut summary).unwrap_or_else(|e| panic!("{file}: {e}"));
    summary.finish()
}

#[test]
fn the_tool_turns_through_pitch_pi_2_and_back_and_picks_and_places() {
    for name in MODELS {
        let m = find(name).unwrap();
        for (kind, position, orientation) in [("cross", 1e-3, 1e-3), ("pick_place", 1e-2, 1e-2)] {
            let file = format!("scenarios/{name}_{kind}.json");
            let s = run(&file, m);
            let e = s.pose_errors.expect("a pose task reports its errors");
            eprintln!("{file}: {e:?}, min H {:.3}", s.min_h);
            assert_eq!((s.failed_steps, s.tracking_lost), (0, None), "{file}");
            assert!(e.max_position < position && e.max_orientation < orientation, "{file}: {e:?}");
            assert!(e.final_position < 1e-4 && e.final_orientation < 1e-4, "{file}: {e:?}");
        }
    }
}

#[test]
fn with_euler_angles_the_same_crossing_loses_the_tool() {
    let file = "tests/euler/ur5_justin_cross_euler.json";
    let model = nmm::interpret::Interpreted::load(std::path::Path::new("tests/euler/ur5_justin_euler.json")).unwrap();
    let s = run(file, &model);
    let e = s.pose_errors.unwrap();
    eprintln!("{file}: {e:?}, lost at {:?}", s.tracking_lost);
    // At pitch π/2 the Euler rates are unbounded: tracking is lost. Yaw and roll jump by π
    // there; with angle errors taken the short way the tool no longer turns over to undo it
    // (it did by π when the error was t_d − t as written).
    assert!(s.tracking_lost.is_some_and(|t| (11.0..13.0).contains(&t)), "{:?}", s.tracking_lost);
    assert!(e.max_orientation > 0.1 && e.max_orientation < 0.35, "{e:?}");
}

#[test]
fn limits_the_bounded_measure_and_f32_work_on_the_geometric_task() {
    let m = find("ur5_justin").unwrap();
    // Law (8), H̃, limited law, regulating 1.95 rad of orientation to the old singularity.
    let s = run("tests/scenarios/ur5_justin_down_law8_limits.json", m);
    let e = s.pose_errors.unwrap();
    assert_eq!(s.failed_steps, 0);
    assert!(e.max_orientation > 1.9 && e.final_orientation < 1e-5 && e.final_position < 1e-5, "{e:?}");
    // The crossing in f32, as on a microcontroller's FPU.
    let file = "scenarios/ur5_justin_cross.json";
    let text = std::fs::read_to_string(file).unwrap();
    let scenario = nmm::scenario::parse(file, &text).unwrap();
    let d = m.dims();
    let mut summary = Summarizer::new(&m.inputs(), d.nm, d.mp);
    m.simulate(&scenario, Scalar::F32, &mut summary).unwrap();
    let s = summary.finish();
    let e = s.pose_errors.unwrap();
    assert_eq!((s.failed_steps, s.tracking_lost), (0, None));
    assert!(e.max_position < 1e-3 && e.max_orientation < 1e-3, "{e:?}");
}

#[test]
fn a_pose_given_as_rpy_quaternion_matrix_or_rotation_vector_is_the_same_point() {
    let (roll, pitch, yaw): (f64, f64, f64) = (-1.2, 0.4, 2.9);
    // R = Rz(yaw) Ry(pitch) Rx(roll), and its quaternion as the product of the three turns'
    // quaternions, written out here rather than taken from the code under test.
    let (cr, sr, cp, sp, cy, sy) = (roll.cos(), roll.sin(), pitch.cos(), pitch.sin(), yaw.cos(), yaw.sin());
    let r = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0)
        * Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp)
        * Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let half = |a: f64| ((a / 2.0).cos(), (a / 2.0).sin());
    let ((a, b), (c, d), (e, f)) = (half(yaw), half(pitch), half(roll));
    // (a + b k)(c + d j)(e + f i), Hamilton's product.
    let quaternion = [a * c * e + b * d * f, a * c * f - b * d * e, a * d * e + b * c * f, b * c * e - a * d * f];
    let matrix: Vec<Vec<f64>> = (0..3).map(|i| (0..3).map(|j| r[(i, j)]).collect()).collect();
    let orientations = [
        serde_json::json!({ "rpy": [roll, pitch, yaw] }),
        serde_json::json!({ "quaternion": quaternion }),
        serde_json::json!({ "matrix": matrix }),
    ];
    let point = |orientation: &serde_json::Value| {
        let mut pose = orientation.clone();
        pose["position"] = serde_json::json!([0.9, -0.1, 0.9]);
        let text = serde_json::json!({
            "model": "ur5_justin", "law": { "kind": "pseudoinverse", "gain": 1.0 },
            "filter": { "kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2 },
            "trajectory": { "kind": "fixed", "point": pose },
            "initial": [-0.27, -0.78, 0.75, -0.38, 1.18, 1.79, 0, 0, 0, 0, 0], "duration": 1.0, "step": 0.001
        });
        let s = nmm::scenario::parse("scenarios/pose.json", &text.to_string()).unwrap_or_else(|e| panic!("{e}"));
        match s.trajectory {
            nmm::scenario::TrajectorySpec::Fixed { point } => point,
            other => panic!("{other:?}"),
        }
    };
    let points: Vec<Vec<f64>> = orientations.iter().map(point).collect();
    // The rotation vector of R: angle about the axis, from R's skew part.
    let angle = ((r.trace() - 1.0) / 2.0).acos();
    let axis = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) / (2.0 * angle.sin());
    let psi = axis * angle;
    let vector = point(&serde_json::json!({ "rotation_vector": [psi.x, psi.y, psi.z] }));
    for p in points.iter().chain([&vector]) {
        assert_eq!(&p[..3], &[0.9, -0.1, 0.9]);
        for k in 0..3 {
            assert!((p[3 + k] - psi[k]).abs() < 1e-12, "{p:?} against {psi:?}");
        }
    }
}
