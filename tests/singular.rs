//! Every law at exact singular configurations of car_2r: the commands stay finite and below
//! the bound the filter guarantees (`Regularization::gain_bound`).
//!
//! Singular set of J̄ (see case_study.rs): sin θ2 = 0 and cos φ cos θ1 + (d/ℓ) sin φ sin θ1 = 0.

use nmm::models::car_2r::{self, Model};
use nmm::runtime::nalgebra::{SVector, Vector2};
use nmm::runtime::{Desired, Dynamic, Gradient, Kinematics, Pseudoinverse, Regularization, StepSize};

const L: f64 = 0.7;
const D: f64 = 0.4;

fn singular_configurations() -> Vec<SVector<f64, 6>> {
    let mut out = Vec::new();
    for i in 0..50 {
        let t1 = -3.0 + 6.0 * i as f64 / 49.0;
        let phi = (-L * t1.cos()).atan2(D * t1.sin());
        // Both steering solutions (φ and φ ± π) and both arm singularities (stretched, folded).
        for phi in [phi, phi - std::f64::consts::PI.copysign(phi)] {
            for t2 in [0.0, std::f64::consts::PI] {
                out.push(SVector::from([t1, t2, 0.3 * i as f64, -0.1 * i as f64, 0.05 * i as f64, phi]));
            }
        }
    }
    out
}

fn desired() -> Desired<f64, nmm::runtime::nalgebra::U2> {
    Desired { t: Vector2::new(2.0, -1.0), t_dot: Vector2::new(0.3, -0.4), t_ddot: Vector2::new(0.05, 0.02) }
}

const REGS: [Regularization<f64>; 3] = [
    Regularization::Filtering { epsilon: 0.2, lambda_max: 0.2 },
    Regularization::Filtering { epsilon: 0.05, lambda_max: 0.02 },
    Regularization::Damped { lambda: 0.1 },
];

#[test]
fn the_test_configurations_are_singular() {
    let model = Model::<f64>::default();
    for q in singular_configurations() {
        assert!(model.h(&q) < 1e-6, "H = {} at {q:?}", model.h(&q));
    }
}

#[test]
fn law5_and_law8_commands_are_bounded_at_exact_singularities() {
    let model = Model::<f64>::default();
    let gain = Vector2::repeat(0.5);
    for reg in REGS {
        let b = reg.gain_bound();
        // Exact singularities, and configurations approaching them (θ2 and φ off by 1e-3 … 1e-9).
        let near = singular_configurations().into_iter().flat_map(|q| {
            (3..=9).map(move |k| {
                let mut q = q;
                q[1] += 10f64.powi(-k);
                q[5] -= 0.5 * 10f64.powi(-k);
                q
            })
        });
        for q in singular_configurations().into_iter().chain(near) {
            let d = desired();
            let law5 = Pseudoinverse { gain, regularization: reg };
            let c = law5.step(&model, &q, &d).unwrap();
            let y = (d.t_dot + gain.component_mul(&c.error)).norm();
            let u = (c.u_m.norm().powi(2) + c.u_p.norm().powi(2)).sqrt();
            assert!(c.inversion.filtered);
            assert!(u <= b * y * (1.0 + 1e-9), "law (5): |u| = {u} above {}", b * y);

            let alpha = 1.0;
            let law8 =
                Gradient { gain, step: StepSize::Constant(alpha), regularization: reg, measure: Default::default() };
            let c = law8.step(&model, &q, &d).unwrap();
            // |ū| ≤ B |ṫ_d + F e| + α (1 + B |J̄|) |w̄| and |u_φ| = α |∇_φ H|, with w̄ = (∇_m H, G_pᵀ ∇_p H).
            let g = car_2r::gradient_terms(&q, &model.params);
            let jbar = car_2r::jbar(&q, &model.params).norm();
            // Where det J̄J̄ᵀ rounds to exactly 0, ∇H = ∇det / (2H) is 0/0 and the law drops the
            // term (H = σ1σ2 has a kink there: no direction is a gradient).
            let w =
                ((g.grad_m.norm_squared() + (g.gp.transpose() * g.grad_p).norm_squared()).sqrt(), g.grad_phi.norm());
            let w = if w.0.is_finite() && w.1.is_finite() { w } else { (0.0, 0.0) };
            let u = (c.u_m.norm().powi(2) + c.u_p.norm().powi(2)).sqrt();
            let bound = b * y + alpha * (1.0 + b * jbar) * w.0;
            assert!(u.is_finite() && u <= bound * (1.0 + 1e-9), "law (8): |ū| = {u} above {bound}");
            assert!(c.u_phi.norm() <= alpha * w.1 * (1.0 + 1e-12));
            // ∇H itself stays bounded at the singularity: H = σ1 σ2 is Lipschitz.
            assert!(w.0 < 10.0 && w.1 < 10.0, "∇H = {w:?}");
        }
    }
}

#[test]
fn law10_at_rest_with_j_singular_is_bounded() {
    // u_p = 0: A collapses to J̄ (A_φ = 0), which is singular here.
    let model = Model::<f64>::default();
    for reg in REGS {
        let b = reg.gain_bound();
        for q in singular_configurations() {
            let mut law = Dynamic {
                kp: Vector2::repeat(1.0),
                kd: Vector2::repeat(2.0),
                dm: Vector2::repeat(1.0),
                dp: SVector::repeat(1.0),
                regularization: reg,
                u_m: Vector2::new(0.2, -0.1),
                u_p: SVector::zeros(),
            };
            let (u_m, u_p) = (law.u_m, law.u_p);
            let d = desired();
            let c = law.step(&model, &q, &d, 1e-3).unwrap();
            assert_eq!(c.u_phi[0], 0.0, "no steering with the base at rest");
            // (u̇_m, u̇_p) = A†(r − A z) + z: |·| ≤ B |r − A z| + |z|.
            let k = car_2r::acceleration_terms(&q, &u_m, &u_p, &model.params);
            let e_dot = d.t_dot - (k.jm * u_m + k.jpgp * u_p);
            let r = d.t_ddot + e_dot * 2.0 + c.error - k.b;
            let (z_m, z_p) = (-u_m, -u_p);
            let az = k.jm * z_m + k.jpgp * z_p;
            let rate = (((law.u_m - u_m) / 1e-3).norm_squared() + ((law.u_p - u_p) / 1e-3).norm_squared()).sqrt();
            let bound = b * (r - az).norm() + (z_m.norm_squared() + z_p.norm_squared()).sqrt();
            assert!(rate.is_finite() && rate <= bound * (1.0 + 1e-6), "law (10): {rate} above {bound}");
        }
    }
}
