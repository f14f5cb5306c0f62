//! The figures of a run that the table and `summary.json` report, computed as the rows
//! stream past ([`Summarizer`] is a [`Sink`]), so a run of any length needs no stored log.

use crate::sim::{Log, Sink};

/// Error above which tracking counts as lost (m), once it has been acquired (below
/// `ACQUIRED`): a tenth of the smallest link of the case study is far outside transient noise.
pub const LOST: f64 = 0.05;
/// Error below which tracking counts as acquired (m).
pub const ACQUIRED: f64 = 0.01;
/// A driving input above this (m/s or rad/s) means the base moves.
pub const MOVING: f64 = 0.05;

/// What a run achieved.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// RMS of ‖e‖ over every step.
    pub rms_error: f64,
    /// ‖e‖ at the last step.
    pub final_error: f64,
    /// Smallest manipulability H, and when.
    pub min_h: f64,
    /// Time of `min_h`.
    pub min_h_time: f64,
    /// Smallest sqrt(det A Aᵀ) while the base moves (|u_p| > [`MOVING`]), law (10) only.
    pub min_sqrt_det_aat: Option<f64>,
    /// First time ‖e‖ exceeded [`LOST`] after having been below [`ACQUIRED`].
    pub tracking_lost: Option<f64>,
    /// First time the pseudoinverse filter engaged.
    pub first_filtered: Option<f64>,
    /// Steps whose law failed (zero velocities applied).
    pub failed_steps: usize,
    /// First failed step's time.
    pub first_failed: Option<f64>,
    /// Largest |input| per input, by name.
    pub max_input: Vec<(String, f64)>,
    /// Largest |u_φ| over the steering inputs (0 without steering).
    pub max_steering_rate: f64,
    /// Fraction of the steps where the law held an input at a bound or the actuators clamped one.
    pub saturated_fraction: f64,
    /// Smallest task scale of the limited law (1 when the task was always met).
    pub min_scale: f64,
}

/// Builds a [`Summary`] from the rows of a run.
#[derive(Clone, Debug)]
pub struct Summarizer {
    inputs: Vec<String>,
    drive: Vec<String>,
    steering: Vec<String>,
    index: Indices,
    sum_sq: f64,
    rows: usize,
    saturated_rows: usize,
    acquired: bool,
    s: Summary,
}

#[derive(Clone, Debug, Default)]
struct Indices {
    t: usize,
    e: usize,
    h: usize,
    filtered: usize,
    failed: usize,
    sqrt_det: Option<usize>,
    saturated: Option<usize>,
    clamped: Option<usize>,
    scale: Option<usize>,
    inputs: Vec<usize>,
    drive: Vec<usize>,
    steering: Vec<usize>,
}

impl Summarizer {
    /// `inputs` are the model's inputs in order; `nm` and `mp` the numbers of arm and driving
    /// inputs (the rest steer).
    pub fn new(inputs: &[&str], nm: usize, mp: usize) -> Summarizer {
        Summarizer {
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            drive: inputs[nm..nm + mp].iter().map(|s| s.to_string()).collect(),
            steering: inputs[nm + mp..].iter().map(|s| s.to_string()).collect(),
            index: Indices::default(),
            sum_sq: 0.0,
            rows: 0,
            saturated_rows: 0,
            acquired: false,
            s: Summary {
                rms_error: f64::NAN,
                final_error: f64::NAN,
                min_h: f64::INFINITY,
                min_h_time: 0.0,
                min_sqrt_det_aat: None,
                tracking_lost: None,
                first_filtered: None,
                failed_steps: 0,
                first_failed: None,
                max_input: inputs.iter().map(|n| (n.to_string(), 0.0)).collect(),
                max_steering_rate: 0.0,
                saturated_fraction: 0.0,
                min_scale: 1.0,
            },
        }
    }

    /// The summary of the rows seen so far.
    pub fn finish(&self) -> Summary {
        let mut s = self.s.clone();
        s.rms_error = (self.sum_sq / self.rows.max(1) as f64).sqrt();
        s.saturated_fraction = self.saturated_rows as f64 / self.rows.max(1) as f64;
        s
    }
}

