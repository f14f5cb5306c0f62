//! PNG figures of a run, in the manner of the paper's Figs. 2–11: task errors with the
//! manipulability (or sqrt(det A Aᵀ) for law (10)), the inputs, and snapshots of the motion in
//! the plane (body, steered wheels, arm, desired path and end-effector trace).

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::registry::{Model, Sketch};
use crate::sim::Log;

/// The plotting font is compiled in (DejaVu Sans, see assets/), so figures look the same on
/// every machine and need no system fonts.
fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("../assets/DejaVuSans.ttf"))
                .map_err(|_| "the bundled font cannot be read".to_string())
        })
        .clone()
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("cannot draw figure: {e}")
}

/// Largest magnitude drawn: beyond it axis arithmetic (spans, ticks) overflows.
const DRAWABLE: f64 = 1e150;

/// The range of `values` with a margin, never empty, always finite: non-finite values are
/// left out and magnitudes are clamped to ±[`DRAWABLE`], so the span never overflows.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .map(|v| v.clamp(-DRAWABLE, DRAWABLE))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3).max(1e-12 * hi.abs().max(lo.abs()));
    (lo - pad, hi + pad)
}

/// A time interval to shade, and why: the pseudoinverse filter engaged, or an input was held
/// at its bound (by the law or the actuators).
#[derive(Clone, Copy)]
struct Event {
    from: f64,
    to: f64,
    color: RGBColor,
}

const FILTERED: RGBColor = RGBColor(255, 200, 120);
const SATURATED: RGBColor = RGBColor(190, 170, 230);
const FAILED: RGBColor = RGBColor(240, 120, 120);
const LOST: RGBColor = RGBColor(200, 0, 0);

/// The axis range of a panel: the whole data unless a few outliers would flatten the rest.
/// Then the range of the values between the 0.5 % and 99.5 % quantiles (with a margin), and
/// `true`: values beyond it are drawn at the edge and marked.
fn robust_range(values: &[f64]) -> ((f64, f64), bool) {
    let full = range(values.iter().copied());
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if sorted.len() < 200 {
        return (full, false);
    }
    sorted.sort_by(f64::total_cmp);
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    let (a, b) = (at(0.005), at(0.995));
    let (lo, hi) = (sorted[0], sorted[sorted.len() - 1]);
    let spread = (b - a).max(1e-9 * lo.abs().max(hi.abs())).max(1e-300);
    if hi - lo <= 4.0 * spread {
        return (full, false);
    }
    (range([a - 0.25 * spread, b + 0.25 * spread].into_iter()), true)
}

