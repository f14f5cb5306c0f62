//! The interpreter against the generated code it stands in for: the fused law-(10) terms of
//! car_2r and justin_7dof, and a whole 30 s law-(10) scenario of car_2r.
//! `cargo bench --bench interpreter`.

use divan::{black_box, Bencher};
use nmm::interpret::Interpreted;
use nmm::models::{car_2r, justin_7dof};
use nmm::registry::Scalar;

fn main() {
    divan::main();
}

fn load(file: &str) -> Interpreted {
    Interpreted::load(std::path::Path::new(file)).unwrap()
}

#[divan::bench(sample_size = 3200)]
fn car_2r_acceleration_terms_generated(b: Bencher) {
    let (p, q, u_m, u_p) = (car_2r::Params::<f64>::default(), [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [0.1, 0.2], [0.3]);
    let (q, u_m, u_p) = (q.into(), u_m.into(), u_p.into());
    b.bench_local(|| black_box(car_2r::acceleration_terms(black_box(&q), black_box(&u_m), black_box(&u_p), &p)));
}

#[divan::bench(sample_size = 3200)]
fn car_2r_acceleration_terms_interpreted(b: Bencher) {
    let m = load("models/car_2r.json");
    let (q, u_m, u_p) = ([0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [0.1, 0.2], [0.3]);
    b.bench_local(|| black_box(m.call("acceleration_terms", black_box(&q), black_box(&u_m), black_box(&u_p))));
}

#[divan::bench(sample_size = 320)]
fn justin_7dof_acceleration_terms_generated(b: Bencher) {
    let p = justin_7dof::Params::<f64>::default();
    let q = nmm::runtime::nalgebra::SVector::<f64, 12>::from_fn(|i, _| 0.1 * i as f64);
    let (u_m, u_p) = (nmm::runtime::nalgebra::SVector::<f64, 7>::repeat(0.2), [0.3].into());
    b.bench_local(|| black_box(justin_7dof::acceleration_terms(black_box(&q), black_box(&u_m), black_box(&u_p), &p)));
}

#[divan::bench(sample_size = 320)]
fn justin_7dof_acceleration_terms_interpreted(b: Bencher) {
    let m = load("models/justin_7dof.json");
    let q: Vec<f64> = (0..12).map(|i| 0.1 * i as f64).collect();
    let (u_m, u_p) = ([0.2; 7], [0.3]);
    b.bench_local(|| black_box(m.call("acceleration_terms", black_box(&q), black_box(&u_m), black_box(&u_p))));
}

fn paper_law10() -> nmm::scenario::Scenario {
    let text = std::fs::read_to_string("scenarios/paper_law10.json").unwrap();
    nmm::scenario::parse("scenarios/paper_law10.json", &text).unwrap()
}

#[divan::bench(sample_count = 10)]
fn paper_law10_30s_generated(b: Bencher) {
    let (s, e) = (paper_law10(), nmm::registry::find("car_2r").unwrap());
    b.bench_local(|| black_box(nmm::sim::run(e, &s, Scalar::F64).unwrap()));
}

#[divan::bench(sample_count = 10)]
fn paper_law10_30s_interpreted(b: Bencher) {
    let (s, m) = (paper_law10(), load("models/car_2r.json"));
    b.bench_local(|| black_box(nmm::sim::run(&m, &s, Scalar::F64).unwrap()));
}
