//! `nmm run SCENARIO... [--out DIR] [--f32] [--log-every N]`, and the default run of the
//! paper's four scenarios. Rows stream to `log.csv` and the summary as they are made; the
//! figures get at most `crate::thin::PLOT_ROWS` rows, so memory stays bounded whatever the
//! duration.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::load::ScenarioRun;
use crate::registry::Scalar;
use crate::sim::Sink;
use crate::summary::{Summarizer, Summary};
use crate::thin::Thinned;

use super::{print, Outcome, RunOptions};

/// The paper's Sect. V-A runs, in the order of its figures.
pub const PAPER: [&str; 4] = [
    "scenarios/paper_law5.json",
    "scenarios/paper_law8.json",
    "scenarios/paper_law8_alpha025.json",
    "scenarios/paper_law10.json",
];

/// The paper's runs as the binary was built with them: bare `nmm` runs them in any folder.
const PAPER_TEXT: [&str; 4] = [
    include_str!("../../../scenarios/paper_law5.json"),
    include_str!("../../../scenarios/paper_law8.json"),
    include_str!("../../../scenarios/paper_law8_alpha025.json"),
    include_str!("../../../scenarios/paper_law10.json"),
];

/// A scenario's text: the file's, or for one of [`PAPER`] that is not there (the binary run
/// away from the source tree) the text it was built with.
fn scenario_text(file: &Path) -> Result<String, String> {
    let built = PAPER.iter().position(|p| Path::new(p) == file).map(|i| PAPER_TEXT[i]);
    match built {
        Some(text) if std::fs::symlink_metadata(file).is_err() => Ok(text.to_string()),
        _ => nmm_codegen::write::read_model(file).map_err(|e| e.to_string()),
    }
}

/// Reads a scenario; a `model` that is a file path is resolved relative to the scenario file.
fn load(file: &Path) -> Result<ScenarioRun, String> {
    let text = scenario_text(file)?;
    super::scenario(&file.display().to_string(), &text, file.parent().unwrap_or(Path::new(".")))
}

/// `log.csv`, every `every`-th row and the last one.
struct Csv {
    out: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
    every: u64,
    seen: u64,
    /// The last row seen when it was not written (reused, so a long run allocates once).
    last: Vec<f64>,
    pending: bool,
    line: String,
}

/// Appends `x` in a short form that reads back to the same f64: Rust's positional form, or,
/// where that is longer than 8 characters, its exponent form if shorter (2.5e-301 instead of
/// 302 characters of zeros); at most 24 characters.
pub fn shortest(out: &mut String, x: f64) {
    let start = out.len();
    let _ = write!(out, "{x}");
    let positional = out.len() - start;
    // The longest exponent form of an f64 is 24 characters (-2.2250738585072014e-308).
    if positional > 8 {
        let mut e = String::with_capacity(24);
        let _ = write!(e, "{x:e}");
        if e.len() < positional {
            out.truncate(start);
            out.push_str(&e);
        }
    }
}

impl Csv {
    fn create(path: PathBuf, every: u64) -> Result<Csv, String> {
        let file = crate::output::create(&path)?;
        Ok(Csv {
            out: std::io::BufWriter::new(file),
            path,
            every,
            seen: 0,
            last: Vec::new(),
            pending: false,
            line: String::new(),
        })
    }

    fn write(&mut self, row: &[f64]) -> Result<(), String> {
        self.line.clear();
        for (i, &x) in row.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            shortest(&mut self.line, x);
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes()).map_err(|e| format!("cannot write {}: {e}", self.path.display()))
    }

    fn finish(mut self) -> Result<(), String> {
        if self.pending {
            let row = std::mem::take(&mut self.last);
            self.write(&row)?;
        }
        self.out.flush().map_err(|e| format!("cannot write {}: {e}", self.path.display()))
    }
}

impl Sink for Csv {
    fn columns(&mut self, columns: &[String]) -> Result<(), String> {
        let header = columns.join(",") + "\n";
        self.out.write_all(header.as_bytes()).map_err(|e| format!("cannot write {}: {e}", self.path.display()))
    }
    fn row(&mut self, row: &[f64]) -> Result<(), String> {
        let k = self.seen;
        self.seen += 1;
        self.pending = k.checked_rem(self.every) != Some(0);
        if self.pending {
            // The last row is always written, whatever N.
            self.last.clear();
            self.last.extend_from_slice(row);
            Ok(())
        } else {
            self.write(row)
        }
    }
}

/// Every row to the summary and the CSV, and to the figures as [`Thinned`] keeps them.
struct Tee<'a> {
    summary: &'a mut Summarizer,
    csv: Option<&'a mut Csv>,
    plot: &'a mut Thinned,
}

impl Sink for Tee<'_> {
    fn columns(&mut self, columns: &[String]) -> Result<(), String> {
        self.summary.columns(columns)?;
        if let Some(csv) = self.csv.as_deref_mut() {
            csv.columns(columns)?;
        }
        self.plot.columns(columns)
    }
    fn row(&mut self, row: &[f64]) -> Result<(), String> {
        self.summary.row(row)?;
        if let Some(csv) = self.csv.as_deref_mut() {
            csv.row(row)?;
        }
        self.plot.row(row)
    }
}

fn fmt_time(t: Option<f64>) -> String {
    t.map_or("-".to_string(), |t| format!("{t:.2}"))
}

/// What a run writes besides the table.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// `log.csv`, `summary.json` and the figures.
    Everything,
    /// The figures only (for docs/figures).
    Figures,
}

