//! nmm's side of bench/pinocchio (run.sh): `velocity_terms` of panda_car or ur5_car (the tool's
//! pose as position and rotation vector, the world-aligned 6 × μ_m arm Jacobian J_m and the
//! base's column J_p G_p, in one pass), with the same modes as Pinocchio's side (bench.cpp):
//!
//!   nmm-bench-pinocchio ROBOT values FILE    f (6), J_m (row by row), J_p G_p (6) per line
//!   nmm-bench-pinocchio ROBOT time N         median ns per call over 41 rounds of N calls
//!   nmm-bench-pinocchio ROBOT calls N [f]    N calls (of velocity_terms, or of f alone)
//!
//! ROBOT is `panda` (models/panda_car.json) or `ur5` (models/ur5_car.json).

use std::hint::black_box;
use std::time::Instant;

#[allow(dead_code, clippy::all)]
mod models {
    include!(concat!(env!("OUT_DIR"), "/nmm_models.rs"));
}

/// The same 64 configurations as Pinocchio's side: a xorshift stream in [−1, 1].
fn random_configurations(n: usize) -> Vec<Vec<f64>> {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    (0..64)
        .map(|_| {
            (0..n)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
                })
                .collect()
        })
        .collect()
}

/// Median ns per call of `call` over 41 rounds of `n` calls, after one warm-up round.
fn median_ns(n: usize, mut call: impl FnMut(usize)) -> f64 {
    let mut round = || {
        let start = Instant::now();
        for k in 0..n {
            call(k);
        }
        start.elapsed().as_secs_f64() * 1e9 / n as f64
    };
    round();
    let mut t: Vec<f64> = (0..41).map(|_| round()).collect();
    t.sort_by(f64::total_cmp);
    t[20]
}

/// One robot's modes, for the generated module `$m`.
macro_rules! robot {
    ($m:ident, $args:expr) => {{
        use models::$m;
        type Q = nmm_runtime::nalgebra::SVector<f64, { $m::NQ }>;
        let args: &[String] = $args;
        let params = $m::Params::default();
        let number = |s: Option<&String>| s.and_then(|s| s.parse::<usize>().ok()).ok_or("expected a number");
        let qs: Vec<Q> = random_configurations($m::NQ).iter().map(|q| Q::from_column_slice(q)).collect();
        match args.first().map(String::as_str) {
            Some("values") => {
                let file = args.get(1).ok_or("values FILE")?;
                let text = std::fs::read_to_string(file).map_err(|e| format!("{file}: {e}"))?;
                let numbers: Vec<f64> = text
                    .split_whitespace()
                    .map(|w| w.parse().map_err(|_| format!("{file}: `{w}`")))
                    .collect::<Result<_, _>>()?;
                for q in numbers.chunks_exact($m::NQ) {
                    let v = $m::velocity_terms(&Q::from_column_slice(q), &params);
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
                // The result by reference: black_box of the 432-byte value itself copied it
                // (memcpy, 76 instructions per call that were the harness's, not nmm's).
                let ns = median_ns(n, |k| {
                    black_box(&$m::velocity_terms(black_box(&qs[k & 63]), &params));
                });
                println!("nmm velocity_terms {ns:.1} ns");
            }
            Some("calls") => {
                let n = number(args.get(1))?;
                match args.get(2).map(String::as_str) {
                    None | Some("velocity_terms") => {
                        for k in 0..n {
                            black_box(&$m::velocity_terms(black_box(&qs[k & 63]), &params));
                        }
                    }
                    // `f` alone, to set its instructions against its operation count.
                    Some("f") => {
                        for k in 0..n {
                            black_box(&$m::f(black_box(&qs[k & 63]), &params));
                        }
                    }
                    Some(other) => return Err(format!("calls N [velocity_terms | f]: not `{other}`")),
                }
            }
            _ => return Err("usage: nmm-bench-pinocchio panda|ur5 values FILE | time N | calls N [f]".into()),
        }
    }};
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("panda") => robot!(panda_car, &args[1..]),
        Some("ur5") => robot!(ur5_car, &args[1..]),
        _ => return Err("the first argument names the robot: panda or ur5".into()),
    }
    Ok(())
}
