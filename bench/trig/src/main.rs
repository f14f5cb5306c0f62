//! Every generated function of every model of `models/`, with nmm's default trigonometry (the
//! batched kernel of `nmm_runtime::trig`) and with `Trig::Std` (the platform's `sin_cos`, one
//! call per angle), timed side by side in one interleaved run, in f64 and f32.
//!
//! `cargo run --release --manifest-path bench/trig/Cargo.toml [-- MODEL...]`
//!
//! `nmm-bench-trig calls MODEL FUNCTION batched|std f64|f32 N` makes N calls (rounded up to
//! whole rounds of 2,000) of one function on one side, in the timed loop's code, and nothing
//! else, for callgrind (`bench/trig/instructions.sh` counts the instructions per call of both
//! sides).
//!
//! Each function gets 31 rounds of 2,000 calls per side on 64 cycled random inputs in [−1, 1],
//! the sides alternating which goes first; it prints the median ns per call of each side and
//! the median of the per-round ratios (batched / std), then each function's median ratio over
//! the models and the functions where the batched kernel is slower by more than the noise
//! (ratio above 1.05). Functions that compute no sine or cosine are the same code on both sides
//! (their ratio only shows where the linker placed them) and are left out of the summary.

use std::hint::black_box;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;
use std::time::Instant;

use nmm_runtime::nalgebra::{self, RealField, SVector};

#[allow(dead_code, clippy::all)]
mod batched {
    include!(concat!(env!("OUT_DIR"), "/batched/nmm_models.rs"));
}
#[allow(dead_code, clippy::all)]
mod std_trig {
    include!(concat!(env!("OUT_DIR"), "/std/nmm_models.rs"));
}

const ROUNDS: usize = 31;
const CALLS: usize = 2_000;

/// One function of one model: median ns per call of each side, median per-round ratio.
struct Row {
    model: &'static str,
    function: &'static str,
    batched: f64,
    std: f64,
    ratio: f64,
}

/// 64 random (q, u_m, u_p) of a model's sizes, in [−1, 1] (the same for both sides).
fn inputs<T: RealField + Copy, const NQ: usize, const NM: usize, const MP: usize>(
) -> Vec<(SVector<T, NQ>, SVector<T, NM>, SVector<T, MP>)> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        nalgebra::convert::<f64, T>((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
    };
    (0..64)
        .map(|_| (SVector::from_fn(|_, _| next()), SVector::from_fn(|_, _| next()), SVector::from_fn(|_, _| next())))
        .collect()
}

