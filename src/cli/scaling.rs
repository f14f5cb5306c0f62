//! `nmm scaling`: how the generator grows with the arm. Planar n-link arms (n = 2…16, links
//! 0.15 m) on the car-like base of car_2r are generated in memory; for each, the codegen
//! time, the generated lines and the operation counts of J̄, A, b and the fused steps. Then
//! the same for every model of `models/`, and their codegen time together.

use std::time::Instant;

use super::print;

/// The car_2r base with an n-link planar arm and the planar position task.
fn car_with_arm(n: usize) -> String {
    let joints: Vec<String> = (1..=n).map(|k| format!(r#"{{ "name": "theta{k}", "length": "l_link" }}"#)).collect();
    format!(
        r#"{{ "name": "car_{n}r", "parameters": {{ "l": 0.7, "d": 0.4, "l_link": 0.15 }},
  "arm": {{ "kind": "planar", "mount": ["d", 0], "joints": [{}] }},
  "base": {{ "kind": "car_like", "drive": "front", "wheelbase": "l" }},
  "task": {{ "kind": "planar_position" }} }}"#,
        joints.join(", ")
    )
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

pub fn scaling() -> Result<(), String> {
    const FUNCTIONS: [&str; 5] = ["jbar", "a", "b", "acceleration_terms", "gradient_terms"];
    let mut out = format!("{:>3} {:>11} {:>7}", "n", "codegen ms", "lines");
    for f in FUNCTIONS {
        out.push_str(&format!(" {f:>18}"));
    }
    out.push('\n');
    for n in 2..=16 {
        let text = car_with_arm(n);
        let (ms, g) = time_ms(5, || nmm_codegen::generate("models/scaling.json", &text));
        let g = g.map_err(|e| e.to_string())?;
        out.push_str(&format!("{n:>3} {ms:>11.1} {:>7}", g.code.lines().count()));
        for f in FUNCTIONS {
            let ops = g.ops.iter().find(|(name, _)| *name == f).map_or(0, |(_, o)| o.total());
            out.push_str(&format!(" {ops:>18}"));
        }
        out.push('\n');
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
        let (ms, g) = time_ms(5, || nmm_codegen::generate(file, text));
        let g = g.map_err(|e| e.to_string())?;
        out.push_str(&format!("{:<18} {ms:>11.1} {:>7}", g.name, g.code.lines().count()));
        for f in FUNCTIONS {
            let ops = g.ops.iter().find(|(name, _)| *name == f).map_or(0, |(_, o)| o.total());
            out.push_str(&format!(" {ops:>18}"));
        }
        out.push('\n');
    }
    let (ms, lines) = time_ms(5, || {
        texts.iter().map(|(f, t)| nmm_codegen::generate(f, t).map_or(0, |g| g.code.lines().count())).sum::<usize>()
    });
    out.push_str(&format!("every model of models/ together ({} files, {lines} lines): {ms:.1} ms\n", texts.len()));
    print(&out)
}
