//! Where a run is: simulated time against its target, steps per second and the time left.
//!
//! An engine's [`Tracker`] is told the step the run has reached; it keeps a rate over the last
//! few seconds of wall time, shows `run 4.20/20.30 s, 11.3 k steps/s, eta 23 min` on a
//! terminal's progress bar (when it has one) and writes the same as a [`RunProgress`] record to
//! `<run dir>/progress.json` (atomically, at most every [`WRITE_EVERY`] and at each
//! checkpoint), so that `shaker status` can say where a running point is, and where an
//! interrupted one stopped and will resume (its last checkpoint), without touching the run.
//! A finished run removes the record.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// File name of the record inside a run directory.
pub const PROGRESS_FILE: &str = "progress.json";

/// Shortest wall time between two writes of the record.
pub const WRITE_EVERY: Duration = Duration::from_secs(2);

/// Wall time over which the rate is measured (the last completed window).
const RATE_WINDOW: Duration = Duration::from_secs(5);

/// The record of a run in progress.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunProgress {
    /// Step reached and last step of the run (settling included).
    pub step: u64,
    pub last_step: u64,
    /// Simulated time reached and the run's end [s] (step x dt).
    pub time: f64,
    pub end_time: f64,
    /// Steps per wall second over the last few seconds (0 until measured).
    pub steps_per_s: f64,
    /// Simulated time of the last checkpoint, where a resumed run continues [s].
    pub checkpoint_time: Option<f64>,
    /// Unix time of this record [s].
    pub updated: u64,
}

impl RunProgress {
    /// Wall seconds left at the measured rate, when it has been measured.
    pub fn eta_s(&self) -> Option<f64> {
        (self.steps_per_s > 0.0)
            .then(|| self.last_step.saturating_sub(self.step) as f64 / self.steps_per_s)
    }

    /// Simulated seconds per wall hour at the measured rate.
    pub fn sim_s_per_hour(&self) -> f64 {
        let dt = if self.last_step > 0 {
            self.end_time / self.last_step as f64
        } else {
            0.0
        };
        self.steps_per_s * dt * 3600.0
    }

    /// `4.20/20.30 s simulated, 11.3 k steps/s (31 s per hour), eta 23 min`.
    pub fn describe(&self) -> String {
        let mut s = format!("{:.2}/{:.2} s simulated", self.time, self.end_time);
        if self.steps_per_s > 0.0 {
            s.push_str(&format!(
                ", {:.1} k steps/s ({:.0} s per hour)",
                self.steps_per_s / 1e3,
                self.sim_s_per_hour()
            ));
        }
        if let Some(eta) = self.eta_s() {
            s.push_str(&format!(", eta {}", duration_words(eta)));
        }
        s
    }

    /// For an interrupted run: where it stopped and where it resumes.
    pub fn describe_interrupted(&self) -> String {
        let mut s = format!(
            "stopped at {:.2}/{:.2} s simulated",
            self.time, self.end_time
        );
        match self.checkpoint_time {
            Some(t) => s.push_str(&format!("; resumes from the checkpoint at {t:.2} s")),
            None => s.push_str("; no checkpoint yet: restarts from the beginning"),
        }
        if let Some(eta) = self.eta_s().map(|_| {
            let from = self.checkpoint_time.unwrap_or(0.0);
            let left = (self.end_time - from).max(0.0) / self.end_time.max(f64::MIN_POSITIVE)
                * self.last_step as f64;
            left / self.steps_per_s
        }) {
            s.push_str(&format!(
                " (about {} left at the last rate)",
                duration_words(eta)
            ));
        }
        s
    }
}

/// `45 s`, `23 min`, `3.2 h`, `2.1 d`.
pub fn duration_words(s: f64) -> String {
    if !s.is_finite() {
        "unknown".into()
    } else if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} d", s / 86_400.0)
    }
}

/// The record in a run directory, if there is one (a damaged record reads as none).
pub fn read(run_dir: &Path) -> Option<RunProgress> {
    let text = std::fs::read_to_string(run_dir.join(PROGRESS_FILE)).ok()?;
    serde_json::from_str(&text).ok()
}

/// Follows one run: the rate, the terminal bar's message and the record file.
#[derive(Debug)]
pub struct Tracker {
    path: PathBuf,
    bar: Option<indicatif::ProgressBar>,
    dt: f64,
    rec: RunProgress,
    window: (Instant, u64),
    last_write: Option<Instant>,
    /// Whether a step has been reported (the rate counts from the first one: a resumed
    /// external engine reports its restart step first).
    started: bool,
}