/// ns per call of `f` over `CALLS` calls on the cycled inputs.
fn time<R>(f: &mut impl FnMut(usize) -> R) -> f64 {
    let start = Instant::now();
    for i in 0..CALLS {
        black_box(f(black_box(i & 63)));
    }
    start.elapsed().as_secs_f64() * 1e9 / CALLS as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// What a run does: time every function on both sides, or call one function on one side.
enum Mode {
    Time,
    Calls { model: String, function: String, std: bool, calls: usize },
}

static MODE: OnceLock<Mode> = OnceLock::new();
/// Whether `Mode::Calls` found its function.
static CALLED: AtomicBool = AtomicBool::new(false);

/// One function of one model on both sides: timed side by side (`Mode::Time`), or, where it is
/// the one `Mode::Calls` names, called on its side that many times (and no row).
fn pair<A, B>(
    model: &str,
    function: &str,
    mut batched: impl FnMut(usize) -> A,
    mut std: impl FnMut(usize) -> B,
) -> Option<(f64, f64, f64)> {
    match MODE.get_or_init(|| Mode::Time) {
        Mode::Time => Some(side_by_side(batched, std)),
        Mode::Calls { model: m, function: f, std: on_std, calls } => {
            if m == model && f == function {
                CALLED.store(true, Ordering::Relaxed);
                // Through `time`, so that callgrind counts the very code the timings run.
                for _ in 0..calls.div_ceil(CALLS) {
                    if *on_std {
                        time(&mut std);
                    } else {
                        time(&mut batched);
                    }
                }
            }
            None
        }
    }
}

/// Both sides, interleaved: (batched ns, std ns, median ratio).
fn side_by_side<A, B>(mut batched: impl FnMut(usize) -> A, mut std: impl FnMut(usize) -> B) -> (f64, f64, f64) {
    time(&mut batched);
    time(&mut std);
    let (mut a, mut b, mut r) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..ROUNDS {
        let (ta, tb) = if round % 2 == 0 {
            let ta = time(&mut batched);
            (ta, time(&mut std))
        } else {
            let tb = time(&mut std);
            (time(&mut batched), tb)
        };
        a.push(ta);
        b.push(tb);
        r.push(ta / tb);
    }
    (median(a), median(b), median(r))
}

/// The functions of the configuration alone, both sides (`a` and `s` are the two modules).
macro_rules! q_only {
    ($add:ident, $xs:ident, $pa:ident, $ps:ident; $($f:ident),*) => {$(
        $add!(stringify!($f), |i| a::$f(&$xs[i].0, &$pa), |i| s::$f(&$xs[i].0, &$ps));
    )*};
}

/// Every function of one model in scalar `$T`, both sides, into `$rows`.
macro_rules! functions {
    ($rows:ident, $model:ident, $T:ty) => {{
        use crate::batched::$model as a;
        use crate::std_trig::$model as s;
        let (pa, ps) = (a::Params::<$T>::default(), s::Params::<$T>::default());
        let xs = inputs::<$T, { a::NQ }, { a::NM }, { a::MP }>();
        let model = stringify!($model);
        macro_rules! add {
            ($function:expr, $batched:expr, $std:expr) => {
                if let Some((batched, std, ratio)) = pair(model, $function, $batched, $std) {
                    $rows.push(Row { model, function: $function, batched, std, ratio })
                }
            };
        }
        q_only!(add, xs, pa, ps; f, jm, jp, gp, jbar, dgp_dphi, h, grad_h, h_bounded, grad_h_bounded);
        q_only!(add, xs, pa, ps; velocity_terms, gradient_terms, bounded_gradient_terms);
        add!("a", |i| a::a(&xs[i].0, &xs[i].2, &pa), |i| s::a(&xs[i].0, &xs[i].2, &ps));
        add!("b", |i| a::b(&xs[i].0, &xs[i].1, &xs[i].2, &pa), |i| s::b(&xs[i].0, &xs[i].1, &xs[i].2, &ps));
        add!(
            "acceleration_terms",
            |i| a::acceleration_terms(&xs[i].0, &xs[i].1, &xs[i].2, &pa),
            |i| s::acceleration_terms(&xs[i].0, &xs[i].1, &xs[i].2, &ps)
        );
        add!("wheel_speeds", |i| a::wheel_speeds(&xs[i].0, &xs[i].2, &pa), |i| s::wheel_speeds(&xs[i].0, &xs[i].2, &ps));
    }};
}

/// `every_model!(a, b, ...)` (written by build.rs): `measure`, over the models named.
macro_rules! every_model {
    ($($model:ident),*) => {
        fn measure<T: Scalar>(only: &[String]) -> Vec<Row> {
            let mut rows = Vec::new();
            $(
                if only.is_empty() || only.iter().any(|m| m == stringify!($model)) {
                    T::functions_of(stringify!($model), &mut rows);
                }
            )*
            rows
        }

        /// f64 or f32: which instantiation of each model's functions to time.
        trait Scalar {
            const NAME: &'static str;
            fn functions_of(model: &str, rows: &mut Vec<Row>);
        }
        impl Scalar for f64 {
            const NAME: &'static str = "f64";
            fn functions_of(model: &str, rows: &mut Vec<Row>) {
                $(if model == stringify!($model) { functions!(rows, $model, f64) })*
            }
        }
        impl Scalar for f32 {
            const NAME: &'static str = "f32";
            fn functions_of(model: &str, rows: &mut Vec<Row>) {
                $(if model == stringify!($model) { functions!(rows, $model, f32) })*
            }
        }
    };
}
include!(concat!(env!("OUT_DIR"), "/models.rs"));
include!(concat!(env!("OUT_DIR"), "/angle_free.rs"));

fn report<T: Scalar>(only: &[String]) {
    let rows = measure::<T>(only);
    println!(
        "\n{}: ns per call, batched kernel (default) and Trig::Std, median of {ROUNDS} interleaved rounds",
        T::NAME
    );
    println!("{:<18} {:<24} {:>10} {:>10} {:>8}", "model", "function", "batched", "std", "ratio");
    for r in &rows {
        let same = if ANGLE_FREE.contains(&(r.model, r.function)) { "  (no sin or cos: the same code)" } else { "" };
        println!("{:<18} {:<24} {:>10.1} {:>10.1} {:>8.2}{same}", r.model, r.function, r.batched, r.std, r.ratio);
    }
    let rows: Vec<&Row> = rows.iter().filter(|r| !ANGLE_FREE.contains(&(r.model, r.function))).collect();
    let mut functions: Vec<&str> = Vec::new();
    for r in &rows {
        if !functions.contains(&r.function) {
            functions.push(r.function);
        }
    }
    let by_function: Vec<String> = functions
        .iter()
        .map(|f| format!("{f} {:.2}", median(rows.iter().filter(|r| r.function == *f).map(|r| r.ratio).collect())))
        .collect();
    println!("{}: median ratio of each function over the models: {}", T::NAME, by_function.join(", "));
    let slower: Vec<&&Row> = rows.iter().filter(|r| r.ratio > 1.05).collect();
    let ratios: Vec<f64> = rows.iter().map(|r| r.ratio).collect();
    println!(
        "{}: {} functions with sines or cosines; median ratio {:.2}; slower than Trig::Std by more than 5 %: {} of them: {}",
        T::NAME,
        rows.len(),
        median(ratios),
        slower.len(),
        if slower.is_empty() {
            "none".to_string()
        } else {
            slower.iter().map(|r| format!("{} {} {:.2}", r.model, r.function, r.ratio)).collect::<Vec<_>>().join(", ")
        }
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("calls") {
        std::process::exit(calls(&args[1..]));
    }
    report::<f64>(&args);
    report::<f32>(&args);
}

/// `calls MODEL FUNCTION batched|std f64|f32 N`: the exit status.
fn calls(args: &[String]) -> i32 {
    let usage = "usage: nmm-bench-trig calls MODEL FUNCTION batched|std f64|f32 N";
    let [model, function, side, scalar, n] = args else {
        eprintln!("{usage}");
        return 2;
    };
    let (Some(std), Ok(calls)) = (
        match side.as_str() {
            "batched" => Some(false),
            "std" => Some(true),
            _ => None,
        },
        n.parse(),
    ) else {
        eprintln!("{usage}");
        return 2;
    };
    let _ = MODE.set(Mode::Calls { model: model.clone(), function: function.clone(), std, calls });
    let only = std::slice::from_ref(model);
    match scalar.as_str() {
        "f64" => drop(measure::<f64>(only)),
        "f32" => drop(measure::<f32>(only)),
        _ => {
            eprintln!("{usage}");
            return 2;
        }
    }
    if CALLED.load(Ordering::Relaxed) {
        0
    } else {
        eprintln!("nmm-bench-trig: no function `{function}` of a model `{model}`");
        1
    }
}
