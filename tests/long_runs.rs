//! Long runs: law (10) tracking a circle for 10 minutes of simulated time at 1 kHz, and
//! laws (8) and (10) regulating to a fixed point. No log is kept (600,000 steps), only the
//! figures that decide the test.

use nmm::models::car_2r::Model;
use nmm::runtime::nalgebra::{SVector, Vector2, U1, U2};
use nmm::runtime::{Circle, Dynamic, Fixed, Gradient, Regularization, StepSize, Trajectory};
use nmm::sim::advance;

const DT: f64 = 1e-3;
const REG: Regularization<f64> = Regularization::Filtering { epsilon: 0.2, lambda_max: 0.2 };

fn dynamic() -> Dynamic<f64, U2, U2, U1> {
    Dynamic {
        kp: Vector2::repeat(1.0),
        kd: Vector2::repeat(2.0),
        dm: Vector2::repeat(1.0),
        dp: SVector::repeat(1.0),
        regularization: REG,
        u_m: Vector2::zeros(),
        u_p: SVector::zeros(),
    }
}

/// Largest error after `settle` seconds, final error, the largest velocity command (arm and
/// drive) and the farthest the base went from the origin.
struct Run {
    max_error_after_settling: f64,
    final_error: f64,
    max_speed: f64,
    max_distance: f64,
}

fn run_dynamic(traj: &dyn Trajectory<f64, U2>, seconds: f64, settle: f64) -> Run {
    let model = Model::<f64>::default();
    let mut q = SVector::<f64, 6>::zeros();
    let mut law = dynamic();
    law.initialize(&model, &q, &traj.at(0.0).t_dot).unwrap();
    let mut run = Run { max_error_after_settling: 0.0, final_error: f64::NAN, max_speed: 0.0, max_distance: 0.0 };
    let steps = (seconds / DT).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * DT;
        let c = law.step(&model, &q, &traj.at(t), DT).expect("every step succeeds");
        let e = c.error.norm();
        if t >= settle {
            run.max_error_after_settling = run.max_error_after_settling.max(e);
        }
        run.final_error = e;
        // NaN would make `max` keep the old value: the finiteness assertion below catches it.
        run.max_speed = run.max_speed.max(c.u_m.amax()).max(c.u_p.amax());
        run.max_distance = run.max_distance.max(q[2].hypot(q[3]));
        q = advance(&model, &q, &c, DT);
        assert!(q.iter().all(|x| x.is_finite()), "configuration finite at t = {t}");
    }
    run
}

#[test]
fn law10_tracks_a_circle_for_ten_minutes() {
    // 1 m radius at 0.1 rad/s: 0.1 m/s, almost ten turns; the end effector starts 1 m off.
    let circle = Circle { center: Vector2::new(0.7, 1.0), radius: 1.0, rate: 0.1, phase: -std::f64::consts::FRAC_PI_2 };
    let run = run_dynamic(&circle, 600.0, 20.0);
    // After the transient the error stays at a few micrometres for most of the run. The
    // internal motion is not controlled, though: over the ten minutes the arm drifts towards
    // stretched (θ2 → 0), the steering angle winds up past 2π, and near t = 380 s σ_min(A)
    // falls below the filter threshold, so the error briefly grows to about 1.3 mm. Bounded
    // by 5 mm is what law (10) guarantees here, with the state finite.
    assert!(run.max_error_after_settling < 5e-3, "error {}", run.max_error_after_settling);
    // The commands stay at the scale of the task (0.1 m/s), the base near the circle.
    assert!(run.max_speed < 2.0, "largest velocity command {}", run.max_speed);
    assert!(run.max_distance < 4.0, "base went {} m from the origin", run.max_distance);
    println!(
        "circle: max error after 20 s {:.2e}, final {:.2e}, largest command {:.3}, farthest base {:.2} m",
        run.max_error_after_settling, run.final_error, run.max_speed, run.max_distance
    );
}

#[test]
fn law10_regulates_to_a_point_and_stays() {
    let point = Fixed { point: Vector2::new(2.5, 1.5) };
    let run = run_dynamic(&point, 120.0, 30.0);
    assert!(
        run.max_error_after_settling < 1e-3 && run.final_error < 1e-6,
        "{} {}",
        run.max_error_after_settling,
        run.final_error
    );
}

#[test]
fn law8_regulates_to_a_point_and_stays() {
    let model = Model::<f64>::default();
    let point = Fixed { point: Vector2::new(2.5, 1.5) };
    let law = Gradient {
        gain: Vector2::repeat(0.5),
        step: StepSize::Constant(1.0),
        regularization: REG,
        measure: Default::default(),
    };
    let mut q = SVector::<f64, 6>::zeros();
    let mut worst_late = 0.0f64;
    let mut last = f64::NAN;
    for k in 0..=120_000 {
        let t = k as f64 * DT;
        let c = law.step(&model, &q, &point.at(t)).unwrap();
        if t >= 40.0 {
            worst_late = worst_late.max(c.error.norm());
        }
        last = c.error.norm();
        q = advance(&model, &q, &c, DT);
    }
    // F = 0.5: e^(−t/2) from about 2.9 m is below 1e-8 by 40 s; the null-space motion does not
    // disturb the task.
    assert!(worst_late < 1e-6 && last < 1e-8, "{worst_late} {last}");
}