/// The time intervals where `active` holds.
pub(crate) fn spans(t: &[f64], active: &[bool]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = None;
    for (k, &on) in active.iter().enumerate() {
        match (on, start) {
            (true, None) => start = Some(t[k]),
            (false, Some(s)) => {
                out.push((s, t[k]));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(&end)) = (start, t.last()) {
        out.push((s, end));
    }
    out
}

/// Intervals where `active(row)` holds, as shaded events.
fn intervals(t: &[f64], active: &[bool], color: RGBColor) -> Vec<Event> {
    spans(t, active).into_iter().map(|(from, to)| Event { from, to, color }).collect()
}

/// The filter and saturation events of a log.
fn events(log: &Log) -> Vec<Event> {
    let t = log.column("t").unwrap_or_default();
    let flag = |name: &str| log.column(name).map(|v| v.iter().map(|x| *x > 0.5).collect::<Vec<_>>());
    let mut out = Vec::new();
    if let Some(f) = flag("filtered") {
        out.extend(intervals(&t, &f, FILTERED));
    }
    if let Some(f) = flag("failed") {
        out.extend(intervals(&t, &f, FAILED));
    }
    let sat = flag("saturated").unwrap_or_else(|| vec![false; t.len()]);
    let clamped = flag("clamped").unwrap_or_else(|| vec![false; t.len()]);
    let either: Vec<bool> = sat.iter().zip(&clamped).map(|(a, b)| *a || *b).collect();
    out.extend(intervals(&t, &either, SATURATED));
    out
}

/// A logged name as mathematics: Greek letters for their names, subscript digits, a velocity
/// as a derivative (`theta1_dot` → dθ₁/dt; the plotting font draws no combining dot),
/// `e_<t>` → e(t), `sqrt_det_aat` → √det AAᵀ.
pub fn pretty(name: &str) -> String {
    const GREEK: [(&str, &str); 12] = [
        ("theta", "θ"),
        ("phi", "φ"),
        ("omega", "ω"),
        ("psi", "ψ"),
        ("alpha", "α"),
        ("beta", "β"),
        ("gamma", "γ"),
        ("delta", "δ"),
        ("lambda", "λ"),
        ("sigma", "σ"),
        ("rho", "ρ"),
        ("tau", "τ"),
    ];
    match name {
        "sqrt_det_aat" => return "√det AAᵀ".to_string(),
        "e_position" => return "‖p_d − p‖".to_string(),
        "e_orientation" => return "∠(R_d Rᵀ)".to_string(),
        _ => {}
    }
    if let Some(task) = name.strip_prefix("e_") {
        return format!("e({})", pretty(task));
    }
    let (base, dot) = match name.strip_suffix("_dot") {
        Some(b) => (b, true),
        None => (name, false),
    };
    let mut out = String::new();
    let mut rest = base;
    if let Some((word, letter)) = GREEK.iter().find(|(w, _)| rest.starts_with(w)) {
        out.push_str(letter);
        rest = &rest[word.len()..];
    } else if let Some(c) = rest.chars().next() {
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    // Digits right after the symbol become subscripts; `_x` stays as written.
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    for d in digits.chars() {
        out.push(char::from_u32(0x2080 + d.to_digit(10).unwrap_or(0)).unwrap_or(d));
    }
    out.push_str(&rest[digits.len()..]);
    if dot {
        format!("d{out}/dt")
    } else {
        out
    }
}

/// A tick label with the precision the axis span needs, never `-0`.
fn tick(v: f64, span: f64) -> String {
    let decimals = if span > 0.0 { (1.0 - span.log10().floor()).clamp(0.0, 6.0) as usize } else { 2 };
    let text = format!("{v:.decimals$}");
    // -0.000 and the like: the sign of a zero is noise.
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

/// One panel of time series: `(label, values)` against `t`, with `events` shaded behind.
/// Series alternate solid and dashed lines as well as colours, so that one drawn over another
/// stays visible and the figure reads in black and white.
fn time_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    y_label: &str,
    t: &[f64],
    series: &[(String, Vec<f64>)],
    events: &[Event],
    lost: Option<f64>,
) -> Result<(), String> {
    let all: Vec<f64> = series.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    let ((y0, y1), clipped) = robust_range(&all);
    let t_end = t.last().copied().unwrap_or(1.0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        // Room for the last time tick, which is centred on the right edge.
        .margin_right(28)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_end, y0..y1)
        .map_err(err)?;
    let (y_span, t_span) = (y1 - y0, t_end);
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .x_label_formatter(&|v| tick(*v, t_span))
        .y_label_formatter(&|v| tick(*v, y_span))
        .draw()
        .map_err(err)?;
    for e in events {
        chart
            .draw_series(std::iter::once(Rectangle::new([(e.from, y0), (e.to, y1)], e.color.mix(0.35).filled())))
            .map_err(err)?;
    }
    let shown = |c: RGBColor| events.iter().any(|e| e.color == c);
    for (c, label) in [(FILTERED, "filter active"), (SATURATED, "input at a bound"), (FAILED, "failed step")] {
        if shown(c) {
            chart
                .draw_series(std::iter::once(Rectangle::new([(0.0, y0), (0.0, y0)], c.mix(0.35).filled())))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], c.mix(0.6).filled()));
        }
    }
    for (i, (label, values)) in series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        // Every 10th sample is plenty for a 30 s run at 1 kHz and keeps the files small.
        let stride = (t.len() / 3000).max(1);
        // Values beyond the axis (clamped outliers, overflows, NaN) are drawn at its edge.
        let points: Vec<(f64, f64)> = t
            .iter()
            .zip(values)
            .step_by(stride)
            .map(|(a, b)| (*a, if b.is_nan() { y1 } else { b.clamp(y0, y1) }))
            .collect();
        // Two lines one pixel apart instead of one 2-pixel line: the plotting library draws a
        // wide, nearly vertical segment far beyond its ends (out of the panel).
        let pixel = t_end / f64::from(area.dim_in_pixel().0.max(1));
        let shifted: Vec<(f64, f64)> = points.iter().map(|&(a, b)| (a + pixel, b)).collect();
        let style = color.stroke_width(1);
        let drawn = if i % 2 == 0 {
            chart.draw_series(LineSeries::new(shifted, style)).map_err(err)?;
            chart.draw_series(LineSeries::new(points, style)).map_err(err)?
        } else {
            chart.draw_series(DashedLineSeries::new(shifted, 10, 6, style)).map_err(err)?;
            chart.draw_series(DashedLineSeries::new(points, 10, 6, style)).map_err(err)?
        };
        let style = color.stroke_width(2);
        let dashed = i % 2 == 1;
        drawn.label(pretty(label)).legend(move |(x, y)| {
            // Two strokes: with a gap for a dashed series, joined for a solid one.
            let gap = if dashed { 5 } else { 0 };
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (8, 0)], style)
                + PathElement::new(vec![(8 + gap, 0), (20, 0)], style)
        });
    }
    if clipped {
        // A triangle at the edge where a series leaves the axis: outliers are shown, not
        // scaled to.
        let stride = (t.len() / 400).max(1);
        let beyond: Vec<_> = series
            .iter()
            .enumerate()
            .flat_map(|(i, (_, values))| {
                let color = COLORS[i % COLORS.len()];
                t.iter().zip(values).step_by(stride).filter(|(_, v)| !(y0..=y1).contains(*v)).map(move |(a, v)| {
                    let y = if *v < y0 { y0 } else { y1 };
                    TriangleMarker::new((*a, y), 5, color.filled())
                })
            })
            .collect();
        chart
            .draw_series(beyond)
            .map_err(err)?
            .label("beyond the axis")
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 5, BLACK.filled()));
    }
    if let Some(at) = lost {
        let style = LOST.stroke_width(1);
        for dx in [0.0, t_end / f64::from(area.dim_in_pixel().0.max(1))] {
            chart.draw_series(DashedLineSeries::new([(at + dx, y0), (at + dx, y1)], 6, 4, style)).map_err(err)?;
        }
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(err)?
            .label(format!("tracking lost, t = {at:.2} s"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LOST.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    Ok(())
}

fn columns(log: &Log, names: &[String]) -> Vec<(String, Vec<f64>)> {
    names.iter().filter_map(|n| log.column(n).map(|v| (n.clone(), v))).collect()
}

/// Names grouped by unit, in order of first appearance: (unit label, names).
pub(crate) fn by_unit(names: &[&str], units: &[&str]) -> Vec<(String, Vec<String>)> {
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    for (n, u) in names.iter().zip(units) {
        let label = if u.is_empty() { String::new() } else { format!("[{u}]") };
        match out.iter_mut().find(|(l, _)| *l == label) {
            Some((_, v)) => v.push(n.to_string()),
            None => out.push((label, vec![n.to_string()])),
        }
    }
    out
}

/// When tracking was lost, as the summary says.
fn tracking_lost(log: &Log, entry: &dyn Model) -> Option<f64> {
    let d = entry.dims();
    crate::summary::summarize(log, &entry.inputs(), d.nm, d.mp).tracking_lost
}

/// `errors.png`: task errors, one panel per unit (left), and H, or sqrt(det A Aᵀ) for law
/// (10) (right).
fn errors(path: &Path, log: &Log, entry: &dyn Model, title: &str) -> Result<(), String> {
    let task = entry.task();
    let names: Vec<String> = task.iter().map(|n| format!("e_{n}")).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut groups = by_unit(&names, &entry.task_units());
    // A spatial pose's orientation error as one angle (either form): the angle of R_d Rᵀ.
    if log.column("e_orientation").is_some() {
        groups.push(("[rad]".to_string(), vec!["e_orientation".to_string()]));
    }
    let root = BitMapBackend::new(path, (1200, 450 * groups.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (left, right) = root.split_horizontally(600);
    let t = log.column("t").unwrap_or_default();
    let (ev, lost) = (events(log), tracking_lost(log, entry));
    for (area, (unit, names)) in left.split_evenly((groups.len(), 1)).iter().zip(&groups) {
        let what = match (unit.as_str(), names.first().map(String::as_str)) {
            (_, Some("e_orientation")) => "orientation error, angle of R_d Rᵀ",
            ("[rad]", _) => "orientation errors",
            _ => "task errors",
        };
        time_panel(area, &format!("{title}: {what}"), unit, &t, &columns(log, names), &ev, lost)?;
    }
    let measure = if log.column("sqrt_det_aat").is_some() { "sqrt_det_aat" } else { "H" };
    let label = if measure == "H" { "manipulability H" } else { "sqrt(det A Aᵀ)" };
    let right = right.shrink((0, 0), (600, 450));
    time_panel(&right, &format!("{title}: {label}"), "", &t, &columns(log, &[measure.to_string()]), &ev, lost)?;
    root.present().map_err(err)
}

/// `inputs.png`: arm joint velocities, driving inputs and steering rates, one panel per
/// kind and unit.
fn inputs(path: &Path, log: &Log, entry: &dyn Model, title: &str) -> Result<(), String> {
    let d = entry.dims();
    let (inputs, units) = (entry.inputs(), entry.input_units());
    let (nm, np) = (d.nm, d.nm + d.mp);
    let mut panels: Vec<(String, String, Vec<String>)> = Vec::new();
    for (what, range) in [("arm inputs", 0..nm), ("driving inputs", nm..np), ("steering rates", np..inputs.len())] {
        for (unit, names) in by_unit(&inputs[range.clone()], &units[range]) {
            panels.push((what.to_string(), unit, names));
        }
    }
    let root = BitMapBackend::new(path, (900, 300 * panels.len().max(1) as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let t = log.column("t").unwrap_or_default();
    let (ev, lost) = (events(log), tracking_lost(log, entry));
    for (area, (what, unit, names)) in root.split_evenly((panels.len().max(1), 1)).iter().zip(&panels) {
        time_panel(area, &format!("{title}: {what}"), unit, &t, &columns(log, names), &ev, lost)?;
    }
    root.present().map_err(err)
}

/// `wheels.png`, for a base with wheels: every built wheel's angle, steering rate, rim speed and
/// rotation rate, and every castor's angle and swivel rate (the log's wheel columns), one panel
/// per quantity, with the physical wheels' steering limits as the model's limits hold them.
fn wheels(path: &Path, log: &Log, entry: &dyn Model, title: &str) -> Result<(), String> {
    let info = entry.wheel_info();
    let each = |suffix: &str| info.wheels.iter().map(|w| format!("{w}_{suffix}")).collect::<Vec<_>>();
    let mut panels: Vec<(&str, &str, Vec<String>)> = vec![
        ("wheel angles", "[rad]", each("angle")),
        ("wheel steering rates", "[rad/s]", each("steering_rate")),
        ("wheel rim speeds", "[m/s]", each("speed")),
    ];
    if info.has_rates {
        panels.push(("wheel rotation rates", "[rad/s]", each("rate")));
    }
    if !info.castors.is_empty() {
        panels.push(("castor angles", "[rad]", info.castor_angles.clone()));
        let rates = info.castors.iter().map(|c| format!("{c}_swivel_rate")).collect();
        panels.push(("castor swivel rates", "[rad/s]", rates));
    }
    // Only the wheels that move: a fixed wheel's angle and steering rate are 0 throughout.
    for (_, _, names) in &mut panels {
        names.retain(|n| log.column(n).is_some_and(|c| c.iter().any(|x| *x != 0.0)));
    }
    panels.retain(|(_, _, names)| !names.is_empty());
    if panels.is_empty() {
        return Ok(());
    }
    let root = BitMapBackend::new(path, (900, 300 * panels.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let t = log.column("t").unwrap_or_default();
    let (ev, lost) = (events(log), tracking_lost(log, entry));
    for (area, (what, unit, names)) in root.split_evenly((panels.len(), 1)).iter().zip(&panels) {
        time_panel(area, &format!("{title}: {what}"), unit, &t, &columns(log, names), &ev, lost)?;
    }
    root.present().map_err(err)
}

/// A polyline in the world plane.
pub(crate) type Polyline = Vec<(f64, f64)>;

/// Outline of the body (with its axles) and of its wheels in the world plane.
pub(crate) fn robot_outline(s: &Sketch) -> (Vec<Polyline>, Vec<Polyline>) {
    let mut body = Vec::new();
    let mut wheels = Vec::new();
    let length = s.body.map_or(0.5, |b| b[3].abs().max(0.1));
    let half_width = 0.3 * length;
    let wheel = 0.15 * length;
    let at = |x: f64, y: f64, psi: f64, dx: f64, dy: f64| {
        (x + dx * psi.cos() - dy * psi.sin(), y + dx * psi.sin() + dy * psi.cos())
    };
    // Wheel centres in the body frame: on the centre line they stand for an axle (car and
    // Cycab bicycle models), elsewhere for themselves (Justin-like, differential drive).
    let (bx, by, th) = s.body.map_or((0.0, 0.0, 0.0), |b| (b[0], b[1], b[2]));
    let local: Vec<(f64, f64)> = s
        .wheels
        .iter()
        .map(|&[wx, wy, _]| {
            let (dx, dy) = (wx - bx, wy - by);
            (dx * th.cos() + dy * th.sin(), -dx * th.sin() + dy * th.cos())
        })
        .collect();
    let on_axis = |(_, ly): (f64, f64)| ly.abs() < 1e-9;
    if s.body.is_some() {
        // The wheels' extent along the body, at least `length` long (a differential drive's
        // wheels share one axle), and at least the axles' width across.
        let (mut x0, mut x1) = local.first().map_or((0.0, length), |&(lx, _)| (lx, lx));
        let (mut y0, mut y1) = (-half_width, half_width);
        for &(lx, ly) in &local {
            (x0, x1, y0, y1) = (x0.min(lx), x1.max(lx), y0.min(ly), y1.max(ly));
        }
        if x1 - x0 < length {
            let mid = 0.5 * (x0 + x1);
            (x0, x1) = (mid - 0.5 * length, mid + 0.5 * length);
        }
        let m = 0.25 * length;
        let corners = [(x0 - m, y0), (x1 + m, y0), (x1 + m, y1), (x0 - m, y1), (x0 - m, y0)];
        body.push(corners.iter().map(|&(dx, dy)| at(bx, by, th, dx, dy)).collect());
        // The axles, from the body's centre line to both sides.
        for (&[wx, wy, _], &l) in s.wheels.iter().zip(&local) {
            if on_axis(l) {
                body.push(vec![at(wx, wy, th, 0.0, -half_width), at(wx, wy, th, 0.0, half_width)]);
            }
        }
    }
    for (&[wx, wy, psi], &l) in s.wheels.iter().zip(&local) {
        // Turned by its own heading ψ; an axle has a wheel on each side.
        let sides: &[f64] = if on_axis(l) { &[-half_width, half_width] } else { &[0.0] };
        for &side in sides {
            let (cx, cy) = at(wx, wy, th, 0.0, side);
            wheels.push(vec![at(cx, cy, psi, -wheel, 0.0), at(cx, cy, psi, wheel, 0.0)]);
        }
    }
    (body, wheels)
}

/// The configuration at row k of the log, its columns read once (each read copies a column).
fn configuration_at(log: &Log, names: &[impl AsRef<str>]) -> impl Fn(usize) -> Vec<f64> {
    let columns: Vec<Option<Vec<f64>>> = names.iter().map(|n| log.column(n.as_ref())).collect();
    move |k| columns.iter().map(|c| c.as_ref().map_or(0.0, |c| c[k])).collect()
}

/// `motion.png`: four snapshots at 0, T/3, 2T/3 and T.
fn motion(path: &Path, log: &Log, entry: &dyn Model, title: &str) -> Result<(), String> {
    let d = entry.dims();
    let task = entry.task();
    let configuration = entry.configuration();
    let t = log.column("t").unwrap_or_default();
    let q_of = configuration_at(log, &configuration);
    let sketches: Vec<Sketch> =
        (0..t.len()).step_by((t.len() / 600).max(1)).map(|k| entry.sketch(&q_of(k))).collect::<Result<_, _>>()?;
    let desired: Vec<(f64, f64)> = if d.nt >= 2 {
        let (xd, yd) = (log.column(&format!("{}_d", task[0])), log.column(&format!("{}_d", task[1])));
        xd.zip(yd).map(|(x, y)| x.into_iter().zip(y).step_by(20).collect()).unwrap_or_default()
    } else {
        Vec::new()
    };
    // One frame for all panels with equal scales on both axes.
    let mut xs: Vec<f64> = desired.iter().map(|p| p.0).collect();
    let mut ys: Vec<f64> = desired.iter().map(|p| p.1).collect();
    for s in &sketches {
        let (body, wheels) = robot_outline(s);
        for p in body.iter().chain(&wheels).flatten() {
            xs.push(p.0);
            ys.push(p.1);
        }
        for p in &s.links {
            xs.push(p[0]);
            ys.push(p[1]);
        }
    }
    let ((x0, x1), (y0, y1)) = (range(xs.into_iter()), range(ys.into_iter()));
    let span = (x1 - x0).max(y1 - y0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let (x0, x1, y0, y1) = (cx - span / 2.0, cx + span / 2.0, cy - span / 2.0, cy + span / 2.0);

    // Points beyond the frame (overflowed coordinates) are drawn at its edge.
    let clip = move |(x, y): (f64, f64)| (x.clamp(x0, x1), y.clamp(y0, y1));
    let root = BitMapBackend::new(path, (1000, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let panels = root.split_evenly((2, 2));
    let n = sketches.len();
    for (panel, frac) in panels.iter().zip([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]) {
        let k = ((n - 1) as f64 * frac).round() as usize;
        let time = t[(k * (t.len() / 600).max(1)).min(t.len() - 1)];
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{title}, t = {time:.1} s"), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart.configure_mesh().x_desc("x [m]").y_desc("y [m]").label_style(("sans-serif", 12)).draw().map_err(err)?;
        chart
            .draw_series(LineSeries::new(desired.iter().copied().map(clip), RGBColor(150, 150, 150).stroke_width(2)))
            .map_err(err)?;
        let trace = sketches[..=k].iter().filter_map(|s| s.links.last().map(|p| clip((p[0], p[1]))));
        chart.draw_series(LineSeries::new(trace, COLORS[0].stroke_width(2))).map_err(err)?;
        let s = &sketches[k];
        let (body, wheels) = robot_outline(s);
        for line in body {
            chart.draw_series(LineSeries::new(line.into_iter().map(clip), BLACK.stroke_width(2))).map_err(err)?;
        }
        for line in wheels {
            chart.draw_series(LineSeries::new(line.into_iter().map(clip), BLACK.stroke_width(6))).map_err(err)?;
        }
        let arm: Vec<(f64, f64)> = s.links.iter().map(|p| clip((p[0], p[1]))).collect();
        chart.draw_series(LineSeries::new(arm.iter().copied(), COLORS[1].stroke_width(4))).map_err(err)?;
        chart.draw_series(arm.iter().map(|&p| Circle::new(p, 4, COLORS[1].filled()))).map_err(err)?;
    }
    root.present().map_err(err)
}

/// `side.png`, for a spatial arm: the same four instants seen from the side (the world's
/// x–z plane), where the arm's motion in height shows.
fn side(path: &Path, log: &Log, entry: &dyn Model, title: &str) -> Result<(), String> {
    let task = entry.task();
    let configuration = entry.configuration();
    let t = log.column("t").unwrap_or_default();
    let stride = (t.len() / 600).max(1);
    let q_of = configuration_at(log, &configuration);
    let sketches: Vec<Sketch> =
        (0..t.len()).step_by(stride).map(|k| entry.sketch(&q_of(k))).collect::<Result<_, _>>()?;
    // The desired path in x–z when the task has a height.
    let desired: Vec<(f64, f64)> = match task.iter().position(|n| *n == "z_ee") {
        Some(iz) => {
            let (xd, zd) = (log.column(&format!("{}_d", task[0])), log.column(&format!("{}_d", task[iz])));
            xd.zip(zd).map(|(x, z)| x.into_iter().zip(z).step_by(20).collect()).unwrap_or_default()
        }
        None => Vec::new(),
    };
    let arm_points =
        |s: &Sketch| -> Vec<(f64, f64)> { s.links.iter().zip(&s.heights).map(|(p, &z)| (p[0], z)).collect() };
    let mut xs: Vec<f64> = desired.iter().map(|p| p.0).collect();
    let mut zs: Vec<f64> = desired.iter().map(|p| p.1).chain([0.0]).collect();
    for s in &sketches {
        let (body, wheels) = robot_outline(s);
        xs.extend(body.iter().chain(&wheels).flatten().map(|p| p.0));
        for (x, z) in arm_points(s) {
            xs.push(x);
            zs.push(z);
        }
    }
    let ((x0, x1), (z0, z1)) = (range(xs.into_iter()), range(zs.into_iter()));
    let span = (x1 - x0).max(z1 - z0);
    let (cx, cz) = ((x0 + x1) / 2.0, (z0 + z1) / 2.0);
    let (x0, x1, z0, z1) = (cx - span / 2.0, cx + span / 2.0, cz - span / 2.0, cz + span / 2.0);
    let clip = move |(x, z): (f64, f64)| (x.clamp(x0, x1), z.clamp(z0, z1));

    let root = BitMapBackend::new(path, (1000, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let n = sketches.len();
    for (panel, frac) in root.split_evenly((2, 2)).iter().zip([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]) {
        let k = ((n - 1) as f64 * frac).round() as usize;
        let time = t[(k * stride).min(t.len() - 1)];
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{title}, side view, t = {time:.1} s"), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(x0..x1, z0..z1)
            .map_err(err)?;
        chart.configure_mesh().x_desc("x [m]").y_desc("z [m]").label_style(("sans-serif", 12)).draw().map_err(err)?;
        chart.draw_series(LineSeries::new([clip((x0, 0.0)), clip((x1, 0.0))], BLACK.stroke_width(1))).map_err(err)?;
        chart
            .draw_series(LineSeries::new(desired.iter().copied().map(clip), RGBColor(150, 150, 150).stroke_width(2)))
            .map_err(err)?;
        let trace = sketches[..=k].iter().filter_map(|s| arm_points(s).last().copied().map(clip));
        chart.draw_series(LineSeries::new(trace, COLORS[0].stroke_width(2))).map_err(err)?;
        let s = &sketches[k];
        // The base on the ground: its extent along x, and its wheels.
        let (body, wheels) = robot_outline(s);
        let (bx0, bx1) = range(body.iter().flatten().map(|p| p.0));
        chart.draw_series(LineSeries::new([clip((bx0, 0.0)), clip((bx1, 0.0))], BLACK.stroke_width(8))).map_err(err)?;
        for line in wheels {
            let (wx0, wx1) = range(line.iter().map(|p| p.0));
            chart
                .draw_series(std::iter::once(Circle::new(clip(((wx0 + wx1) / 2.0, 0.0)), 6, BLACK.filled())))
                .map_err(err)?;
        }
        let arm: Vec<(f64, f64)> = arm_points(s).into_iter().map(clip).collect();
        chart.draw_series(LineSeries::new(arm.iter().copied(), COLORS[1].stroke_width(4))).map_err(err)?;
        chart.draw_series(arm.iter().map(|&p| Circle::new(p, 4, COLORS[1].filled()))).map_err(err)?;
    }
    root.present().map_err(err)
}

/// Writes `errors.png`, `inputs.png` and `motion.png` of a run into `dir`, `side.png` for a
/// spatial arm and `wheels.png` for a base with wheels.
pub fn figures(dir: &Path, log: &Log, entry: &dyn Model, title: &str) -> Result<(), String> {
    register_font()?;
    // The plotting library opens the files itself: whatever is there (a link to elsewhere
    // included) is removed first, so that it writes new files in `dir`.
    for name in ["errors.png", "inputs.png", "motion.png", "side.png", "wheels.png"] {
        crate::output::clear(&dir.join(name))?;
    }
    // The plotting library asserts on what it cannot draw; such a run still has its log and
    // summary, so a figure that cannot be drawn is an error message, not an abort.
    let draw = || -> Result<(), String> {
        errors(&dir.join("errors.png"), log, entry, title)?;
        inputs(&dir.join("inputs.png"), log, entry, title)?;
        motion(&dir.join("motion.png"), log, entry, title)?;
        let spatial = entry.sketch(&vec![0.0; entry.dims().nq]).is_ok_and(|s| !s.heights.is_empty());
        if spatial {
            side(&dir.join("side.png"), log, entry, title)?;
        }
        let info = entry.wheel_info();
        if !(info.wheels.is_empty() && info.castors.is_empty()) {
            wheels(&dir.join("wheels.png"), log, entry, title)?;
        }
        Ok(())
    };
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(draw));
    std::panic::set_hook(hook);
    result.unwrap_or_else(|_| Err(format!("cannot draw the figures of {}: values out of range", dir.display())))
}

#[cfg(test)]
mod tests {
    use super::{pretty, tick};

    #[test]
    fn names_read_as_mathematics() {
        assert_eq!(pretty("theta1_dot"), "dθ₁/dt");
        assert_eq!(pretty("omega"), "ω");
        assert_eq!(pretty("phi_f"), "φ_f");
        assert_eq!(pretty("e_x_ee"), "e(x_ee)");
        assert_eq!(pretty("sqrt_det_aat"), "√det AAᵀ");
        assert_eq!(pretty("q12_dot"), "dq₁₂/dt");
        assert_eq!(pretty("v"), "v");
    }

    #[test]
    fn ticks_have_the_precision_of_the_span_and_no_negative_zero() {
        assert_eq!(tick(-0.0, 1.0), "0.0");
        assert_eq!(tick(-0.0001, 1.0), "0.0");
        assert_eq!(tick(30.0, 30.0), "30");
        assert_eq!(tick(-0.05, 0.2), "-0.05");
        assert_eq!(tick(20000.0, 40000.0), "20000");
    }
}
