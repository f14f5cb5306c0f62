//! The rows figures and reports are drawn from: every k-th row of a run, with k chosen so
//! that at most [`PLOT_ROWS`] are kept, and the last row. A one-step event on a row left out
//! (a failed step, the filter engaged, an input held or clamped at a bound) is carried by the
//! next row kept, so that it still shows. `nmm run` thins the rows it simulates and
//! `nmm report` the rows of `log.csv` the same way, so both draw the same page.

use crate::sim::{Log, Sink};

/// Largest number of rows the figures and reports are drawn from (a 30 s run at 1 kHz fits
/// whole).
pub const PLOT_ROWS: usize = 40_000;

/// Columns whose events a kept row carries for the rows left out before it: flags and
/// counts, merged by their largest value.
pub const EVENT_COLUMNS: [&str; 4] = ["failed", "filtered", "saturated", "clamped"];

/// A [`Sink`] keeping every `stride`-th row and the last, with the events of the others.
#[derive(Debug)]
pub struct Thinned {
    log: Log,
    stride: usize,
    seen: usize,
    events: Vec<usize>,
    /// The largest value of each event column over the rows left out since the last kept.
    carried: Vec<f64>,
    /// The last row seen, when it was left out.
    last: Option<Vec<f64>>,
}

impl Thinned {
    /// Thinning for a run of `rows` rows: every ⌈rows / PLOT_ROWS⌉-th is kept.
    pub fn new(rows: usize) -> Thinned {
        Thinned {
            log: Log::default(),
            stride: rows.div_ceil(PLOT_ROWS).max(1),
            seen: 0,
            events: Vec::new(),
            carried: Vec::new(),
            last: None,
        }
    }

    /// The kept rows, the last one included.
    pub fn finish(mut self) -> Log {
        if let Some(mut row) = self.last.take() {
            self.merge_into(&mut row);
            self.log.rows.push(row);
        }
        self.log
    }

    fn merge_into(&mut self, row: &mut [f64]) {
        for (c, carried) in self.events.iter().zip(&mut self.carried) {
            if carried.is_finite() && (row[*c].is_nan() || *carried > row[*c]) {
                row[*c] = *carried;
            }
            *carried = f64::NEG_INFINITY;
        }
    }
}

impl Sink for Thinned {
    fn columns(&mut self, columns: &[String]) -> Result<(), String> {
        // The run's own columns come last: look for them from the end.
        self.events = EVENT_COLUMNS.iter().filter_map(|name| columns.iter().rposition(|c| c == name)).collect();
        self.carried = vec![f64::NEG_INFINITY; self.events.len()];
        self.log.columns(columns)
    }

    fn row(&mut self, row: &[f64]) -> Result<(), String> {
        let k = self.seen;
        self.seen += 1;
        if k.checked_rem(self.stride) == Some(0) {
            let mut row = row.to_vec();
            self.merge_into(&mut row);
            self.log.rows.push(row);
            self.last = None;
        } else {
            for (c, carried) in self.events.iter().zip(&mut self.carried) {
                if row[*c] > *carried {
                    *carried = row[*c];
                }
            }
            match &mut self.last {
                Some(last) => {
                    last.clear();
                    last.extend_from_slice(row);
                }
                None => self.last = Some(row.to_vec()),
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thin(rows: usize, failed_at: usize) -> Log {
        let mut t = Thinned::new(rows);
        t.columns(&["t".to_string(), "x".to_string(), "failed".to_string()]).unwrap();
        for k in 0..rows {
            t.row(&[k as f64, 2.0 * k as f64, if k == failed_at { 1.0 } else { 0.0 }]).unwrap();
        }
        t.finish()
    }

    #[test]
    fn a_short_run_is_kept_whole() {
        let log = thin(30_001, 7);
        assert_eq!(log.rows.len(), 30_001);
        assert_eq!(log.rows[7][2], 1.0);
    }

    #[test]
    fn a_long_run_keeps_every_kth_row_the_last_and_the_events_of_the_others() {
        // 100,001 rows: every third is kept (33,334) and the last; a failed step on a row left
        // out shows on the next row kept.
        let log = thin(100_001, 10);
        assert_eq!(log.rows.len(), 33_334 + 1);
        assert_eq!(log.rows[3][0], 9.0);
        assert_eq!(log.rows[4][0], 12.0);
        assert_eq!(log.rows[4][2], 1.0, "the failed step at row 10 is lost");
        assert_eq!(log.rows.iter().filter(|r| r[2] == 1.0).count(), 1);
        assert_eq!(log.rows.last().unwrap()[0], 100_000.0);
        assert!(log.rows.len() <= PLOT_ROWS + 1);
    }
}