/// Runs every scenario, writes `DIR/<name>/` (see [`Output`]), prints one table.
pub fn run(files: &[PathBuf], options: &RunOptions, output: Output) -> Result<Outcome, String> {
    let runs: Vec<ScenarioRun> = files.iter().map(|f| load(f)).collect::<Result<_, _>>()?;
    let out = options.out.clone().unwrap_or_else(|| PathBuf::from("out"));
    let scalar = if options.f32 { Scalar::F32 } else { Scalar::F64 };
    // Every scenario is checked before the first runs: a run refused later would leave the
    // earlier ones without their table and index.
    let mut names = std::collections::HashSet::new();
    for r in &runs {
        if !names.insert(r.scenario.name.clone()) {
            return Err(format!("two scenarios are named `{}`: each run needs its own folder", r.scenario.name));
        }
        r.model.get().can_simulate(scalar).map_err(|e| format!("{}: {e}", r.scenario.name))?;
    }
    let mut table = String::new();
    let mut pose_lines = String::new();
    let _ = writeln!(
        table,
        "{:<24} {:>4} {:>8} {:>8} {:>9} {:>7} {:>9} {:>9} {:>7} {:>7} {:>9} {:>6} {:>6}  max |input|",
        "scenario",
        "law",
        "rms e",
        "final e",
        "min H",
        "at t",
        "lost at",
        "filtered",
        "min √AAᵀ",
        "failed",
        "max |u_φ|",
        "sat %",
        "min s"
    );
    let mut unexpected = Vec::new();
    let mut reports = Vec::new();
    for r in &runs {
        let (s, m) = (&r.scenario, r.model.get());
        let d = m.dims();
        let inputs = m.inputs();
        let dir: PathBuf = out.join(&s.name);
        std::fs::create_dir_all(&dir).map_err(|err| format!("cannot create {}: {err}", dir.display()))?;
        let mut summarizer = Summarizer::new(&inputs, d.nm, d.mp);
        let mut csv = match output {
            Output::Everything => Some(Csv::create(dir.join("log.csv"), options.log_every)?),
            Output::Figures => None,
        };
        let steps = (s.duration / s.step).round() as usize + 1;
        let mut thinned = Thinned::new(steps);
        let mut tee = Tee { summary: &mut summarizer, csv: csv.as_mut(), plot: &mut thinned };
        m.simulate(s, scalar, &mut tee).map_err(|e| format!("{}: {e}", s.name))?;
        let plot = thinned.finish();
        if let Some(csv) = csv {
            csv.finish()?;
        }
        let summary: Summary = summarizer.finish();
        let title = format!("{} law {}", s.name, s.law.name());
        crate::plot::figures(&dir, &plot, m, &title)?;
        if output == Output::Everything {
            let json = crate::load::summary_json(&summary, r);
            let text = serde_json::to_string_pretty(&json).map_err(|err| err.to_string())?;
            crate::output::write(&dir.join("summary.json"), text.as_bytes())?;
            crate::report::write(&dir, &plot, m, &crate::report::Run { title: &title, summary: &json })?;
            reports.push((s.name.clone(), json));
        }
        if summary.failed_steps > 0 && !s.expect_failures {
            unexpected.push(format!(
                "{}: {} of {steps} steps failed (first at t = {:.3} s)",
                s.name,
                summary.failed_steps,
                summary.first_failed.unwrap_or(f64::NAN)
            ));
        }
        if let Some(e) = summary.pose_errors {
            let _ = writeln!(
                pose_lines,
                "{}: position error max {:.2e} m, final {:.2e} m; orientation error (angle of R_d Rᵀ) max {:.2e} rad, final {:.2e} rad",
                s.name, e.max_position, e.final_position, e.max_orientation, e.final_orientation
            );
        }
        let inputs: Vec<String> = summary.max_input.iter().map(|(n, v)| format!("{n} {v:.3}")).collect();
        let _ = writeln!(
            table,
            "{:<24} {:>4} {:>8.4} {:>8.4} {:>9.2e} {:>7.2} {:>9} {:>9} {:>7} {:>7} {:>9.3} {:>6.1} {:>6.3}  {}",
            s.name,
            s.law.name(),
            summary.rms_error,
            summary.final_error,
            summary.min_h,
            summary.min_h_time,
            fmt_time(summary.tracking_lost),
            fmt_time(summary.first_filtered),
            summary.min_sqrt_det_aat.map_or("-".to_string(), |d| format!("{d:.3}")),
            summary.failed_steps,
            summary.max_steering_rate,
            100.0 * summary.saturated_fraction,
            summary.min_scale,
            inputs.join(", ")
        );
    }
    table.push_str(&pose_lines);
    print(&table)?;
    if !reports.is_empty() {
        crate::report::index(&out, &reports)?;
    }
    eprintln!("nmm: wrote {} run(s) into {}", runs.len(), out.display());
    if unexpected.is_empty() {
        Ok(Outcome::Success)
    } else {
        Ok(Outcome::Failed(unexpected.join("; ")))
    }
}

#[cfg(test)]
mod tests {
    use super::shortest;

    #[test]
    fn log_csv_numbers_are_the_shortest_round_trip_form() {
        let text = |x: f64| {
            let mut s = String::new();
            shortest(&mut s, x);
            s
        };
        assert_eq!(text(2.5e-301), "2.5e-301");
        assert_eq!(text(1e200), "1e200");
        assert_eq!(text(1.0), "1");
        assert_eq!(text(-0.25), "-0.25");
        assert_eq!(text(0.001), "0.001");
        assert_eq!(text(1.5e-7), "1.5e-7");
        assert_eq!(text(f64::NAN), "NaN");
        // Every form reads back to the same bits, and none is longer than 24 characters.
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..100_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f64::from_bits(state);
            if x.is_finite() {
                let s = text(x);
                assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
                assert!(s.len() <= 24, "{s}");
            }
        }
    }
}
