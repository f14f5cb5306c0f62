//! Run reports: one self-contained HTML file per run (`report.html`: the robot animated from
//! above and, for spatial arms, from the side; linked plots of every logged quantity; the
//! summary; events) and an index for a folder of runs. The page's script is ours
//! (`tools/src/report.html`), the data inline: it opens without a network.
//!
//! Sizes are bounded whatever the run's length: the plots get at most [`PLOT_BUCKETS`] × 2
//! points per series (each bucket's smallest and largest value, so a one-step spike stays
//! visible) and the animation at most [`FRAMES`] frames.

use std::fmt::Write as _;
use std::path::Path;

use crate::plot::{by_unit, robot_outline, spans, Polyline};
use crate::registry::{Model, Sketch};
use crate::sim::Log;

/// Time buckets of the plots.
pub const PLOT_BUCKETS: usize = 1000;
/// Frames of the animation.
pub const FRAMES: usize = 600;

const TEMPLATE: &str = include_str!("report.html");

/// What a report is made of besides the log: the run's name, law and summary.
pub struct Run<'a> {
    /// Title of the page: scenario and law.
    pub title: &'a str,
    /// `summary.json` of the run.
    pub summary: &'a serde_json::Value,
}

/// A number for the page: five significant digits, `null` when not finite.
fn num(out: &mut String, v: f64) {
    if !v.is_finite() {
        out.push_str("null");
    } else if v == 0.0 {
        out.push('0');
    } else {
        let _ = write!(out, "{v:.4e}");
    }
}

fn nums(out: &mut String, values: impl IntoIterator<Item = f64>) {
    out.push('[');
    for (i, v) in values.into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        num(out, v);
    }
    out.push(']');
}

fn points(out: &mut String, pts: &[(f64, f64)]) {
    out.push('[');
    for (i, &(x, y)) in pts.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        nums(out, [x, y]);
    }
    out.push(']');
}

fn polylines(out: &mut String, lines: &[Polyline]) {
    out.push('[');
    for (i, l) in lines.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        points(out, l);
    }
    out.push(']');
}

fn string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".to_string())
}

/// Bucket boundaries over `n` samples: start index and length of each.
fn buckets(n: usize) -> Vec<(usize, usize)> {
    let size = n.div_ceil(PLOT_BUCKETS).max(1);
    (0..n).step_by(size).map(|start| (start, size.min(n - start))).collect()
}

