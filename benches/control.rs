//! Each law's control step on car_2r, law (10)'s on panda_car (a spatial pose, σ_t = 6), and
//! a whole 30 s paper scenario at 1 kHz.
//! `cargo bench --bench control`.

use divan::{black_box, Bencher};
use nmm::models::car_2r::Model;
use nmm::runtime::nalgebra::{RealField, SVector, Vector2, U1, U2};
use nmm::runtime::{Desired, Dynamic, Gradient, Pseudoinverse, Regularization, StepSize};

fn main() {
    divan::main();
}

const REG: Regularization<f64> = Regularization::Filtering { epsilon: 0.2, lambda_max: 0.2 };

fn configurations() -> Vec<SVector<f64, 6>> {
    (0..64).map(|k| SVector::from_fn(|i, _| ((k * 7 + i * 3) as f64 * 0.37).sin())).collect()
}

fn desired() -> Desired<f64, U2> {
    Desired { t: Vector2::new(1.0, -1.0), t_dot: Vector2::new(0.1, 0.2), t_ddot: Vector2::new(0.0, 0.01) }
}

#[divan::bench(sample_size = 3200)]
fn law5_step(b: Bencher) {
    let (model, qs, d) = (Model::<f64>::default(), configurations(), desired());
    let law = Pseudoinverse { gain: Vector2::repeat(0.5), regularization: REG };
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) & 63;
        black_box(law.step(&model, black_box(&qs[i]), &d))
    });
}

#[divan::bench(sample_size = 3200)]
fn law8_step(b: Bencher) {
    let (model, qs, d) = (Model::<f64>::default(), configurations(), desired());
    let law = Gradient {
        gain: Vector2::repeat(0.5),
        step: StepSize::Constant(1.0),
        regularization: REG,
        measure: Default::default(),
    };
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) & 63;
        black_box(law.step(&model, black_box(&qs[i]), &d))
    });
}

#[divan::bench(sample_size = 3200)]
fn law8_line_search_step(b: Bencher) {
    let (model, qs, d) = (Model::<f64>::default(), configurations(), desired());
    // As scenarios/paper_law8_line_search.json: α ∈ {1, 0.5, 0.25}, H predicted 0.5 s ahead.
    let step = StepSize::LineSearch { max: 1.0, shrink: 0.5, tries: 3, horizon: 0.5, sufficient: 0.5 };
    let law = Gradient { gain: Vector2::repeat(0.5), step, regularization: REG, measure: Default::default() };
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) & 63;
        black_box(law.step(&model, black_box(&qs[i]), &d))
    });
}

/// Law (10) with the paper's gains and a fixed state (u_m, u_p) away from zero.
fn paper_law10<T: RealField + Copy>() -> Dynamic<T, U2, U2, U1> {
    let c = |x: f64| nmm::runtime::nalgebra::convert::<f64, T>(x);
    Dynamic {
        kp: Vector2::repeat(c(1.0)),
        kd: Vector2::repeat(c(2.0)),
        dm: Vector2::repeat(c(1.0)),
        dp: SVector::repeat(c(1.0)),
        regularization: Regularization::Filtering { epsilon: c(0.2), lambda_max: c(0.2) },
        u_m: Vector2::new(c(0.1), c(-0.2)),
        u_p: SVector::repeat(c(0.3)),
    }
}

fn bench_law10<T: RealField + Copy>(b: Bencher) {
    let model = Model::<T>::default();
    let qs: Vec<SVector<T, 6>> = configurations().iter().map(|q| q.cast()).collect();
    let d = Desired { t: desired().t.cast(), t_dot: desired().t_dot.cast(), t_ddot: desired().t_ddot.cast() };
    let (start, mut law) = (paper_law10::<T>(), paper_law10::<T>());
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) & 63;
        let r = law.step(&model, black_box(&qs[i]), &d, nmm::runtime::nalgebra::convert(1e-3));
        // Keep the state from drifting over millions of iterations.
        (law.u_m, law.u_p) = (start.u_m, start.u_p);
        black_box(r)
    });
}

#[divan::bench(sample_size = 3200)]
fn law10_step(b: Bencher) {
    bench_law10::<f64>(b);
}

#[divan::bench(sample_size = 3200)]
fn law10_step_f32(b: Bencher) {
    bench_law10::<f32>(b);
}

/// Law (10) on panda_car: seven joints and the car (ν_q = 11), the tool's full pose (σ_t = 6),
/// so the step inverts a 6 × 6 Gram matrix.
#[divan::bench(sample_size = 320)]
fn law10_step_panda_car(b: Bencher) {
    use nmm::models::panda_car;
    let model = panda_car::Model::<f64>::default();
    let qs: Vec<SVector<f64, 11>> =
        (0..64).map(|k| SVector::from_fn(|i, _| ((k * 7 + i * 3) as f64 * 0.37).sin())).collect();
    let t = panda_car::f(&qs[0], &model.params);
    let d = Desired { t, t_dot: SVector::repeat(0.05), t_ddot: SVector::zeros() };
    let start = Dynamic {
        kp: SVector::<f64, 6>::repeat(1.0),
        kd: SVector::repeat(2.0),
        dm: SVector::<f64, 7>::repeat(1.0),
        dp: SVector::repeat(1.0),
        regularization: REG,
        u_m: SVector::repeat(0.1),
        u_p: SVector::repeat(0.3),
    };
    let mut law = start;
    let mut i = 0;
    b.bench_local(|| {
        i = (i + 1) & 63;
        let r = law.step(&model, black_box(&qs[i]), &d, 1e-3);
        (law.u_m, law.u_p) = (start.u_m, start.u_p);
        black_box(r)
    });
}

/// The paper's law (10) scenario: 30,001 steps with RK4 and logging, as `nmm run` does it.
#[divan::bench(sample_count = 10)]
fn paper_law10_scenario_30s_at_1khz(b: Bencher) {
    let file = "scenarios/paper_law10.json";
    let s = nmm::scenario::parse(file, &std::fs::read_to_string(file).unwrap()).unwrap();
    let e = nmm::registry::find(&s.model).unwrap();
    b.bench_local(|| black_box(nmm::sim::run(e, &s, nmm::registry::Scalar::F64).unwrap()));
}

/// The same 30 s run without the log: law (10) and RK4 only.
#[divan::bench(sample_count = 10)]
fn law10_30s_at_1khz_without_log(b: Bencher) {
    let model = Model::<f64>::default();
    let line = nmm::runtime::Line {
        start: Vector2::new(1.0, -1.0),
        end: Vector2::new(-2.0, 4.2),
        accel_time: 11.0,
        coast_time: 4.0,
    };
    b.bench_local(|| {
        let mut law = paper_law10::<f64>();
        (law.u_m, law.u_p) = (Vector2::zeros(), SVector::zeros());
        let mut q = SVector::<f64, 6>::zeros();
        for k in 0..=30_000 {
            let t = k as f64 * 1e-3;
            let c = law.step(&model, &q, &nmm::runtime::Trajectory::at(&line, t), 1e-3).unwrap();
            q = nmm::sim::advance(&model, &q, &c, 1e-3);
        }
        black_box(q)
    });
}