impl Tracker {
    /// A tracker of a run in `run_dir` of `last_step` steps of `dt`, now at `step`; `bar` (a
    /// terminal's, if any) gets the description as its message.
    pub fn new(
        run_dir: &Path,
        step: u64,
        last_step: u64,
        dt: f64,
        bar: Option<indicatif::ProgressBar>,
    ) -> Self {
        let rec = RunProgress {
            step,
            last_step,
            time: step as f64 * dt,
            end_time: last_step as f64 * dt,
            steps_per_s: 0.0,
            checkpoint_time: None,
            updated: 0,
        };
        Self {
            path: run_dir.join(PROGRESS_FILE),
            bar,
            dt,
            rec,
            window: (Instant::now(), step),
            last_write: None,
            started: false,
        }
    }

    /// The run has reached `step`.
    pub fn update(&mut self, step: u64) {
        self.rec.step = step;
        self.rec.time = step as f64 * self.dt;
        if !self.started {
            self.started = true;
            self.window = (Instant::now(), step);
        }
        let (t0, s0) = self.window;
        let elapsed = t0.elapsed();
        if elapsed >= RATE_WINDOW && step > s0 {
            self.rec.steps_per_s = (step - s0) as f64 / elapsed.as_secs_f64();
            self.window = (Instant::now(), step);
        } else if step < s0 {
            self.window = (Instant::now(), step);
        }
        if self.last_write.is_none_or(|t| t.elapsed() >= WRITE_EVERY) {
            self.write();
        }
    }

    /// A checkpoint of `step` has been written: a resume continues from it.
    pub fn checkpoint(&mut self, step: u64) {
        self.rec.checkpoint_time = Some(step as f64 * self.dt);
        self.update(step);
        self.write();
    }

    /// The checkpoint a resumed run started from.
    pub fn resumed_from(&mut self, step: u64) {
        self.rec.checkpoint_time = Some(step as f64 * self.dt);
        self.window = (Instant::now(), step);
        self.update(step);
    }

    fn write(&mut self) {
        self.rec.updated = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        if let Some(b) = &self.bar {
            b.set_message(format!("run {}", self.rec.describe()));
        }
        // the record is advisory: a full disk must not stop the run (the checkpoint will say so)
        if let Ok(json) = serde_json::to_vec(&self.rec) {
            let _ = crate::store::write_atomic(&self.path, &json);
        }
        self.last_write = Some(Instant::now());
    }

    /// The run is complete: the record goes.
    pub fn finish(self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_record_round_trips_and_says_where_the_run_is() {
        let dir = tempfile::tempdir().unwrap();
        let mut t = Tracker::new(dir.path(), 0, 10_000_000, 2e-6, None);
        t.update(1_000_000);
        let r = read(dir.path()).expect("written at the first update");
        assert_eq!(r.step, 1_000_000);
        assert!((r.time - 2.0).abs() < 1e-12 && (r.end_time - 20.0).abs() < 1e-12);
        assert_eq!(r.checkpoint_time, None);
        t.checkpoint(2_000_000);
        let r = read(dir.path()).unwrap();
        assert_eq!(r.checkpoint_time, Some(4.0));
        assert!(r.describe().starts_with("4.00/20.00 s simulated"));
        assert!(r
            .describe_interrupted()
            .contains("resumes from the checkpoint at 4.00 s"));
        t.finish();
        assert!(read(dir.path()).is_none());
    }

    #[test]
    fn the_eta_is_the_steps_left_at_the_rate() {
        let r = RunProgress {
            step: 4_000,
            last_step: 10_000,
            time: 4e-3,
            end_time: 1e-2,
            steps_per_s: 1_000.0,
            checkpoint_time: None,
            updated: 0,
        };
        assert_eq!(r.eta_s(), Some(6.0));
        // 1000 steps/s of 1 us: 3.6 simulated s per hour
        assert!((r.sim_s_per_hour() - 3.6).abs() < 1e-12);
        assert!(r.describe().ends_with("eta 6 s"));
        assert_eq!(duration_words(1380.0), "23 min");
        assert_eq!(duration_words(7200.0), "2.0 h");
    }
}
