//! `nmm run SCENARIO... [--out DIR]`, and the default run of the paper's four scenarios.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nmm::scenario::{parse, Scenario};
use nmm::summary::{summarize, Summary};

use super::{model, print};

/// The paper's Sect. V-A runs, in the order of its figures.
pub const PAPER: [&str; 4] = [
    "scenarios/paper_law5.json",
    "scenarios/paper_law8.json",
    "scenarios/paper_law8_alpha025.json",
    "scenarios/paper_law10.json",
];

pub fn load(file: &str) -> Result<Scenario, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("cannot read {file}: {e}"))?;
    parse(file, &text).map_err(|e| e.to_string())
}

fn write_csv(path: &Path, log: &nmm::sim::Log) -> Result<(), String> {
    let mut s = log.columns.join(",");
    s.push('\n');
    for row in &log.rows {
        let cells: Vec<String> = row.iter().map(|x| format!("{x}")).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    std::fs::write(path, s).map_err(|e| format!("cannot write {}: {e}", path.display()))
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
pub fn run(files: &[&str], out: &Path, output: Output) -> Result<(), String> {
    let scenarios: Vec<Scenario> = files.iter().map(|f| load(f)).collect::<Result<_, _>>()?;
    let mut table = String::new();
    let _ = writeln!(
        table,
        "{:<24} {:>4} {:>8} {:>8} {:>9} {:>7} {:>9} {:>9} {:>7}  max |input|",
        "scenario", "law", "rms e", "final e", "min H", "at t", "lost at", "filtered", "min √AAᵀ"
    );
    for s in &scenarios {
        let e = model(&s.model)?;
        let log = (e.simulate_f64)(s)?;
        let drive = &e.inputs[e.dims.nm..e.dims.nm + e.dims.mp];
        let summary: Summary = summarize(&log, e.inputs, drive);
        let dir: PathBuf = out.join(&s.name);
        std::fs::create_dir_all(&dir).map_err(|err| format!("cannot create {}: {err}", dir.display()))?;
        if output == Output::Everything {
            write_csv(&dir.join("log.csv"), &log)?;
            let json = serde_json::to_string_pretty(&summary.to_json()).map_err(|err| err.to_string())?;
            std::fs::write(dir.join("summary.json"), json).map_err(|err| format!("cannot write summary: {err}"))?;
        }
        let title = format!("{} law {}", s.name, s.law.name());
        nmm::plot::figures(&dir, &log, e, &title)?;
        let inputs: Vec<String> = summary.max_input.iter().map(|(n, v)| format!("{n} {v:.3}")).collect();
        let _ = writeln!(
            table,
            "{:<24} {:>4} {:>8.4} {:>8.4} {:>9.2e} {:>7.2} {:>9} {:>9} {:>7}  {}",
            s.name,
            s.law.name(),
            summary.rms_error,
            summary.final_error,
            summary.min_h,
            summary.min_h_time,
            fmt_time(summary.tracking_lost),
            fmt_time(summary.first_filtered),
            summary.min_sqrt_det_aat.map_or("-".to_string(), |d| format!("{d:.3}")),
            inputs.join(", ")
        );
    }
    print(&table)
}
