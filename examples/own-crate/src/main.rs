//! Law (10)+(11) on this crate's own model, within its limits: the end effector follows a
//! line for 20 s.

use nmm_runtime::nalgebra::SVector;
use nmm_runtime::{Dynamic, Kinematics, Line, Regularization, Trajectory};
use own_crate::models::rwd_3r;

fn main() {
    let robot = rwd_3r::Model::<f64>::default();
    let line =
        Line { start: SVector::from([1.5, 0.5]), end: SVector::from([-1.0, 3.0]), accel_time: 8.0, coast_time: 4.0 };
    let mut law = Dynamic {
        kp: SVector::repeat(1.0),
        kd: SVector::repeat(2.0),
        dm: SVector::repeat(1.0),
        dp: SVector::repeat(1.0),
        regularization: Regularization::Filtering { epsilon: 0.2, lambda_max: 0.2 },
        u_m: SVector::zeros(),
        u_p: SVector::zeros(),
    };
    let (dt, mut q) = (1e-3, SVector::<f64, { rwd_3r::NQ }>::from([0.3, 0.6, 0.4, 0.0, 0.0, 0.0, 0.1]));
    law.initialize(&robot, &q, &line.at(0.0).t_dot).expect("finite initial state");
    for k in 0..=20_000 {
        let Ok(cmd) = law.step_limited(&robot, &q, &line.at(k as f64 * dt), dt, &robot.limits) else {
            eprintln!("step {k} failed: a robot would now be commanded zero velocities");
            break;
        };
        q += robot.configuration_rate(&q, &cmd.u_m, &cmd.u_p, &cmd.u_phi) * dt;
        if k % 5_000 == 0 {
            println!("t = {:>4.1} s  |e| = {:.2e} m  v = {:+.3} m/s", k as f64 * dt, cmd.error.norm(), cmd.u_p[0]);
        }
    }
}