/// Per bucket, two samples of `v`: its smallest and largest, in the order they occur; a
/// bucket of one sample gives it twice.
fn extremes(v: &[f64], buckets: &[(usize, usize)]) -> Vec<f64> {
    let mut out = Vec::with_capacity(2 * buckets.len());
    for &(start, len) in buckets {
        let chunk = &v[start..start + len];
        // NaN counts as the largest, so that a failed step stays visible.
        let key = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
        let (mut lo, mut hi) = (0, 0);
        for (i, &x) in chunk.iter().enumerate() {
            if key(x) < key(chunk[lo]) {
                lo = i;
            }
            if key(x) > key(chunk[hi]) {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        out.push(chunk[b]);
    }
    out
}

/// The axis of a panel when a few outliers would flatten the rest: the values between the
/// 0.5 % and 99.5 % quantiles with a margin; beyond it the page marks values at the edge.
fn clipped_range(values: &[f64]) -> Option<(f64, f64)> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if sorted.len() < 200 {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    let (a, b) = (at(0.005), at(0.995));
    let (lo, hi) = (sorted[0], sorted[sorted.len() - 1]);
    let spread = (b - a).max(1e-9 * lo.abs().max(hi.abs())).max(1e-300);
    (hi - lo > 4.0 * spread).then_some((a - 0.25 * spread, b + 0.25 * spread))
}

/// The groups of logged columns, one unit each: (title, unit, columns).
fn groups(log: &Log, entry: &dyn Model) -> Vec<(String, String, Vec<String>)> {
    let d = entry.dims();
    let (config, inputs, task) = (entry.configuration(), entry.inputs(), entry.task());
    let (config_units, input_units, task_units) =
        (entry.configuration_units(), entry.input_units(), entry.task_units());
    let mut out: Vec<(String, String, Vec<String>)> = Vec::new();
    let mut add = |title: &str, names: &[&str], units: &[&str], columns: &dyn Fn(&str) -> Vec<String>| {
        for (unit, group) in by_unit(names, units) {
            out.push((title.to_string(), unit, group.iter().flat_map(|n| columns(n)).collect()));
        }
    };
    let same = |n: &str| vec![n.to_string()];
    add("task errors", &task, &task_units, &|n| vec![format!("e_{n}")]);
    add("error norm", &["e_norm"], &[""], &same);
    add("pose errors: ‖p_d − p‖ and the angle of R_d Rᵀ", &["e_position", "e_orientation"], &["m", "rad"], &same);
    add("task: actual and desired", &task, &task_units, &|n| vec![n.to_string(), format!("{n}_d")]);
    let (nm, np) = (d.nm, d.nm + d.np);
    add("arm joints q_m", &config[..nm], &config_units[..nm], &same);
    add("base pose p", &config[nm..np], &config_units[nm..np], &same);
    add("steering angles φ", &config[np..], &config_units[np..], &same);
    let (nm, nd) = (d.nm, d.nm + d.mp);
    add("arm inputs u_m", &inputs[..nm], &input_units[..nm], &same);
    add("driving inputs u_p", &inputs[nm..nd], &input_units[nm..nd], &same);
    add("steering rates u_φ", &inputs[nd..], &input_units[nd..], &same);
    // Every motor's command (the log's wheel columns).
    let info = entry.wheel_info();
    let wheels: Vec<&str> = info.wheels.iter().map(String::as_str).collect();
    let suffixed = |suffix: &'static str| move |n: &str| vec![format!("{n}_{suffix}")];
    let unit = |u: &'static str, n: usize| vec![u; n];
    let nw = wheels.len();
    add("wheel angles", &wheels, &unit("rad", nw), &suffixed("angle"));
    add("wheel steering rates", &wheels, &unit("rad/s", nw), &suffixed("steering_rate"));
    add("wheel rim speeds", &wheels, &unit("m/s", nw), &suffixed("speed"));
    add("wheel rotation rates", &wheels, &unit("rad/s", nw), &suffixed("rate"));
    let angles: Vec<&str> = info.castor_angles.iter().map(String::as_str).collect();
    add("castor angles", &angles, &unit("rad", angles.len()), &same);
    let castors: Vec<&str> = info.castors.iter().map(String::as_str).collect();
    add("castor swivel rates", &castors, &unit("rad/s", castors.len()), &suffixed("swivel_rate"));
    add("manipulability", &["H", "sigma_min"], &["", ""], &same);
    add("√det AAᵀ (law (10))", &["sqrt_det_aat"], &[""], &same);
    add("task scale s (limits)", &["scale"], &[""], &same);
    add("step size α (law (8))", &["alpha"], &[""], &same);
    for g in &mut out {
        g.2.retain(|c| log.columns.iter().any(|l| l == c));
    }
    out.retain(|g| !g.2.is_empty());
    out
}

/// The page of one run, as HTML text.
pub fn page(log: &Log, entry: &dyn Model, run: &Run) -> Result<String, String> {
    let t = log.column("t").ok_or("the log has no column `t`")?;
    if t.is_empty() {
        return Err("the log has no rows".to_string());
    }
    let b = buckets(t.len());
    let mut data = String::with_capacity(1 << 20);
    data.push_str("{\"t\":");
    // Each bucket's two samples sit at its first and its middle time.
    nums(&mut data, b.iter().flat_map(|&(start, len)| [t[start], t[start + len / 2]]));

    data.push_str(",\"panels\":[");
    for (i, (title, unit, cols)) in groups(log, entry).iter().enumerate() {
        if i > 0 {
            data.push(',');
        }
        let _ = write!(data, "{{\"title\":{},\"unit\":{},\"series\":[", string(title), string(unit));
        let mut all = Vec::new();
        for (j, c) in cols.iter().enumerate() {
            let v = log.column(c).unwrap_or_default();
            all.extend_from_slice(&v);
            if j > 0 {
                data.push(',');
            }
            let _ = write!(
                data,
                "{{\"name\":{},\"values\":",
                string(&if c == "e_norm" { "‖e‖".to_string() } else { crate::plot::pretty(c) })
            );
            nums(&mut data, extremes(&v, &b));
            data.push('}');
        }
        data.push(']');
        if let Some((lo, hi)) = clipped_range(&all) {
            data.push_str(",\"range\":");
            nums(&mut data, [lo, hi]);
        }
        data.push('}');
    }
    data.push(']');

    data.push_str(",\"events\":[");
    let flag = |name: &str| log.column(name).map(|v| v.iter().map(|x| *x > 0.5).collect::<Vec<bool>>());
    let mut first = true;
    let sat = flag("saturated").unwrap_or_default();
    let clamped = flag("clamped").unwrap_or_default();
    let either: Vec<bool> = (0..t.len()).map(|k| sat.get(k) == Some(&true) || clamped.get(k) == Some(&true)).collect();
    for (kind, active) in [("filtered", flag("filtered")), ("saturated", Some(either)), ("failed", flag("failed"))] {
        for (from, to) in spans(&t, &active.unwrap_or_default()) {
            if !first {
                data.push(',');
            }
            first = false;
            let _ = write!(data, "{{\"kind\":\"{kind}\",\"from\":");
            num(&mut data, from);
            data.push_str(",\"to\":");
            num(&mut data, to);
            data.push('}');
        }
    }
    data.push_str("],\"lost\":");
    num(&mut data, run.summary.get("tracking_lost").and_then(|v| v.as_f64()).unwrap_or(f64::NAN));

    frames(&mut data, log, entry, &t)?;
    let _ = write!(data, ",\"summary\":{}}}", run.summary);
    // The data sits in a script element: no `<` may open a tag or end it there. Every `<` is
    // inside a JSON string, where `\u003c` is the same character.
    let data = data.replace('<', "\\u003c");
    Ok(fill(TEMPLATE, &html_escape(run.title), &data))
}

/// The template with its placeholders replaced in one pass over the template, so that text
/// from the data (a scenario named `__DATA__`) is never taken for a placeholder.
fn fill(template: &str, title: &str, data: &str) -> String {
    let mut out = String::with_capacity(template.len() + data.len());
    let mut rest = template;
    loop {
        let next = ["__TITLE__", "__DATA__"].iter().filter_map(|p| rest.find(p).map(|i| (i, *p))).min();
        let Some((i, placeholder)) = next else { break };
        out.push_str(&rest[..i]);
        out.push_str(if placeholder == "__TITLE__" { title } else { data });
        rest = &rest[i + placeholder.len()..];
    }
    out.push_str(rest);
    out
}

/// The animation's frames and the views' bounds and paths.
fn frames(data: &mut String, log: &Log, entry: &dyn Model, t: &[f64]) -> Result<(), String> {
    let configuration = entry.configuration();
    let columns: Vec<Option<Vec<f64>>> = configuration.iter().map(|n| log.column(n)).collect();
    let stride = t.len().div_ceil(FRAMES).max(1);
    let mut ks: Vec<usize> = (0..t.len()).step_by(stride).collect();
    if ks.last() != Some(&(t.len() - 1)) {
        ks.push(t.len() - 1);
    }
    let sketches: Vec<Sketch> = ks
        .iter()
        .map(|&k| {
            let q: Vec<f64> = columns.iter().map(|c| c.as_ref().map_or(0.0, |c| c[k])).collect();
            entry.sketch(&q)
        })
        .collect::<Result<_, _>>()?;
    let outlines: Vec<(Vec<Polyline>, Vec<Polyline>)> = sketches.iter().map(robot_outline).collect();
    let spatial = sketches.iter().any(|s| !s.heights.is_empty());

    data.push_str(",\"frames\":{\"t\":");
    nums(data, ks.iter().map(|&k| t[k]));
    for (key, pick) in [("body", 0), ("wheels", 1)] {
        let _ = write!(data, ",\"{key}\":[");
        for (i, o) in outlines.iter().enumerate() {
            if i > 0 {
                data.push(',');
            }
            polylines(data, if pick == 0 { &o.0 } else { &o.1 });
        }
        data.push(']');
    }
    let arm = |s: &Sketch| -> Polyline { s.links.iter().map(|p| (p[0], p[1])).collect() };
    let side = |s: &Sketch| -> Polyline { s.links.iter().zip(&s.heights).map(|(p, z)| (p[0], *z)).collect() };
    data.push_str(",\"arm\":");
    polylines(data, &sketches.iter().map(arm).collect::<Vec<_>>());
    data.push_str(",\"side\":");
    polylines(data, &sketches.iter().map(side).collect::<Vec<_>>());
    data.push('}');

    // The desired path, every 20th row.
    let task = entry.task();
    let desired = |a: &str, b: &str| -> Polyline {
        match (log.column(&format!("{a}_d")), log.column(&format!("{b}_d"))) {
            (Some(x), Some(y)) => x.into_iter().zip(y).step_by(20).collect(),
            _ => Vec::new(),
        }
    };
    let top_desired = if task.len() >= 2 { desired(task[0], task[1]) } else { Vec::new() };
    let top_trace: Polyline = sketches.iter().filter_map(|s| s.links.last().map(|p| (p[0], p[1]))).collect();
    let mut all: Vec<(f64, f64)> = top_desired.clone();
    for (s, o) in sketches.iter().zip(&outlines) {
        all.extend(o.0.iter().chain(&o.1).flatten());
        all.extend(s.links.iter().map(|p| (p[0], p[1])));
    }
    data.push_str(",\"top\":{\"bounds\":");
    nums(data, bounds(&all));
    data.push_str(",\"desired\":");
    points(data, &top_desired);
    data.push_str(",\"trace\":");
    points(data, &top_trace);
    data.push_str(",\"trace_t\":");
    nums(data, ks.iter().map(|&k| t[k]));
    data.push('}');

    data.push_str(",\"side\":");
    if spatial {
        let z = task.iter().position(|n| *n == "z_ee");
        let side_desired = z.map_or(Vec::new(), |iz| desired(task[0], task[iz]));
        let side_trace: Polyline = sketches.iter().filter_map(|s| side(s).last().copied()).collect();
        let mut all: Vec<(f64, f64)> = side_desired.clone();
        for (s, o) in sketches.iter().zip(&outlines) {
            all.extend(o.0.iter().flatten().map(|p| (p.0, 0.0)));
            all.extend(side(s));
        }
        data.push_str("{\"bounds\":");
        nums(data, bounds(&all));
        data.push_str(",\"desired\":");
        points(data, &side_desired);
        data.push_str(",\"trace\":");
        points(data, &side_trace);
        data.push('}');
    } else {
        data.push_str("null");
    }
    Ok(())
}

/// [x0, x1, y0, y1] of finite points, with a margin; a unit square when there are none.
fn bounds(points: &[(f64, f64)]) -> [f64; 4] {
    let finite = points.iter().filter(|p| p.0.is_finite() && p.1.is_finite() && p.0.abs() < 1e6 && p.1.abs() < 1e6);
    let (mut b, mut any) = ([f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY], false);
    for p in finite {
        any = true;
        b = [b[0].min(p.0), b[1].max(p.0), b[2].min(p.1), b[3].max(p.1)];
    }
    if !any {
        return [-1.0, 1.0, -1.0, 1.0];
    }
    let pad = 0.05 * (b[1] - b[0]).max(b[3] - b[2]).max(0.1);
    [b[0] - pad, b[1] + pad, b[2] - pad, b[3] + pad]
}

/// `s` with every byte but unreserved URL characters (letters, digits, `-`, `.`, `_`, `~`)
/// written as `%XX`.
fn percent_encode(s: &str) -> String {
    s.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Writes `report.html` of a run into `dir`.
pub fn write(dir: &Path, log: &Log, entry: &dyn Model, run: &Run) -> Result<(), String> {
    crate::output::write(&dir.join("report.html"), page(log, entry, run)?.as_bytes())
}

/// Writes `index.html` into `dir`: one row per run folder (name, its summary, links to its
/// report and figures), so runs can be compared side by side.
pub fn index(dir: &Path, runs: &[(String, serde_json::Value)]) -> Result<(), String> {
    let mut rows = String::new();
    let cell = |s: &serde_json::Value, key: &str| match s.get(key) {
        // A count is a count: `failed_steps` is 0, not 0.0000.
        Some(serde_json::Value::Number(n)) if n.is_u64() => n.to_string(),
        Some(serde_json::Value::Number(n)) => n.as_f64().map_or("–".to_string(), |v| format!("{v:.4}")),
        Some(serde_json::Value::String(v)) => html_escape(v),
        _ => "–".to_string(),
    };
    for (name, s) in runs {
        let n = html_escape(name);
        // Links are relative paths (`./…`, so no folder name reads as a scheme such as
        // `javascript:`), percent-encoded, and only to files that are there.
        let link =
            |file: &str| dir.join(name).join(file).is_file().then(|| format!("./{}/{file}", percent_encode(name)));
        let (report, motion, errors) = (link("report.html"), link("motion.png"), link("errors.png"));
        let named = report.as_ref().map_or(n.clone(), |r| format!("<a href=\"{r}\">{n}</a>"));
        let picture = |src: &Option<String>, width: u32, alt: &str| {
            src.as_ref().map_or(String::new(), |src| format!("<img src=\"{src}\" width=\"{width}\" alt=\"{alt}\">"))
        };
        let (motion, errors) = (picture(&motion, 240, "motion"), picture(&errors, 420, "errors"));
        let motion = match &report {
            Some(r) if !motion.is_empty() => format!("<a href=\"{r}\">{motion}</a>"),
            _ => motion,
        };
        let _ = writeln!(
            rows,
            "<tr><td>{named}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{motion}</td><td>{errors}</td></tr>",
            cell(s, "model"),
            cell(s, "law"),
            cell(s, "rms_error"),
            cell(s, "final_error"),
            cell(s, "min_h"),
            cell(s, "tracking_lost"),
            cell(s, "failed_steps"),
        );
    }
    let html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>nmm runs</title>\n<style>body {{ font: 14px system-ui, sans-serif; margin: 16px; }} td, th {{ border: 1px solid #ccc; padding: 4px 8px; }} table {{ border-collapse: collapse; }}</style></head>\n<body><h1>nmm runs</h1>\n<table><tr><th>run</th><th>model</th><th>law</th><th>rms e</th><th>final e</th><th>min H</th><th>lost at</th><th>failed</th><th>motion</th><th>errors</th></tr>\n{rows}</table></body></html>\n"
    );
    crate::output::write(&dir.join("index.html"), html.as_bytes())
}

/// The rows of a `log.csv` written by `nmm run` that its report is drawn from: thinned as the
/// run thinned them ([`crate::thin::Thinned`]), read line by line, so memory stays bounded
/// whatever the length of the log (one pass counts the rows, one keeps them).
pub fn read_log(path: &Path) -> Result<Log, String> {
    use std::io::BufRead;
    let shown = path.display();
    let open = || {
        let meta = std::fs::metadata(path).map_err(|e| format!("{shown}: {e}"))?;
        if !meta.is_file() {
            return Err(format!("{shown}: not a regular file"));
        }
        std::fs::File::open(path).map(std::io::BufReader::new).map_err(|e| format!("{shown}: {e}"))
    };
    let mut rows = 0usize;
    let mut lines = open()?.lines();
    let header = lines.next().ok_or_else(|| format!("{shown}: empty"))?.map_err(|e| format!("{shown}: {e}"))?;
    for line in lines {
        line.map_err(|e| format!("{shown}: {e}"))?;
        rows += 1;
    }
    let columns: Vec<String> = header.split(',').map(str::to_string).collect();
    let mut thinned = crate::thin::Thinned::new(rows);
    crate::sim::Sink::columns(&mut thinned, &columns)?;
    let mut row = Vec::with_capacity(columns.len());
    for (i, line) in open()?.lines().skip(1).enumerate() {
        let line = line.map_err(|e| format!("{shown}: {e}"))?;
        row.clear();
        for x in line.split(',') {
            row.push(x.trim().parse::<f64>().map_err(|_| format!("{shown}: line {}: `{x}` is not a number", i + 2))?);
        }
        if row.len() != columns.len() {
            return Err(format!("{shown}: line {}: {} values for {} columns", i + 2, row.len(), columns.len()));
        }
        crate::sim::Sink::row(&mut thinned, &row)?;
    }
    Ok(thinned.finish())
}
