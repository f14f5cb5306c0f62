//! `nmm scaling [--up-to N] [--runs R]`: how the generator grows with the arm. Planar n-link
//! arms (n = 2…16, links 0.15 m) on the car-like base of car_2r are generated in memory; for
//! each, the codegen time, the generated lines and the operation counts of J̄, A, b and the
//! fused steps; then spatial DH chains of n = 6, 12, …, 30 joints with the geometric pose
//! (σ_t = 6) and the degree of their growth (both capped at N). Then the same for every model
//! of `models/`, and their codegen time together.

use std::time::Instant;

use super::print;

/// The least-squares slope of log y over log x: the degree of a polynomial growth.
fn degree(points: &[(f64, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x.ln(), y.ln())).collect();
    let n = logs.len() as f64;
    let (mx, my) = (logs.iter().map(|p| p.0).sum::<f64>() / n, logs.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

/// Median of `runs` timings of `f`, in milliseconds.
fn time_ms<R>(runs: usize, mut f: impl FnMut() -> R) -> (f64, R) {
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs {
        let start = Instant::now();
        last = Some(f());
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    (times[runs / 2], last.unwrap_or_else(|| unreachable!("runs ≥ 1")))
}

/// The tables, for arms of at most `up_to` joints, each timing the median of `runs`
/// generations (default 5, 3 for the slower spatial chains).
pub fn scaling(up_to: usize, runs: Option<usize>) -> Result<(), String> {
    const FUNCTIONS: [&str; 5] = ["jbar", "a", "b", "acceleration_terms", "gradient_terms"];
    let mut out = format!("{:>3} {:>11} {:>7}", "n", "codegen ms", "lines");
    for f in FUNCTIONS {
        out.push_str(&format!(" {f:>18}"));
    }
    out.push('\n');
    for n in 2..=up_to.min(16) {
        let text = nmm_codegen::synthetic::planar_chain(n);
        let (ms, g) = time_ms(runs.unwrap_or(5), || nmm_codegen::generate("models/scaling.json", &text));
        let g = g.map_err(|e| e.to_string())?;
        out.push_str(&format!("{n:>3} {ms:>11.1} {:>7}", g.code.lines().count()));
        for f in FUNCTIONS {
            let ops = g.ops.iter().find(|(name, _)| *name == f).map_or(0, |(_, o)| o.total());
            out.push_str(&format!(" {ops:>18}"));
        }
        out.push('\n');
    }
    // σ_t = 6: the geometric pose of a spatial chain, whose H is the square root of a 6 × 6
    // determinant.
    const SPATIAL: [&str; 6] = ["jm", "b", "h", "grad_h", "gradient_terms", "acceleration_terms"];
    if up_to >= 6 {
        out.push_str(&format!("\n{:>3} {:>11} {:>7}", "n", "codegen ms", "lines"));
        for f in SPATIAL {
            out.push_str(&format!(" {f:>18}"));
        }
        out.push_str("   (spatial DH chain, geometric pose, σ_t = 6)\n");
        let mut growth: Vec<Vec<(f64, f64)>> = vec![Vec::new(); SPATIAL.len()];
        for n in (6..=up_to).step_by(6) {
            let text = nmm_codegen::synthetic::spatial_chain(n);
            let (ms, g) = time_ms(runs.unwrap_or(3), || nmm_codegen::generate("models/scaling.json", &text));
            let g = g.map_err(|e| e.to_string())?;
            out.push_str(&format!("{n:>3} {ms:>11.1} {:>7}", g.code.lines().count()));
            for (f, points) in SPATIAL.iter().zip(&mut growth) {
                let ops = g.ops.iter().find(|(name, _)| name == f).map_or(0, |(_, o)| o.total());
                points.push((n as f64, ops as f64));
                out.push_str(&format!(" {ops:>18}"));
            }
            out.push('\n');
        }
        if growth[0].len() >= 2 {
            out.push_str("degree of growth (least-squares slope of log ops over log n):");
            for (f, points) in SPATIAL.iter().zip(&growth) {
                out.push_str(&format!(" {f} {:.2}", degree(points)));
            }
            out.push('\n');
        }
    }
    let dir = std::path::Path::new("models");
    let files = nmm_codegen::write::model_files(dir).map_err(|e| e.to_string())?;
    let texts: Vec<(String, String)> = files
        .iter()
        .map(|p| std::fs::read_to_string(p).map(|t| (p.display().to_string(), t)))
        .collect::<Result<_, _>>()
        .map_err(|e| format!("cannot read models/: {e}"))?;
    out.push_str(&format!("\n{:<18} {:>11} {:>7}", "model", "codegen ms", "lines"));
    for f in FUNCTIONS {
        out.push_str(&format!(" {f:>18}"));
    }
    out.push('\n');
    for (file, text) in &texts {
        let (ms, g) = time_ms(runs.unwrap_or(5), || nmm_codegen::generate(file, text));
        let g = g.map_err(|e| e.to_string())?;
        out.push_str(&format!("{:<18} {ms:>11.1} {:>7}", g.name, g.code.lines().count()));
        for f in FUNCTIONS {
            let ops = g.ops.iter().find(|(name, _)| *name == f).map_or(0, |(_, o)| o.total());
            out.push_str(&format!(" {ops:>18}"));
        }
        out.push('\n');
    }
    let (ms, lines) = time_ms(runs.unwrap_or(5), || {
        texts.iter().map(|(f, t)| nmm_codegen::generate(f, t).map_or(0, |g| g.code.lines().count())).sum::<usize>()
    });
    out.push_str(&format!("every model of models/ together ({} files, {lines} lines): {ms:.1} ms\n", texts.len()));
    print(&out)
}
