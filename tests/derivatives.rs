//! Every generated function of every model in `models/` against central finite
//! differences, at many random configurations. A new model file is covered by these tests
//! with no change here: they iterate the generated registry.

mod common;

use common::*;
use nmm::models::REGISTRY;
use nmm::registry::{Entry, Point};

/// Configurations per model and check.
const POINTS: usize = 500;
/// Relative error bound in f64 (see `rel_err`). The stencils are fourth order; with the
/// steps below their truncation and rounding errors are about 1e-10 (away from the poles
/// of G_p, see `random_point`), so 1e-6 leaves a wide
/// margin without letting a wrong derivative (errors of order 1) through.
const TOL: f64 = 1e-6;
/// Steps of the first- and second-difference stencils.
const H1: f64 = 2.5e-4;
const H2: f64 = 5e-4;

struct Worst {
    name: &'static str,
    object: &'static str,
    err: f64,
    point: Vec<f64>,
}

fn check(e: &Entry, object: &'static str, got: &[f64], want: &[f64], p: &Point, worst: &mut Vec<Worst>) {
    let err = rel_err(got, want);
    assert!(
        err <= TOL,
        "{}: {object} disagrees with finite differences at q = {:?} (u_m = {:?}, u_p = {:?}): got {got:?}, want {want:?}, error {err:e}",
        e.name,
        p.q,
        p.u_m,
        p.u_p
    );
    match worst.iter_mut().find(|w| w.name == e.name && w.object == object) {
        Some(w) if w.err < err => {
            w.err = err;
            w.point = p.q.clone();
        }
        Some(_) => {}
        None => worst.push(Worst { name: e.name, object, err, point: p.q.clone() }),
    }
}

fn report(worst: &[Worst]) {
    for w in worst {
        println!("{:<16} {:<10} worst relative error {:.2e} at q = {:.3?}", w.name, w.object, w.err, w.point);
    }
}

fn for_all_points(seed: u64, mut f: impl FnMut(&Entry, &Point, &mut Vec<Worst>)) {
    assert!(!REGISTRY.is_empty(), "no models were generated");
    let mut worst = Vec::new();
    for e in REGISTRY {
        let mut rng = Rng::new(seed);
        for _ in 0..POINTS {
            let p = random_point(e, &mut rng);
            f(e, &p, &mut worst);
        }
    }
    report(&worst);
}

#[test]
fn jacobians_match_differences_of_the_task_map() {
    for_all_points(1, |e, p, worst| {
        let o = eval(e, p);
        let d = e.dims;
        let shifted = |k: usize| {
            move |s: f64| {
                let mut q = p.q.clone();
                q[k] += s;
                task(e, &q)
            }
        };
        for k in 0..d.nm {
            check(e, "J_m", &column(&o.jm, k), &d1(shifted(k), H1), p, worst);
        }
        for k in 0..d.np {
            check(e, "J_p", &column(&o.jp, k), &d1(shifted(d.nm + k), H1), p, worst);
        }
    });
}

#[test]
fn jbar_matches_differences_of_the_task_along_the_motion() {
    for_all_points(2, |e, p, worst| {
        let o = eval(e, p);
        let d = e.dims;
        let zero_phi = vec![0.0; d.nphi];
        for k in 0..d.nm + d.mp {
            let (u_m, u_p) =
                if k < d.nm { (unit(d.nm, k), vec![0.0; d.mp]) } else { (vec![0.0; d.nm], unit(d.mp, k - d.nm)) };
            let fd = d1(|s| task(e, &flow(e, &p.q, &u_m, &u_p, &zero_phi, s)), H1);
            check(e, "J̄", &column(&o.jbar, k), &fd, p, worst);
        }
    });
}

#[test]
fn dgp_dphi_matches_differences_of_gp() {
    for_all_points(3, |e, p, worst| {
        let o = eval(e, p);
        let d = e.dims;
        for j in 0..d.nphi {
            let fd = d1(
                |s| {
                    let mut q = p.q.clone();
                    q[d.nm + d.np + j] += s;
                    eval(e, &Point { q, ..p.clone() }).gp.concat()
                },
                H1,
            );
            check(e, "∂G_p/∂φ", &o.dgp_dphi[j].concat(), &fd, p, worst);
        }
    });
}

