//! The paper's Sect. V robot: closed forms, the singular set of J̄, and the custom model
//! that writes the same robot with expressions.

mod common;

use common::*;
use nmm::registry::{find, Point};

const L: f64 = 0.7;
const D: f64 = 0.4;
const L1: f64 = 0.8;
const L2: f64 = 0.5;

fn rotate(theta: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

#[test]
fn jm_and_jpgp_match_the_closed_forms_of_sect_v() {
    let e = find("car_2r").unwrap();
    let mut rng = Rng::new(11);
    for _ in 0..500 {
        let p = random_point(e, &mut rng);
        let [t1, t2, _, _, th, ph] = p.q[..] else { unreachable!() };
        let o = eval(e, &p);
        let (sa, ca) = (L1 * t1.sin() + L2 * (t1 + t2).sin(), L1 * t1.cos() + L2 * (t1 + t2).cos());
        let jm0 = rotate(th, [-sa, ca]);
        let jm1 = rotate(th, [-L2 * (t1 + t2).sin(), L2 * (t1 + t2).cos()]);
        let jpgp = rotate(th, [ph.cos() - ph.sin() / L * sa, ph.sin() / L * (D + ca)]);
        for (got, want) in [(column(&o.jm, 0), jm0), (column(&o.jm, 1), jm1), (column(&o.jbar, 2), jpgp)] {
            assert!(rel_err(&got, &want) < 1e-14, "got {got:?}, closed form {want:?}");
        }
        // The steering column of A. The paper prints
        //   (v/ℓ) R(θ) (−(ℓ sin φ + ℓ1 sin θ1 + ℓ2 sin(θ1+θ2)), cos φ (d + ℓ1 cos θ1 + ℓ2 cos(θ1+θ2))),
        // but differentiating J_p G_p v in φ gives cos φ on the arm terms of the first entry as
        // well: −(ℓ sin φ + cos φ (ℓ1 sin θ1 + ℓ2 sin(θ1+θ2))). The generated A agrees with finite
        // differences (derivatives.rs) and with this corrected form.
        let v = p.u_p[0];
        let a_phi = rotate(th, [-(v / L) * (L * ph.sin() + ph.cos() * sa), (v / L) * ph.cos() * (D + ca)]);
        assert!(rel_err(&column(&o.a, 3), &a_phi) < 1e-14);
    }
}

/// φ on the singular set for a given θ1: cos φ cos θ1 + (d/ℓ) sin φ sin θ1 = 0.
fn singular_phi(theta1: f64) -> f64 {
    (-L * theta1.cos()).atan2(D * theta1.sin())
}

#[test]
fn jbar_is_singular_exactly_on_the_derived_set() {
    // Derivation: with sin θ2 = 0 both columns of J_m are parallel to R(θ)(−sin θ1, cos θ1);
    // J̄ loses rank when J_p G_p is parallel to them too, which reduces to
    //   cos φ cos θ1 + (d/ℓ) sin φ sin θ1 = 0.
    // The paper prints sin φ cos θ1 + (d/ℓ) cos φ sin θ1 = 0 instead; this test shows that its
    // solutions are not singular in general.
    let e = find("car_2r").unwrap();
    let mut rng = Rng::new(12);
    let h = |q: Vec<f64>| eval(e, &Point { q, u_m: vec![0.0; 2], u_p: vec![0.0] }).h;
    let (mut printed_regular, mut printed_total) = (0, 0);
    for _ in 0..500 {
        let t1 = rng.uniform(-3.0, 3.0);
        let (x, y, th) = (rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        for t2 in [0.0, std::f64::consts::PI] {
            let phi = singular_phi(t1);
            // H = sqrt|det|, so rounding of det (≈1e-16) shows as ≈1e-8 in H.
            assert!(h(vec![t1, t2, x, y, th, phi]) < 1e-6, "H not zero on the derived singular set");
            // Off the set in either condition, H is clearly positive.
            assert!(h(vec![t1, t2 + 0.1, x, y, th, phi]) > 1e-4);
            assert!(h(vec![t1, t2, x, y, th, phi + 0.1]) > 1e-4);
            let printed = (-D * t1.sin()).atan2(L * t1.cos());
            printed_total += 1;
            if h(vec![t1, t2, x, y, th, printed]) > 1e-2 {
                printed_regular += 1;
            }
        }
    }
    println!("printed condition: H > 1e-2 at {printed_regular} of {printed_total} configurations");
    assert!(printed_regular * 10 > printed_total * 9, "the printed condition is not a singular set");
}

#[test]
fn custom_model_gives_the_same_values_as_the_built_in_kinds() {
    let (built_in, custom) = (find("car_2r").unwrap(), find("car_2r_custom").unwrap());
    let mut rng = Rng::new(13);
    for _ in 0..500 {
        let p = random_point(built_in, &mut rng);
        let (a, b) = (eval(built_in, &p), eval(custom, &p));
        let pairs = [
            (a.f.clone(), b.f.clone()),
            (a.jbar.concat(), b.jbar.concat()),
            (a.jp.concat(), b.jp.concat()),
            (a.gp.concat(), b.gp.concat()),
            (a.a.concat(), b.a.concat()),
            (a.b.clone(), b.b.clone()),
            (vec![a.h], vec![b.h]),
            (a.grad_h.clone(), b.grad_h.clone()),
        ];
        for (x, y) in pairs {
            assert!(rel_err(&x, &y) < 1e-12, "built-in {x:?} vs custom {y:?}");
        }
    }
}

#[test]
fn rear_drive_differs_from_front_drive_only_in_gp() {
    let (front, rear) = (find("car_2r").unwrap(), find("car_2r_rear").unwrap());
    let mut rng = Rng::new(14);
    for _ in 0..100 {
        let p = random_point(front, &mut rng);
        let (a, b) = (eval(front, &p), eval(rear, &p));
        assert_eq!(a.f, b.f);
        assert_eq!(a.jm, b.jm);
        let [_, _, _, _, th, ph] = p.q[..] else { unreachable!() };
        assert!(rel_err(&b.gp.concat(), &[th.cos(), th.sin(), ph.tan() / L]) < 1e-14);
    }
}

#[test]
fn car_like_gp_satisfies_the_rolling_constraints() {
    // Rear wheel at (x, y), heading θ; front wheel at distance ℓ, heading θ + φ. Neither may
    // slip sideways: the velocity of each wheel centre has no component normal to its plane.
    for name in ["car_2r", "car_2r_rear", "car_2r_custom"] {
        let e = find(name).unwrap();
        let mut rng = Rng::new(15);
        for _ in 0..500 {
            let p = random_point(e, &mut rng);
            let o = eval(e, &p);
            let [_, _, _, _, th, ph] = p.q[..] else { unreachable!() };
            let [xd, yd, thd] = [o.gp[0][0], o.gp[1][0], o.gp[2][0]];
            let rear = -xd * th.sin() + yd * th.cos();
            let (fx, fy) = (xd - L * thd * th.sin(), yd + L * thd * th.cos());
            let front = -fx * (th + ph).sin() + fy * (th + ph).cos();
            assert!(rear.abs() < 1e-12 && front.abs() < 1e-12, "{name}: wheels slip: {rear:e}, {front:e}");
        }
    }
}
