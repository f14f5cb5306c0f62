//! `nmm report DIR... [--model MODEL]`: the HTML report of runs made before, from their
//! `log.csv` and `summary.json`. A folder holding run folders gets an index as well.

use std::path::{Path, PathBuf};

use super::{model, Outcome, Target};

/// Whether `dir` holds a run (its `log.csv`).
fn is_run(dir: &Path) -> bool {
    dir.join("log.csv").is_file()
}

/// Writes `report.html` of the run in `dir`; returns its name and summary for an index.
fn report(dir: &Path, model_override: Option<&Path>) -> Result<(String, serde_json::Value), String> {
    let shown = dir.display();
    let summary_file = dir.join("summary.json");
    let summary: serde_json::Value = if std::fs::symlink_metadata(&summary_file).is_ok() {
        let text = crate::output::read_summary(&summary_file)?;
        serde_json::from_str(&text).map_err(|e| format!("{shown}/summary.json: {e}"))?
    } else {
        serde_json::json!({})
    };
    let source = match (model_override, summary.get("model").and_then(|m| m.as_str())) {
        (Some(m), _) => m.display().to_string(),
        (None, Some(m)) => m.to_string(),
        (None, None) => {
            return Err(format!("{shown}: summary.json does not name the model (a run of an older nmm): give --model"))
        }
    };
    let target = if crate::scenario::is_model_file(&source) {
        Target::File(PathBuf::from(&source))
    } else {
        Target::Builtin(source.clone())
    };
    // summary.json names a model file as `nmm run` was given it, relative to the folder it ran in.
    if let (Target::File(file), None) = (&target, model_override) {
        if !file.exists() {
            return Err(format!(
                "{shown}: summary.json names the model file `{source}`, which is not there from this folder (the path is relative to where `nmm run` ran): run `nmm report` from that folder, or give --model FILE"
            ));
        }
    }
    let loaded = model(&target)?;
    let log = crate::report::read_log(&dir.join("log.csv"))?;
    let name = dir.file_name().map_or_else(|| shown.to_string(), |n| n.to_string_lossy().into_owned());
    let scenario = summary.get("scenario").and_then(|s| s.as_str()).unwrap_or(&name).to_string();
    let title = match summary.get("law").and_then(|l| l.as_str()) {
        Some(law) => format!("{scenario} law {law}"),
        None => scenario,
    };
    crate::report::write(dir, &log, loaded.get(), &crate::report::Run { title: &title, summary: &summary })
        .map_err(|e| format!("{shown}: {e}"))?;
    Ok((name, summary))
}

/// Reports every run folder given, or in a folder given, and an index for each such folder.
pub fn reports(dirs: &[PathBuf], model_override: Option<&Path>) -> Result<Outcome, String> {
    let mut written = 0;
    for dir in dirs {
        if is_run(dir) {
            report(dir, model_override)?;
            written += 1;
            continue;
        }
        let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut runs: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| is_run(p)).collect();
        if runs.is_empty() {
            return Err(format!("{}: neither a run folder (no log.csv) nor a folder of runs", dir.display()));
        }
        runs.sort();
        let summaries = runs.iter().map(|r| report(r, model_override)).collect::<Result<Vec<_>, _>>()?;
        written += summaries.len();
        crate::report::index(dir, &summaries)?;
    }
    eprintln!("nmm: wrote {written} report(s)");
    Ok(Outcome::Success)
}