#[test]
fn a_and_b_match_second_differences_of_the_task_along_the_motion() {
    for_all_points(4, |e, p, worst| {
        let o = eval(e, p);
        let d = e.dims;
        // With constant inputs, ẗ = A (0, 0, u_φ) + b: u_φ = 0 isolates b, u_φ = e_j adds column j of A.
        let accel = |u_phi: &[f64]| d2(|s| task(e, &flow(e, &p.q, &p.u_m, &p.u_p, u_phi, s)), H2);
        let b_fd = accel(&vec![0.0; d.nphi]);
        check(e, "b", &o.b, &b_fd, p, worst);
        for j in 0..d.nphi {
            let with = accel(&unit(d.nphi, j));
            let a_fd: Vec<f64> = with.iter().zip(&b_fd).map(|(x, y)| x - y).collect();
            check(e, "A (u_φ)", &column(&o.a, d.nm + d.mp + j), &a_fd, p, worst);
        }
        // The first μ_m + μ_p columns of A are J̄ (eq. (9)): the same expressions, rounded
        // alike up to a shared reciprocal (x · (1/ℓ) in one function, x / ℓ in the other).
        for k in 0..d.nm + d.mp {
            let err = rel_err(&column(&o.a, k), &column(&o.jbar, k));
            assert!(err <= 1e-14, "{}: A and J̄ differ in column {k} by {err:e}", e.name);
        }
    });
}

#[test]
fn grad_h_matches_differences_of_h() {
    for_all_points(5, |e, p, worst| {
        let o = eval(e, p);
        let fd: Vec<f64> = (0..e.dims.nq)
            .map(|k| {
                d1(
                    |s| {
                        let mut q = p.q.clone();
                        q[k] += s;
                        vec![eval(e, &Point { q, ..p.clone() }).h]
                    },
                    H1,
                )[0]
            })
            .collect();
        // Near H = 0 the gradient is unbounded and differences are meaningless; `random_point`
        // avoids it unless H vanishes everywhere (σ_t > μ_m + μ_p), where ∇H is not defined.
        if o.h >= H_MIN {
            check(e, "∇H", &o.grad_h, &fd, p, worst);
        }
        let jjt_det: f64 = {
            let j = &o.jbar;
            let m = |a: usize, b: usize| j[a].iter().zip(&j[b]).map(|(x, y)| x * y).sum::<f64>();
            match e.dims.nt {
                1 => m(0, 0),
                2 => m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0),
                _ => o.h * o.h,
            }
        };
        check(e, "H", &[o.h], &[jjt_det.sqrt()], p, worst);
    });
}

#[test]
fn fused_functions_agree_with_the_individual_ones() {
    for_all_points(6, |e, p, _| {
        let o = eval(e, p);
        let d = e.dims;
        let a_phi: Vec<f64> = o.a.iter().flat_map(|row| row[d.nm + d.mp..].to_vec()).collect();
        let jpgp: Vec<f64> = o.jbar.iter().flat_map(|row| row[d.nm..].to_vec()).collect();
        for (function, field, got) in &o.fused {
            let want = match *field {
                "f" => o.f.clone(),
                "jm" => o.jm.concat(),
                "jpgp" => jpgp.clone(),
                "gp" => o.gp.concat(),
                "h" => vec![o.h],
                "grad_h" => o.grad_h.clone(),
                "a_phi" => a_phi.clone(),
                "b" => o.b.clone(),
                other => panic!("unknown fused field {other}"),
            };
            assert!(rel_err(got, &want) <= 1e-12, "{}: {function}.{field} = {got:?}, individual {want:?}", e.name);
        }
    });
}

