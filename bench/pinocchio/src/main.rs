//! nmm's side of bench/pinocchio (run.sh): panda_car's `velocity_terms` (the tool's pose as
//! position and rotation vector, the world-aligned 6 × 7 arm Jacobian J_m and the base's column
//! J_p G_p, in one pass), with the same modes as Pinocchio's side (bench.cpp):
//!
//!   nmm-bench-pinocchio values FILE    f (6), J_m (6 × 7, row by row), J_p G_p (6) per line
//!   nmm-bench-pinocchio time N         median ns per call over 41 rounds of N calls
//!   nmm-bench-pinocchio calls N [f]    N calls (of velocity_terms, or of f alone), for callgrind

use std::hint::black_box;
use std::time::Instant;

use nmm_runtime::nalgebra::SVector;

#[allow(dead_code, clippy::all)]
mod models {
    include!(concat!(env!("OUT_DIR"), "/nmm_models.rs"));
}
use models::panda_car;

type Q = SVector<f64, { panda_car::NQ }>;

/// The same 64 configurations as Pinocchio's side: a xorshift stream in [−1, 1].
fn random_configurations() -> Vec<Q> {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    (0..64)
        .map(|_| {
            Q::from_fn(|_, _| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
        })
        .collect()
}

fn run(qs: &[Q], params: &panda_car::Params<f64>, calls: usize) {
    for k in 0..calls {
        black_box(panda_car::velocity_terms(black_box(&qs[k & 63]), params));
    }
}

/// `f` alone, to set its instructions against its operation count.
fn run_f(qs: &[Q], params: &panda_car::Params<f64>, calls: usize) {
    for k in 0..calls {
        black_box(panda_car::f(black_box(&qs[k & 63]), params));
    }
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let params = panda_car::Params::default();
    let number = |s: Option<&String>| s.and_then(|s| s.parse::<usize>().ok()).ok_or("expected a number");
    match args.first().map(String::as_str) {
        Some("values") => {
            let file = args.get(1).ok_or("values FILE")?;
            let text = std::fs::read_to_string(file).map_err(|e| format!("{file}: {e}"))?;
            let numbers: Vec<f64> = text
                .split_whitespace()
                .map(|w| w.parse().map_err(|_| format!("{file}: `{w}`")))
                .collect::<Result<_, _>>()?;
            for q in numbers.chunks_exact(panda_car::NQ) {
                let v = panda_car::velocity_terms(&Q::from_column_slice(q), &params);
                let mut line: Vec<f64> = v.f.iter().copied().collect();
                for i in 0..6 {
                    line.extend(v.jm.row(i).iter());
                }
                line.extend(v.jpgp.iter());
                println!("{}", line.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(" "));
            }
        }
        Some("time") => {
            let n = number(args.get(1))?;
            let qs = random_configurations();
            run(&qs, &params, n);
            let mut t: Vec<f64> = (0..41)
                .map(|_| {
                    let start = Instant::now();
                    run(&qs, &params, n);
                    start.elapsed().as_secs_f64() * 1e9 / n as f64
                })
                .collect();
            t.sort_by(f64::total_cmp);
            println!("nmm velocity_terms {:.1} ns", t[20]);
        }
        Some("calls") => match args.get(2).map(String::as_str) {
            None | Some("velocity_terms") => run(&random_configurations(), &params, number(args.get(1))?),
            Some("f") => run_f(&random_configurations(), &params, number(args.get(1))?),
            Some(other) => return Err(format!("calls N [velocity_terms | f]: not `{other}`")),
        },
        _ => return Err("usage: nmm-bench-pinocchio values FILE | time N | calls N [f]".into()),
    }
    Ok(())
}
