//! Compares the emulated firmware's runs with the same cases run here.
//!
//! `firmware-host m4f|m7 DIR`: DIR holds QEMU's output (`chip.out`, the lines the firmware
//! printed) and one `<case>.trace` per case. Each case is run on this machine with the
//! firmware's own loop (`firmware::run`) in the same scalar; every value of every step is
//! compared with the chip's bit for bit. Prints, per case, the largest difference per
//! quantity (absolute and in units in the last place) and the chip's measured cost; exits
//! with status 1 on any difference, a missing or short trace, or a case the chip did not
//! report.
use std::collections::BTreeMap;
use std::process::ExitCode;

use firmware::{Case, Quantity, Wire};
use nmm::runtime::closed_loop::{Applied, ClosedLoop, Controller};
use nmm::runtime::nalgebra::{Const, SVector, U1};
use nmm::runtime::{Desired, Kinematics, Trajectory};

/// A scalar read back from a trace.
trait Bits: Wire + Into<f64> {
    fn from_le(bytes: &[u8]) -> Self;
    /// The value's position on the line of representable values, for distances in ulps.
    fn ordinal(self) -> i64;
}

impl Bits for f32 {
    fn from_le(b: &[u8]) -> Self {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
    fn ordinal(self) -> i64 {
        let i = self.to_bits() as i32;
        i64::from(if i < 0 { i32::MIN - i } else { i })
    }
}

impl Bits for f64 {
    fn from_le(b: &[u8]) -> Self {
        f64::from_le_bytes(b[..8].try_into().unwrap_or([0; 8]))
    }
    fn ordinal(self) -> i64 {
        let i = self.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    }
}

/// Largest difference of one quantity over a run.
#[derive(Default)]
struct Worst {
    absolute: f64,
    ulps: i64,
    values: u64,
    differing: u64,
}

/// The case run here, compared with the chip's trace.
fn compare<L, T, M, Tr, const NQ: usize, const NT: usize, const NM: usize, const NP: usize, const NPHI: usize>(
    model: &M,
    robot: &mut ClosedLoop<L, T, Const<NQ>, Const<NT>, Const<NM>, U1, Const<NPHI>>,
    trajectory: &Tr,
    chip: &[u8],
) -> Result<BTreeMap<&'static str, Worst>, String>
where
    L: Controller<T, Const<NT>, Const<NM>, U1>,
    T: Bits,
    M: Kinematics<T, Const<NQ>, Const<NT>, Const<NM>, Const<NP>, Const<NPHI>, U1>
        + firmware::Motors<T, NQ, NT, NM, NPHI>,
    Tr: Trajectory<T, Const<NT>>,
{
    let mut worst: BTreeMap<&'static str, Worst> = BTreeMap::new();
    let mut at = 0usize;
    let mut short = false;
    let control = |r: &mut ClosedLoop<L, T, Const<NQ>, Const<NT>, Const<NM>, U1, Const<NPHI>>,
                   m: &M,
                   d: &Desired<T, Const<NT>>| r.control(m, d);
    let record = |q: &SVector<T, NQ>, a: &Applied<T, Const<NT>, Const<NM>, U1, Const<NPHI>>| {
        firmware::record(model, q, a, |quantity, here| {
            let Some(bytes) = chip.get(at..at + T::BYTES) else {
                short = true;
                return;
            };
            at += T::BYTES;
            let there = T::from_le(bytes);
            let w = worst.entry(name(quantity)).or_default();
            w.values += 1;
            let mut mine = [0u8; 8];
            here.put(&mut mine);
            if mine[..T::BYTES] == *bytes {
                return;
            }
            w.differing += 1;
            let (h, t): (f64, f64) = (here.into(), there.into());
            w.absolute = w.absolute.max((h - t).abs());
            w.ulps = w.ulps.max((here.ordinal() - there.ordinal()).abs());
        })
    };
    let failed = firmware::run(model, robot, trajectory, firmware::STEPS, control, record);
    if failed.is_none() {
        return Err("law (10) could not be initialised on the host".into());
    }
    if short || at != chip.len() {
        return Err(format!("the chip's trace holds {} bytes, the host's run {at}", chip.len()));
    }
    Ok(worst)
}

fn name(q: Quantity) -> &'static str {
    match q {
        Quantity::Configuration => "q",
        Quantity::Input => "u",
        Quantity::Error => "e",
        Quantity::Failed => "failed",
        Quantity::Motor => "motors",
    }
}