#[test]
fn f32_agrees_with_f64_to_single_precision() {
    // Inputs are rounded to f32 first. The bound for the maps themselves allows the rounding
    // of a few hundred operations (ε_f32 ≈ 6e-8). H and ∇H go through det(J̄ J̄ᵀ), whose
    // cancellation amplifies rounding by κ = tr(J̄ J̄ᵀ)² / det(J̄ J̄ᵀ): their bound is scaled by κ.
    const F32_TOL: f64 = 2e-5;
    const EPS32: f64 = f32::EPSILON as f64;
    let mut worst = 0.0f64;
    let mut worst_h = 0.0f64;
    for e in REGISTRY {
        let mut rng = Rng::new(7);
        for _ in 0..POINTS {
            let p = random_point(e, &mut rng);
            let round = |v: &[f64]| v.iter().map(|&x| x as f32 as f64).collect::<Vec<_>>();
            let p = Point { q: round(&p.q), u_m: round(&p.u_m), u_p: round(&p.u_p) };
            let (a, b) = ((e.eval_f64)(&p).unwrap(), (e.eval_f32)(&p).unwrap());
            if a.h < 1e-2 {
                continue;
            }
            let trace: f64 = a.jbar.iter().flatten().map(|x| x * x).sum();
            let kappa = trace * trace / (a.h * a.h);
            let pairs: [(&str, Vec<f64>, Vec<f64>); 9] = [
                ("f", a.f.clone(), b.f.clone()),
                ("J̄", a.jbar.concat(), b.jbar.concat()),
                ("J_p", a.jp.concat(), b.jp.concat()),
                ("G_p", a.gp.concat(), b.gp.concat()),
                ("∂G_p/∂φ", a.dgp_dphi.concat().concat(), b.dgp_dphi.concat().concat()),
                ("A", a.a.concat(), b.a.concat()),
                ("b", a.b.clone(), b.b.clone()),
                ("H", vec![a.h], vec![b.h]),
                ("∇H", a.grad_h.clone(), b.grad_h.clone()),
            ];
            for (object, want, got) in pairs {
                let err = rel_err(&got, &want);
                let tol = if object.contains('H') {
                    worst_h = worst_h.max(err / (EPS32 * kappa));
                    64.0 * EPS32 * kappa
                } else {
                    worst = worst.max(err);
                    F32_TOL
                };
                assert!(err <= tol, "{}: f32 {object} = {got:?}, f64 {want:?} (error {err:e}, bound {tol:e})", e.name);
            }
        }
    }
    println!("worst f32 vs f64 relative error {worst:.2e}; H and ∇H: {worst_h:.1} ε_f32 κ");
}

#[test]
fn every_wheel_rolls_without_slipping_along_each_column_of_gp() {
    // For each driving input i, move along q̇ = (0, g_(p,i), 0): every wheel centre's velocity
    // must lie in the wheel's plane, -ẋ sin ψ + ẏ cos ψ = 0 (the rolling constraint), for
    // steering wheels at their current orientation. Built-in bases give every wheel's
    // orientation and rolling speed (`wheel_angles`, `wheel_speeds`): the centre's velocity
    // must be that speed along that orientation. Custom bases give headings in the sketch.
    for_all_points(8, |e, p, worst| {
        let d = e.dims;
        let sketch = |q: &[f64]| (e.sketch)(q).unwrap();
        let here = sketch(&p.q);
        for i in 0..d.mp {
            let (u_m, u_p, u_phi) = (vec![0.0; d.nm], unit(d.mp, i), vec![0.0; d.nphi]);
            let rates = d1(|s| sketch(&flow(e, &p.q, &u_m, &u_p, &u_phi, s)).wheels.concat(), H1);
            let commands = eval(e, &Point { u_p: u_p.clone(), ..p.clone() });
            let built_in = !commands.wheel_angles.is_empty();
            if built_in {
                assert_eq!(commands.wheel_angles.len(), here.wheels.len(), "{}: every wheel is drawn", e.name);
            }
            let heading = here.body.map_or(0.0, |b| b[2]);
            let mut slip = Vec::new();
            let mut speed_error = Vec::new();
            for (w, [_, _, drawn]) in here.wheels.iter().enumerate() {
                let psi = if built_in { heading + commands.wheel_angles[w] } else { *drawn };
                let (vx, vy) = (rates[3 * w], rates[3 * w + 1]);
                slip.push(-vx * psi.sin() + vy * psi.cos());
                if built_in {
                    speed_error.push(vx * psi.cos() + vy * psi.sin() - commands.wheel_speeds[w]);
                }
            }
            let speed: f64 = rates.iter().fold(1.0, |m: f64, x| m.max(x.abs()));
            let scaled = |v: &[f64]| v.iter().map(|x| x / speed).collect::<Vec<_>>();
            check(e, "rolling", &scaled(&slip), &vec![0.0; slip.len()], p, worst);
            check(e, "wheel speed", &scaled(&speed_error), &vec![0.0; speed_error.len()], p, worst);
        }
    });
}

#[test]
fn car_like_bases_sketch_both_wheels() {
    // The rolling check above is only as good as the wheels it sees.
    for name in ["car_2r", "car_2r_rear"] {
        let e = nmm::registry::find(name).unwrap();
        let s = (e.sketch)(&[0.0, 0.0, 1.0, 2.0, 0.5, 0.3]).unwrap();
        assert_eq!(s.wheels.len(), 2, "{name}");
        let [fx, fy, fpsi] = s.wheels[1];
        assert!((fx - (1.0 + 0.7 * 0.5f64.cos())).abs() < 1e-15 && (fy - (2.0 + 0.7 * 0.5f64.sin())).abs() < 1e-15);
        assert!((fpsi - 0.8).abs() < 1e-15);
    }
}
