//! Every generated function of every model of `models/`, with nmm's default trigonometry (the
//! batched kernel of `nmm_runtime::trig`) and with `Trig::Std` (the platform's `sin_cos`, one
//! call per angle), timed side by side in one interleaved run, in f64 and f32.
//!
//! `cargo run --release --manifest-path bench/trig/Cargo.toml [-- [--processes N] [--no-fma] MODEL...]`
//!
//! `nmm-bench-trig calls MODEL FUNCTION batched|std f64|f32 N` makes N calls (rounded up to
//! whole rounds of 2,000) of one function on one side, in the timed loop's code, and nothing
//! else, for callgrind (`bench/trig/instructions.sh` counts the instructions per call of both
//! sides).
//!
//! Each function gets 31 rounds of 2,000 calls per side on 64 cycled random inputs in [−1, 1],
//! the sides alternating which goes first, in each of three processes (`--processes N`) that
//! the program starts one after another: one process can find one side of a function 20–40 %
//! slower for its whole run (its layout of memory, or the machine's state then). It prints the
//! median over the processes of each side's median ns per call and of the per-round ratios'
//! median (batched / std), with each process's ratio, then each function's median ratio over
//! the models and the functions where the batched kernel is slower by more than the noise
//! (ratio above 1.05). `--no-fma` turns off the fused multiply–adds of the f32 kernel (the same
//! bits) to compare. Functions that compute no sine or cosine are the same code on both sides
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
            fn functions_of(model: &str, rows: &mut Vec<Row>);
        }
        impl Scalar for f64 {
            fn functions_of(model: &str, rows: &mut Vec<Row>) {
                $(if model == stringify!($model) { functions!(rows, $model, f64) })*
            }
        }
        impl Scalar for f32 {
            fn functions_of(model: &str, rows: &mut Vec<Row>) {
                $(if model == stringify!($model) { functions!(rows, $model, f32) })*
            }
        }
    };
}
include!(concat!(env!("OUT_DIR"), "/models.rs"));
include!(concat!(env!("OUT_DIR"), "/angle_free.rs"));

/// One function of one model over the processes: the medians of their medians, and each
/// process's ratio.
struct Summary {
    model: String,
    function: String,
    batched: f64,
    std: f64,
    ratio: f64,
    ratios: Vec<f64>,
}

/// One measured row: (model, function, batched ns, std ns, ratio).
type Measured = (String, String, f64, f64, f64);

/// The rows of one scalar gathered from several processes, each on its own layout of memory.
fn summaries(rows_by_process: &[Vec<Measured>]) -> Vec<Summary> {
    let mut out: Vec<Summary> = Vec::new();
    for rows in rows_by_process {
        for (model, function, _, _, ratio) in rows {
            match out.iter_mut().find(|s| &s.model == model && &s.function == function) {
                Some(s) => s.ratios.push(*ratio),
                None => out.push(Summary {
                    model: model.clone(),
                    function: function.clone(),
                    batched: f64::NAN,
                    std: f64::NAN,
                    ratio: f64::NAN,
                    ratios: vec![*ratio],
                }),
            }
        }
    }
    for s in &mut out {
        let column = |k: usize| {
            median(
                rows_by_process
                    .iter()
                    .filter_map(|rows| rows.iter().find(|r| r.0 == s.model && r.1 == s.function))
                    .map(|r| [r.2, r.3][k])
                    .collect(),
            )
        };
        (s.batched, s.std, s.ratio) = (column(0), column(1), median(s.ratios.clone()));
    }
    out
}

/// This process's rows of scalar `T`: (model, function, batched ns, std ns, ratio).
fn rows_here<T: Scalar>(only: &[String]) -> Vec<Measured> {
    measure::<T>(only)
        .into_iter()
        .map(|r| (r.model.to_string(), r.function.to_string(), r.batched, r.std, r.ratio))
        .collect()
}