/// What the chip printed for a case: `case NAME key value key value …`.
fn chip_line<'a>(out: &'a str, case: &str) -> Option<BTreeMap<&'a str, &'a str>> {
    out.lines().find_map(|line| {
        let mut words = line.split_whitespace();
        (words.next() == Some("case") && words.next() == Some(case)).then(|| {
            let rest: Vec<&str> = words.collect();
            rest.chunks(2).filter(|kv| kv.len() == 2).map(|kv| (kv[0], kv[1])).collect()
        })
    })
}

fn check(case: &Case, dir: &std::path::Path, out: &str) -> Result<(), String> {
    let trace = dir.join(format!("{}.trace", case.name));
    let chip = std::fs::read(&trace).map_err(|e| format!("{}: {e}", trace.display()))?;
    let worst = if case.model == "car_2r" {
        firmware::with_car_case!(case, f32, |model, robot, line| compare(&model, &mut robot, &line, &chip))?
    } else if case.model == "ackermann_2r" {
        let (model, mut robot, line) = firmware::ackermann::<_, f32>(firmware::dynamic(), case.limited);
        compare(&model, &mut robot, &line, &chip)?
    } else {
        let (model, mut robot, line) = firmware::justin::<_, f64>(firmware::dynamic(), case.limited);
        compare(&model, &mut robot, &line, &chip)?
    };
    let line = chip_line(out, case.name).ok_or("the chip printed no line for it")?;
    let get = |k: &str| line.get(k).copied().unwrap_or("?");
    let differing: u64 = worst.values().map(|w| w.differing).sum();
    let values: u64 = worst.values().map(|w| w.values).sum();
    let per: Vec<String> = worst.iter().map(|(q, w)| format!("{q} {:.1e} ({} ulp)", w.absolute, w.ulps)).collect();
    println!(
        "{:<28} {} steps, {} values, {} differ; largest difference: {}; chip: {} instructions per step (mean {}), stack {} B",
        case.name,
        firmware::STEPS,
        values,
        differing,
        per.join(", "),
        get("instructions_max"),
        get("instructions_mean"),
        get("stack_max"),
    );
    if differing > 0 {
        return Err(format!("{differing} of {values} values differ from the host's"));
    }
    Ok(())
}

// The chip's f32 kernel, not the PC's double-precision one: the `single-kernel` feature (Cargo.toml).
const _: () = assert!(!nmm_runtime::trig::F32_IN_F64, "the host must run the Cortex-M4F's f32 kernel");

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let (cases, dir): (&[Case], _) = match args.get(1..) {
        Some([chip, dir]) if chip == "m4f" => (&firmware::M4F, dir),
        Some([chip, dir]) if chip == "m7" => (&firmware::M7, dir),
        _ => {
            eprintln!("usage: firmware-host m4f|m7 DIR");
            return ExitCode::from(2);
        }
    };
    let dir = std::path::Path::new(dir);
    let out = match std::fs::read_to_string(dir.join("chip.out")) {
        Ok(out) => out,
        Err(e) => {
            eprintln!("firmware-host: {}: {e}", dir.join("chip.out").display());
            return ExitCode::FAILURE;
        }
    };
    let mut ok = true;
    for case in cases {
        if let Err(e) = check(case, dir, &out) {
            println!("FAILED {}: {e}", case.name);
            ok = false;
        }
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