impl Sink for Summarizer {
    fn columns(&mut self, columns: &[String]) -> Result<(), String> {
        let find = |n: &str| columns.iter().position(|c| c == n).ok_or_else(|| format!("the log has no column `{n}`"));
        // The run's own columns are the first (`t`) and the last ones: found there, so that
        // no variable's column is read for them (the loader also refuses such names).
        let own = |n: &str| columns.iter().rposition(|c| c == n).ok_or_else(|| format!("the log has no column `{n}`"));
        if columns.first().map(String::as_str) != Some("t") {
            return Err("the log's first column is not `t`".to_string());
        }
        self.index = Indices {
            t: 0,
            e: own("e_norm")?,
            h: own("H")?,
            filtered: own("filtered")?,
            failed: own("failed")?,
            sqrt_det: own("sqrt_det_aat").ok(),
            saturated: own("saturated").ok(),
            clamped: own("clamped").ok(),
            scale: own("scale").ok(),
            inputs: self.inputs.iter().map(|n| find(n)).collect::<Result<_, _>>()?,
            drive: self.drive.iter().map(|n| find(n)).collect::<Result<_, _>>()?,
            steering: self.steering.iter().map(|n| find(n)).collect::<Result<_, _>>()?,
        };
        Ok(())
    }

    fn row(&mut self, row: &[f64]) -> Result<(), String> {
        let ix = &self.index;
        let (t, e, h) = (row[ix.t], row[ix.e], row[ix.h]);
        self.rows += 1;
        self.sum_sq += e * e;
        self.s.final_error = e;
        // NaN compares false: a NaN H is not a minimum, but it is not hidden either (the
        // failed column and the log show it).
        if h < self.s.min_h {
            (self.s.min_h, self.s.min_h_time) = (h, t);
        }
        if e < ACQUIRED {
            self.acquired = true;
        } else if self.acquired && self.s.tracking_lost.is_none() && (e.is_nan() || e > LOST) {
            self.s.tracking_lost = Some(t);
        }
        if row[ix.filtered] > 0.5 && self.s.first_filtered.is_none() {
            self.s.first_filtered = Some(t);
        }
        if row[ix.failed] > 0.5 {
            self.s.failed_steps += 1;
            self.s.first_failed.get_or_insert(t);
        }
        if let Some(k) = ix.sqrt_det {
            let moving = ix.drive.iter().any(|&i| row[i].abs() > MOVING);
            if moving && row[k].is_finite() {
                let m = self.s.min_sqrt_det_aat.get_or_insert(row[k]);
                *m = m.min(row[k]);
            }
        }
        for (slot, &i) in self.s.max_input.iter_mut().zip(&ix.inputs) {
            slot.1 = slot.1.max(row[i].abs());
        }
        for &i in &ix.steering {
            self.s.max_steering_rate = self.s.max_steering_rate.max(row[i].abs());
        }
        let count = |k: Option<usize>| k.map_or(0.0, |k| row[k]);
        if count(ix.saturated) > 0.0 || count(ix.clamped) > 0.0 {
            self.saturated_rows += 1;
        }
        if let Some(k) = ix.scale {
            if row[k] < self.s.min_scale {
                self.s.min_scale = row[k];
            }
        }
        Ok(())
    }
}

/// The summary of a log in memory. `inputs` are the model's inputs in order; `nm` and `mp`
/// the numbers of arm and driving inputs.
pub fn summarize(log: &Log, inputs: &[&str], nm: usize, mp: usize) -> Summary {
    let mut s = Summarizer::new(inputs, nm, mp);
    if s.columns(&log.columns).is_ok() {
        for row in &log.rows {
            let _ = s.row(row);
        }
    }
    s.finish()
}

impl Summary {
    /// The summary as `summary.json` writes it.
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
            "first_failed": self.first_failed,
            "max_steering_rate": self.max_steering_rate,
            "saturated_fraction": self.saturated_fraction,
            "min_scale": self.min_scale,
            "max_abs_input": self.max_input.iter().map(|(n, v)| (n.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
        })
    }
}