fn report(scalar: &str, summaries: &[Summary], processes: usize) {
    println!(
        "\n{scalar}: ns per call, batched kernel (default) and Trig::Std: the median over {processes} process(es) of each one's median of {ROUNDS} interleaved rounds"
    );
    println!("{:<18} {:<24} {:>10} {:>10} {:>8}  each process's ratio", "model", "function", "batched", "std", "ratio");
    let angle_free = |r: &Summary| ANGLE_FREE.contains(&(r.model.as_str(), r.function.as_str()));
    for r in summaries {
        let same = if angle_free(r) { "  (no sin or cos: the same code)" } else { "" };
        let each: Vec<String> = r.ratios.iter().map(|v| format!("{v:.2}")).collect();
        println!(
            "{:<18} {:<24} {:>10.1} {:>10.1} {:>8.2}  {}{same}",
            r.model,
            r.function,
            r.batched,
            r.std,
            r.ratio,
            each.join(" ")
        );
    }
    let rows: Vec<&Summary> = summaries.iter().filter(|r| !angle_free(r)).collect();
    let mut functions: Vec<&str> = Vec::new();
    for r in &rows {
        if !functions.contains(&r.function.as_str()) {
            functions.push(&r.function);
        }
    }
    let by_function: Vec<String> = functions
        .iter()
        .map(|f| format!("{f} {:.2}", median(rows.iter().filter(|r| r.function == *f).map(|r| r.ratio).collect())))
        .collect();
    println!("{scalar}: median ratio of each function over the models: {}", by_function.join(", "));
    let slower: Vec<&&Summary> = rows.iter().filter(|r| r.ratio > 1.05).collect();
    let ratios: Vec<f64> = rows.iter().map(|r| r.ratio).collect();
    println!(
        "{scalar}: {} functions with sines or cosines; median ratio {:.2}; slower than Trig::Std by more than 5 %: {} of them: {}",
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

/// How many processes measure by default: one process can find one side of a function 20–40 %
/// slower for its whole run; the median of three is free of one such process.
const PROCESSES: usize = 3;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("calls") {
        std::process::exit(calls(&args[1..]));
    }
    let mut flag = |name: &str| args.iter().position(|a| a == name).map(|i| args.remove(i)).is_some();
    let (one, no_fma) = (flag("--one"), flag("--no-fma"));
    if no_fma {
        // The f32 kernel without fused multiply–adds, as before they came (the same bits).
        nmm_runtime::isa::set_fma(false);
    }
    let processes = match args.iter().position(|a| a == "--processes") {
        Some(i) => {
            let n = args.get(i + 1).and_then(|v| v.parse().ok()).filter(|&n: &usize| n > 0);
            let Some(n) = n else {
                eprintln!("usage: nmm-bench-trig [--processes N] [--no-fma] [MODEL...]");
                std::process::exit(2);
            };
            args.drain(i..i + 2);
            n
        }
        None => PROCESSES,
    };
    if one {
        // A child's rows, for the parent to gather.
        for (scalar, rows) in [("f64", rows_here::<f64>(&args)), ("f32", rows_here::<f32>(&args))] {
            for (m, f, b, s, r) in rows {
                println!("row {scalar} {m} {f} {b} {s} {r}");
            }
        }
        return;
    }
    println!("FMA in the f32 kernel: {}", if nmm_runtime::isa::fma() { "yes" } else { "no" });
    let mut by_scalar: [Vec<Vec<Measured>>; 2] = [Vec::new(), Vec::new()];
    for _ in 0..processes {
        let exe = std::env::current_exe().expect("the running program's path");
        let mut child = std::process::Command::new(exe);
        child.arg("--one").args(&args);
        if no_fma {
            child.arg("--no-fma");
        }
        let output = child.output().expect("the benchmark runs itself");
        assert!(output.status.success(), "a measuring process failed: {}", String::from_utf8_lossy(&output.stderr));
        let mut rows = [Vec::new(), Vec::new()];
        for line in String::from_utf8_lossy(&output.stdout).lines() {
            let v: Vec<&str> = line.split(' ').collect();
            if let ["row", scalar, m, f, b, s, r] = v[..] {
                let number = |t: &str| t.parse::<f64>().expect("a child's number");
                rows[usize::from(scalar == "f32")].push((
                    m.to_string(),
                    f.to_string(),
                    number(b),
                    number(s),
                    number(r),
                ));
            }
        }
        for (k, r) in rows.into_iter().enumerate() {
            by_scalar[k].push(r);
        }
    }
    for (k, scalar) in ["f64", "f32"].into_iter().enumerate() {
        report(scalar, &summaries(&by_scalar[k]), processes);
    }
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
