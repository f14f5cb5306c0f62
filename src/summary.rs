//! The figures of a run that the table and `summary.json` report.

use crate::sim::Log;

/// Error above which tracking counts as lost (m), once it has been acquired (below
/// `ACQUIRED`): a tenth of the smallest link of the case study is far outside transient noise.
pub const LOST: f64 = 0.05;
pub const ACQUIRED: f64 = 0.01;

#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    pub rms_error: f64,
    pub final_error: f64,
    pub min_h: f64,
    pub min_h_time: f64,
    /// Smallest sqrt(det A Aᵀ) while the base moves (|v| > 0.05), law (10) only.
    pub min_sqrt_det_aat: Option<f64>,
    pub tracking_lost: Option<f64>,
    pub first_filtered: Option<f64>,
    pub failed_steps: usize,
    /// Largest |input| per input, by name.
    pub max_input: Vec<(String, f64)>,
}

/// `inputs` are the model's inputs in order, `drive` the names of the driving inputs u_p.
pub fn summarize(log: &Log, inputs: &[&str], drive: &[&str]) -> Summary {
    let col = |n: &str| log.column(n).unwrap_or_default();
    let (t, e, h) = (col("t"), col("e_norm"), col("H"));
    let rms_error = (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt();
    let (mut min_h, mut min_h_time) = (f64::INFINITY, 0.0);
    for (ti, hi) in t.iter().zip(&h) {
        if *hi < min_h {
            (min_h, min_h_time) = (*hi, *ti);
        }
    }
    let mut acquired = false;
    let mut tracking_lost = None;
    for (ti, ei) in t.iter().zip(&e) {
        if *ei < ACQUIRED {
            acquired = true;
        } else if acquired && *ei > LOST {
            tracking_lost = Some(*ti);
            break;
        }
    }
    let filtered = col("filtered");
    let first_filtered = t.iter().zip(&filtered).find(|(_, f)| **f > 0.5).map(|(t, _)| *t);
    let failed_steps = col("failed").iter().filter(|f| **f > 0.5).count();
    // While the base moves: some driving input above 0.05 (m/s or rad/s). None if it never does.
    let drives: Vec<Vec<f64>> = drive.iter().map(|n| col(n)).collect();
    let moving = |k: usize| drives.iter().any(|v| v.get(k).is_some_and(|x| x.abs() > 0.05));
    let min_sqrt_det_aat = log
        .column("sqrt_det_aat")
        .and_then(|d| d.iter().enumerate().filter(|(k, _)| moving(*k)).map(|(_, d)| *d).min_by(f64::total_cmp));
    let max_input = inputs.iter().map(|n| (n.to_string(), col(n).iter().fold(0.0f64, |m, x| m.max(x.abs())))).collect();
    Summary {
        rms_error,
        final_error: e.last().copied().unwrap_or(f64::NAN),
        min_h,
        min_h_time,
        min_sqrt_det_aat,
        tracking_lost,
        first_filtered,
        failed_steps,
        max_input,
    }
}

impl Summary {
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "rms_error": self.rms_error,
            "final_error": self.final_error,
            "min_h": self.min_h,
            "min_h_time": self.min_h_time,
            "min_sqrt_det_aat_while_moving": self.min_sqrt_det_aat,
            "tracking_lost": self.tracking_lost,
            "first_filtered": self.first_filtered,
            "failed_steps": self.failed_steps,
            "max_abs_input": self.max_input.iter().map(|(n, v)| (n.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
        })
    }
}
