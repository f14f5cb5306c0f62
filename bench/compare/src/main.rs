//! Times nmm's generated functions for car_2r against CasADi's (SX → C, gcc -O3) on the same
//! random inputs, interleaved round by round, and checks that both compute the same values.

mod hand;

use std::hint::black_box;
use std::time::Instant;

use nmm::models::car_2r;
use nmm::runtime::nalgebra::{SVector, Vector2};
use nmm::runtime::{Desired, Dynamic, Gradient, Measure, Regularization, StepSize};

type CasadiInt = i64;
type Eval = unsafe extern "C" fn(*const *const f64, *mut *mut f64, *mut CasadiInt, *mut f64, i32) -> i32;
type Work = unsafe extern "C" fn(*mut CasadiInt, *mut CasadiInt, *mut CasadiInt, *mut CasadiInt) -> i32;

macro_rules! casadi {
    ($($name:ident, $work:ident;)*) => {
        extern "C" { $(fn $name(arg: *const *const f64, res: *mut *mut f64, iw: *mut CasadiInt, w: *mut f64, mem: i32) -> i32; fn $work(a: *mut CasadiInt, r: *mut CasadiInt, iw: *mut CasadiInt, w: *mut CasadiInt) -> i32;)* }
    };
}

casadi! {
    casadi_f, casadi_f_work;
    casadi_jbar, casadi_jbar_work;
    casadi_gp, casadi_gp_work;
    casadi_dgp_dphi, casadi_dgp_dphi_work;
    casadi_a, casadi_a_work;
    casadi_b, casadi_b_work;
    casadi_h, casadi_h_work;
    casadi_grad_h, casadi_grad_h_work;
    casadi_acceleration_terms, casadi_acceleration_terms_work;
    casadi_law10_step, casadi_law10_step_work;
    casadi_law8_step, casadi_law8_step_work;
}

/// One random input set, shared by both implementations.
struct Input {
    q: SVector<f64, 6>,
    u_m: SVector<f64, 2>,
    u_p: SVector<f64, 1>,
    /// t_d, ṫ_d, ẗ_d, F_P, F_D (2 each), D_m (2), D_p (1); law (8) takes F from F_P's place
    /// and α from D_p's.
    law: [f64; 13],
}

const P: [f64; 4] = [0.7, 0.4, 0.8, 0.5];

/// A CasADi function with its work buffers, callable like ours.
struct Casadi {
    eval: Eval,
    w: Vec<f64>,
    iw: Vec<CasadiInt>,
    out: Vec<Vec<f64>>,
    res: Vec<*mut f64>,
}

impl Casadi {
    fn new(eval: Eval, work: Work, outputs: &[usize]) -> Casadi {
        let (mut a, mut r, mut iw, mut w) = (0, 0, 0, 0);
        // SAFETY: CasADi's work-size query only writes the four integers.
        unsafe { work(&mut a, &mut r, &mut iw, &mut w) };
        let mut out: Vec<Vec<f64>> = outputs.iter().map(|&n| vec![0.0; n]).collect();
        // The result pointers are made once: the buffers never move.
        let res = out.iter_mut().map(|o| o.as_mut_ptr()).collect();
        Casadi { eval, w: vec![0.0; w as usize], iw: vec![0; iw as usize], out, res }
    }

    fn call(&mut self, x: &Input) -> f64 {
        let law = &x.law;
        let args: [*const f64; 11] = [
            x.q.as_ptr(),
            x.u_m.as_ptr(),
            x.u_p.as_ptr(),
            P.as_ptr(),
            law[0..].as_ptr(),
            law[2..].as_ptr(),
            law[4..].as_ptr(),
            law[6..].as_ptr(),
            law[8..].as_ptr(),
            law[10..].as_ptr(),
            law[12..].as_ptr(),
        ];
        // SAFETY: the argument and result pointers cover the sizes CasADi generated the
        // function for, and the work buffers have the sizes it asked for.
        unsafe { (self.eval)(args.as_ptr(), self.res.as_mut_ptr(), self.iw.as_mut_ptr(), self.w.as_mut_ptr(), 0) };
        self.out[0][0]
    }
}

