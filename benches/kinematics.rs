//! Every generated function of car_2r at 64 cycled random configurations, in f64 and f32, and the
//! fused steps of the largest models. `cargo bench --bench kinematics`. Each sample is 3,200 calls:
//! with divan's adaptive sizing, one slow outlier could shrink samples to 100 calls, where the
//! timer's resolution (~20 ns) distorts the result.

use divan::{black_box, Bencher};
use nmm::models::car_2r;
use nmm::runtime::nalgebra::{RealField, SVector};

fn main() {
    divan::main();
}

/// 64 configurations, cycled, so the branch predictor and caches see varied inputs.
fn inputs<T: RealField + Copy>() -> Vec<(SVector<T, 6>, SVector<T, 2>, SVector<T, 1>)> {
    inputs_of::<T, 6, 2, 1>()
}

/// 64 random (q, u_m, u_p) of any model's sizes, in [−1, 1].
fn inputs_of<T: RealField + Copy, const NQ: usize, const NM: usize, const MP: usize>(
) -> Vec<(SVector<T, NQ>, SVector<T, NM>, SVector<T, MP>)> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        nmm::runtime::nalgebra::convert::<f64, T>((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
    };
    (0..64)
        .map(|_| (SVector::from_fn(|_, _| next()), SVector::from_fn(|_, _| next()), SVector::from_fn(|_, _| next())))
        .collect()
}

macro_rules! bench_functions {
    ($scalar:ty, $group:ident) => {
        #[divan::bench_group]
        mod $group {
            use super::*;
            type T = $scalar;

            fn run<R>(bencher: Bencher, f: impl Fn(&SVector<T, 6>, &SVector<T, 2>, &SVector<T, 1>) -> R) {
                let xs = inputs::<T>();
                let mut i = 0;
                bencher.bench_local(|| {
                    i = (i + 1) & 63;
                    let (q, u_m, u_p) = &xs[i];
                    black_box(f(black_box(q), black_box(u_m), black_box(u_p)))
                });
            }

            const P: fn() -> car_2r::Params<T> = car_2r::Params::default;

            #[divan::bench(sample_size = 3200)]
            fn f(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::f(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn jm(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::jm(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn jp(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::jp(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn gp(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::gp(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn jbar(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::jbar(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn dgp_dphi(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::dgp_dphi(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn a(b: Bencher) {
                let p = P();
                run(b, |q, _, u_p| car_2r::a(q, u_p, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn b(b: Bencher) {
                let p = P();
                run(b, |q, u_m, u_p| car_2r::b(q, u_m, u_p, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn h(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::h(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn grad_h(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::grad_h(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn velocity_terms(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::velocity_terms(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn gradient_terms(b: Bencher) {
                let p = P();
                run(b, |q, _, _| car_2r::gradient_terms(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn acceleration_terms(b: Bencher) {
                let p = P();
                run(b, |q, u_m, u_p| car_2r::acceleration_terms(q, u_m, u_p, &p))
            }
        }
    };
}

bench_functions!(f64, car_2r_f64);
bench_functions!(f32, car_2r_f32);

/// The fused steps and the largest maps of the largest models, in f64.
macro_rules! bench_large {
    ($model:ident) => {
        #[divan::bench_group]
        mod $model {
            use super::*;
            use nmm::models::$model as m;

            fn run<R>(
                bencher: Bencher,
                f: impl Fn(&SVector<f64, { m::NQ }>, &SVector<f64, { m::NM }>, &SVector<f64, { m::MP }>) -> R,
            ) {
                let xs = inputs_of::<f64, { m::NQ }, { m::NM }, { m::MP }>();
                let mut i = 0;
                bencher.bench_local(|| {
                    i = (i + 1) & 63;
                    let (q, u_m, u_p) = &xs[i];
                    black_box(f(black_box(q), black_box(u_m), black_box(u_p)))
                });
            }

            #[divan::bench(sample_size = 3200)]
            fn jbar(b: Bencher) {
                let p = m::Params::default();
                run(b, |q, _, _| m::jbar(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn b(b: Bencher) {
                let p = m::Params::default();
                run(b, |q, u_m, u_p| m::b(q, u_m, u_p, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn gradient_terms(b: Bencher) {
                let p = m::Params::default();
                run(b, |q, _, _| m::gradient_terms(q, &p))
            }
            #[divan::bench(sample_size = 3200)]
            fn acceleration_terms(b: Bencher) {
                let p = m::Params::default();
                run(b, |q, u_m, u_p| m::acceleration_terms(q, u_m, u_p, &p))
            }
        }
    };
}

bench_large!(car_12r);
bench_large!(justin_7dof);
