//! `nmm check MODEL|FILE.json`: the derivative checks of `nmm::check` on one model, through
//! the interpreter for a model file (no rebuild).

use crate::check::{run, Check, Config};

use super::{model, print, Outcome};

/// Runs every check; a failure is exit code 1 with the located message.
pub fn check(target: &super::Target, points: usize) -> Result<Outcome, String> {
    let loaded = model(target)?;
    let m = loaded.get();
    let config = Config { points, ..Config::default() };
    let mut out = format!("{} ({}): {points} random configurations per check\n", m.name(), m.file());
    let info = m.wheel_info();
    let wheelless = info.wheels.is_empty() && info.castors.is_empty();
    for c in Check::ALL {
        // Nothing about wheels for a base that has none (a custom base).
        if wheelless && c == Check::Wheels {
            continue;
        }
        match run(m, c, &config) {
            Ok(report) => {
                if let Some(why) = report.skipped {
                    out.push_str(&format!("  {} skipped: {why}\n", padded(c.name())));
                    continue;
                }
                let worst = report.worst.iter().map(|w| format!("{} {:.1e}", w.object, w.error)).collect::<Vec<_>>();
                let shown = if worst.is_empty() { "nothing to check".to_string() } else { worst.join(", ") };
                out.push_str(&format!("  {} ok   worst relative error: {shown}\n", padded(c.name())));
            }
            Err(message) => {
                out.push_str(&format!("  {} FAILED\n", padded(c.name())));
                print(&out)?;
                return Ok(Outcome::Failed(message));
            }
        }
    }
    out.push_str(&format!("every check passed (bound {:e})\n", config.tol));
    print(&out)?;
    Ok(Outcome::Success)
}

/// `name` padded to a column of 24, counting what a terminal shows: combining marks (the bar
/// of J̄, the tilde of H̃) take no column of their own.
fn padded(name: &str) -> String {
    let shown = name.chars().filter(|c| !('\u{300}'..='\u{36f}').contains(c)).count();
    format!("{name}{}", " ".repeat(24usize.saturating_sub(shown)))
}