fn inputs(n: usize) -> Vec<Input> {
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move |lo: f64, hi: f64| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
    };
    (0..n)
        .map(|_| Input {
            q: SVector::from_fn(|i, _| if i == 5 { next(-1.2, 1.2) } else { next(-3.0, 3.0) }),
            u_m: SVector::from_fn(|_, _| next(-1.0, 1.0)),
            u_p: SVector::from_fn(|_, _| next(0.1, 1.0)),
            law: [
                next(-2.0, 2.0),
                next(-2.0, 2.0),
                next(-0.5, 0.5),
                next(-0.5, 0.5),
                next(-0.1, 0.1),
                next(-0.1, 0.1),
                1.0,
                1.0,
                2.0,
                2.0,
                1.0,
                1.0,
                1.0,
            ],
        })
        .collect()
}

fn params() -> car_2r::Params<f64> {
    car_2r::Params { l: P[0], d: P[1], l1: P[2], l2: P[3] }
}

/// Median ns per call of each side and the median of per-round ratios, interleaved.
fn time(xs: &[Input], mut ours: impl FnMut(&Input) -> f64, mut theirs: impl FnMut(&Input) -> f64) -> (f64, f64, f64) {
    const ROUNDS: usize = 41;
    const CALLS: usize = 4096;
    let run = |f: &mut dyn FnMut(&Input) -> f64| {
        let start = Instant::now();
        let mut acc = 0.0;
        for k in 0..CALLS {
            acc += f(black_box(&xs[k % xs.len()]));
        }
        black_box(acc);
        start.elapsed().as_nanos() as f64 / CALLS as f64
    };
    for _ in 0..3 {
        run(&mut ours);
        run(&mut theirs);
    }
    let (mut a, mut b, mut r) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..ROUNDS {
        // Alternate which side goes first, so neither always runs on a warmer machine.
        let (x, y) = if round % 2 == 0 {
            let x = run(&mut ours);
            (x, run(&mut theirs))
        } else {
            let y = run(&mut theirs);
            (run(&mut ours), y)
        };
        a.push(x);
        b.push(y);
        r.push(x / y);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    (median(&mut a), median(&mut b), median(&mut r))
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale
}

/// Column-major entries, as CasADi stores matrices.
fn col_major<const R: usize, const C: usize>(m: &nmm::runtime::nalgebra::SMatrix<f64, R, C>) -> Vec<f64> {
    m.as_slice().to_vec()
}

fn main() {
    let xs = inputs(256);
    // NMM_AVX=off runs nmm's baseline code only (nmm_runtime::isa::set_avx): what AVX gives.
    if std::env::var("NMM_AVX").as_deref() == Ok("off") {
        nmm::runtime::isa::set_avx(false);
    }
    let k = params();
    let ops: serde_like::Ops = serde_like::read(&std::env::var("CASADI_OUT").unwrap_or_else(|_| "out".into()));
    let reg = Regularization::Filtering { epsilon: 1e-9, lambda_max: 1e-9 };
    // `--count nmm|casadi NAME N`: only N calls of one side of one pair, for callgrind
    // (run.sh --callgrind takes the difference of two such runs, so set-up cancels).
    let args: Vec<String> = std::env::args().skip(1).collect();
    let count: Option<(String, String, usize)> = match &args[..] {
        [flag, side, name, n] if flag == "--count" => Some((side.clone(), name.clone(), n.parse().expect("N calls"))),
        [] => None,
        _ => panic!("usage: nmm-compare [--count nmm|casadi|hand NAME N]"),
    };

    if count.is_none() {
        println!(
            "| function | nmm ops | CasADi ops | nmm ns | CasADi ns | hand ns | nmm/CasADi time | nmm/hand time | max rel. difference |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
    }
    let ours_ops =
        |name: &str| NMM_OPS.iter().find(|(n, _)| *n == name).map_or("-".to_string(), |(_, c)| c.to_string());

    macro_rules! pair {
        ($name:literal, $eval:ident, $work:ident, $outs:expr, |$x:ident| $ours:expr, |$o:ident| $flat:expr
         $(, hand: |$hx:ident| $hand:expr, |$ho:ident| $hflat:expr)?) => {{
            let mut c = Casadi::new($eval, $work, &$outs);
            if let Some((side, name, n)) = &count {
                if name == $name {
                    for k in 0..*n {
                        let $x = black_box(&xs[k % xs.len()]);
                        match side.as_str() {
                            "nmm" => drop(black_box(&$ours)),
                            "casadi" => drop(black_box(c.call($x))),
                            _ => {
                                $(let $hx = $x; let _ = black_box(&$hand);)?
                            }
                        }
                    }
                    return;
                }
            } else {
                let mut diff: f64 = 0.0;
                for $x in &xs {
                    let $o = $ours;
                    c.call($x);
                    diff = diff.max(max_rel(&$flat, &c.out.concat()));
                    $(let $hx = $x; let $ho = $hand; diff = diff.max(max_rel(&$hflat, &c.out.concat()));)?
                }
                // Time ours without the flattening (a heap copy): black_box(&o) makes the result
                // reach memory, as CasADi's writes into its output buffers do.
                let (a, b, r) = time(
                    &xs,
                    |$x| {
                        black_box(&$ours);
                        0.0
                    },
                    |x| c.call(x),
                );
                #[allow(unused_mut, unused_assignments)]
                let mut hand = ("-".to_string(), "-".to_string());
                $(
                    let (_, h, rh) = time(
                        &xs,
                        |$x| {
                            black_box(&$ours);
                            0.0
                        },
                        |$hx| {
                            black_box(&$hand);
                            0.0
                        },
                    );
                    hand = (format!("{h:.1}"), format!("{rh:.2}"));
                )?
                println!(
                    "| {} | {} | {} | {:.1} | {:.1} | {} | {:.2} | {} | {:.1e} |",
                    $name,
                    ours_ops($name),
                    ops.get(concat!("casadi_", $name)),
                    a,
                    b,
                    hand.0,
                    r,
                    hand.1,
                    diff
                );
            }
        }};
    }

    let hp = &P;
    pair!("f", casadi_f, casadi_f_work, [2], |x| car_2r::f(&x.q, &k), |o| o.as_slice().to_vec(),
        hand: |x| hand::f(&x.q, hp), |o| o.as_slice().to_vec());
    pair!("jbar", casadi_jbar, casadi_jbar_work, [6], |x| car_2r::jbar(&x.q, &k), |o| col_major(&o),
        hand: |x| hand::jbar(&x.q, hp), |o| col_major(&o));
    pair!("gp", casadi_gp, casadi_gp_work, [3], |x| car_2r::gp(&x.q, &k), |o| col_major(&o),
        hand: |x| hand::gp(&x.q, hp), |o| col_major(&o));
    pair!("dgp_dphi", casadi_dgp_dphi, casadi_dgp_dphi_work, [3], |x| car_2r::dgp_dphi(&x.q, &k), |o| col_major(&o[0]),
        hand: |x| hand::dgp_dphi(&x.q, hp), |o| col_major(&o));
    pair!("a", casadi_a, casadi_a_work, [8], |x| car_2r::a(&x.q, &x.u_p, &k), |o| col_major(&o),
        hand: |x| hand::a(&x.q, &x.u_p, hp), |o| col_major(&o));
    pair!("b", casadi_b, casadi_b_work, [2], |x| car_2r::b(&x.q, &x.u_m, &x.u_p, &k), |o| o.as_slice().to_vec(),
        hand: |x| hand::b(&x.q, &x.u_m, &x.u_p, hp), |o| o.as_slice().to_vec());
    pair!("h", casadi_h, casadi_h_work, [1], |x| car_2r::h(&x.q, &k), |o| vec![o],
        hand: |x| hand::h(&x.q, hp), |o| vec![o]);
    pair!("grad_h", casadi_grad_h, casadi_grad_h_work, [6], |x| car_2r::grad_h(&x.q, &k), |o| o.as_slice().to_vec(),
        hand: |x| hand::grad_h(&x.q, hp), |o| o.as_slice().to_vec());
    pair!(
        "acceleration_terms",
        casadi_acceleration_terms,
        casadi_acceleration_terms_work,
        [2, 4, 2, 2, 2],
        |x| car_2r::acceleration_terms(&x.q, &x.u_m, &x.u_p, &k),
        |o| [o.f.as_slice(), o.jm.as_slice(), o.jpgp.as_slice(), o.a_phi.as_slice(), o.b.as_slice()].concat(),
        hand: |x| hand::acceleration_terms(&x.q, &x.u_m, &x.u_p, hp),
        |o| [o.0.as_slice(), o.1.as_slice(), o.2.as_slice(), o.3.as_slice(), o.4.as_slice()].concat()
    );
    // The whole law (10) step. Ours runs the runtime's Dynamic::step (NaN checks, the Gram
    // eigen-decomposition for σ_min and filtering, here with thresholds so small that it never
    // engages, and the state update); CasADi's is the plain inverse A ᵀ(A Aᵀ)⁻¹.
    let model = car_2r::Model { params: k, ..Default::default() };
    pair!(
        "law10_step",
        casadi_law10_step,
        casadi_law10_step_work,
        [4],
        |x| {
            let mut law = Dynamic {
                kp: Vector2::new(x.law[6], x.law[7]),
                kd: Vector2::new(x.law[8], x.law[9]),
                dm: Vector2::new(x.law[10], x.law[11]),
                dp: SVector::from([x.law[12]]),
                regularization: reg,
                u_m: x.u_m,
                u_p: x.u_p,
            };
            let d = Desired {
                t: Vector2::new(x.law[0], x.law[1]),
                t_dot: Vector2::new(x.law[2], x.law[3]),
                t_ddot: Vector2::new(x.law[4], x.law[5]),
            };
            // dt = 1 makes the state change equal to (u̇_m, u̇_p).
            let c = law.step(&model, &x.q, &d, 1.0).unwrap_or_else(|_| nmm::runtime::Command::stop());
            (law.u_m - x.u_m, law.u_p - x.u_p, c.u_phi)
        },
        |o| [o.0.as_slice(), o.1.as_slice(), o.2.as_slice()].concat()
    );
    // The whole law (8) step: Gradient::step with the fused gradient terms, a constant step
    // size (law[12]) and the gain F (law[6..8]); CasADi's is the plain inverse J̄ᵀ(J̄ J̄ᵀ)⁻¹.
    pair!(
        "law8_step",
        casadi_law8_step,
        casadi_law8_step_work,
        [5],
        |x| {
            let law = Gradient {
                gain: Vector2::new(x.law[6], x.law[7]),
                step: StepSize::Constant(x.law[12]),
                regularization: reg,
                measure: Measure::Manipulability,
            };
            let d = Desired {
                t: Vector2::new(x.law[0], x.law[1]),
                t_dot: Vector2::new(x.law[2], x.law[3]),
                t_ddot: Vector2::new(x.law[4], x.law[5]),
            };
            let c = law.step(&model, &x.q, &d).unwrap_or_else(|_| nmm::runtime::Command::stop());
            (c.u_m, c.u_p, c.u_phi)
        },
        |o| [o.0.as_slice(), o.1.as_slice(), o.2.as_slice()].concat()
    );
}

/// nmm's counts under the same rule as CasADi's instruction count: every +, −, ×, ÷, unary
/// minus and math call, with sin_cos counted as two calls (sin and cos). From `nmm ops car_2r`.
const NMM_OPS: &[(&str, usize)] = &include!(concat!(env!("OUT_DIR"), "/nmm_ops.rs"));

mod serde_like {
    //! Reads the flat `{"name": count, ...}` JSON that casadi_model.py writes.
    pub struct Ops(Vec<(String, usize)>);

    impl Ops {
        pub fn get(&self, name: &str) -> String {
            self.0.iter().find(|(n, _)| n == name).map_or("-".to_string(), |(_, c)| c.to_string())
        }
    }

    pub fn read(dir: &str) -> Ops {
        let text = std::fs::read_to_string(format!("{dir}/casadi_car_2r_ops.json")).expect("run casadi_model.py first");
        Ops(text
            .trim_matches(|c| c == '{' || c == '}' || char::is_whitespace(c))
            .split(',')
            .filter_map(|kv| {
                let (k, v) = kv.split_once(':')?;
                Some((k.trim().trim_matches('"').to_string(), v.trim().parse().ok()?))
            })
            .collect())
    }
}
