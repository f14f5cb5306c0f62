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
    /// For a spatial pose task (either form): the largest and the last position error ‖p_d −
    /// p‖ (m) and orientation error, the angle of R_d Rᵀ (rad).
    pub pose_errors: Option<PoseErrors>,
}

/// Position and orientation errors of a spatial pose task over a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseErrors {
    /// Largest ‖p_d − p‖, m.
    pub max_position: f64,
    /// ‖p_d − p‖ at the last step, m.
    pub final_position: f64,
    /// Largest angle of R_d Rᵀ, rad.
    pub max_orientation: f64,
    /// The angle of R_d Rᵀ at the last step, rad.
    pub final_orientation: f64,
}

/// Where a spatial pose task's errors are in a row of the simulator's columns.
#[derive(Clone, Debug)]
pub(crate) enum PoseColumns {
    /// The geometric form: the error's rotation rows are the rotation vector of R_d Rᵀ.
    Geometric { position: [usize; 3], rotation: [usize; 3] },
    /// The Euler form: desired and actual yaw, pitch, roll.
    Euler { position: [usize; 3], desired: [usize; 3], actual: [usize; 3] },
}

/// R = Rz(yaw) Ry(pitch) Rx(roll).
fn zyx(yaw: f64, pitch: f64, roll: f64) -> nmm_runtime::nalgebra::Matrix3<f64> {
    use nmm_runtime::nalgebra::{Rotation3, Vector3};
    (Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), roll))
    .into_inner()
}

impl PoseColumns {
    /// The task's error columns, if the task is a spatial pose.
    pub(crate) fn find(columns: &[String]) -> Option<PoseColumns> {
        let at = |n: &str| columns.iter().position(|c| c == n);
        let three = |names: [&str; 3]| -> Option<[usize; 3]> { Some([at(names[0])?, at(names[1])?, at(names[2])?]) };
        let position = three(["e_x_ee", "e_y_ee", "e_z_ee"])?;
        if let Some(rotation) = three(["e_rx_ee", "e_ry_ee", "e_rz_ee"]) {
            return Some(PoseColumns::Geometric { position, rotation });
        }
        let desired = three(["yaw_ee_d", "pitch_ee_d", "roll_ee_d"])?;
        let actual = three(["yaw_ee", "pitch_ee", "roll_ee"])?;
        Some(PoseColumns::Euler { position, desired, actual })
    }

    /// (‖p_d − p‖, angle of R_d Rᵀ) of a row.
    pub(crate) fn errors(&self, row: &[f64]) -> (f64, f64) {
        let norm = |ix: &[usize; 3]| ix.iter().map(|&i| row[i] * row[i]).sum::<f64>().sqrt();
        match self {
            PoseColumns::Geometric { position, rotation } => (norm(position), norm(rotation)),
            PoseColumns::Euler { position, desired, actual } => {
                let r = |ix: &[usize; 3]| zyx(row[ix[0]], row[ix[1]], row[ix[2]]);
                let e = nmm_runtime::so3::log(&(r(desired) * r(actual).transpose()));
                (norm(position), e.norm())
            }
        }
    }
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
    /// The `e_position` and `e_orientation` columns of a pose task's log.
    pose: Option<(usize, usize)>,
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
            pose: None,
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
                pose_errors: None,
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
        self.pose = own("e_position").ok().zip(own("e_orientation").ok());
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
        if let Some((ip, io)) = self.pose {
            let (p, o) = (row[ip], row[io]);
            let e = self.s.pose_errors.get_or_insert(PoseErrors {
                max_position: 0.0,
                final_position: 0.0,
                max_orientation: 0.0,
                final_orientation: 0.0,
            });
            // NaN propagates into the maxima (f64::max would drop it).
            e.max_position = if p.is_nan() || p > e.max_position { p } else { e.max_position };
            e.max_orientation = if o.is_nan() || o > e.max_orientation { o } else { e.max_orientation };
            (e.final_position, e.final_orientation) = (p, o);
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
            "pose_errors": self.pose_errors.map(|e| serde_json::json!({
                "max_position_m": e.max_position,
                "final_position_m": e.final_position,
                "max_orientation_rad": e.max_orientation,
                "final_orientation_rad": e.final_orientation,
            })),
            "max_abs_input": self.max_input.iter().map(|(n, v)| (n.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
        })
    }
}
