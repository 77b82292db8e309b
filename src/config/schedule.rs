//! The step schedule of a point: every time of `[run]` as a whole number of time steps of dt.
//!
//! The engines act on steps, so a time that is not a whole number of steps would be realised as
//! a rounded one (`output_interval = 1e-5` at `dt = 4e-6` samples every 3 steps, 1.2e-5 s) while
//! the outputs carry the requested one (a series with `dt = 1e-5` attribute: every frequency of
//! its spectrum off by 20 %). [`Schedule::of`] therefore refuses such a time, naming the two
//! nearest valid values, and refuses step counts beyond [`MAX_STEPS`]. It is the one schedule
//! computation: `config check` (through [`super::LoadedWorkflow::points`]), the native engine and
//! the LAMMPS/LIGGGHTS decks all use it.

use super::schema::Run;

/// Largest step count of a schedule: 2^53, the largest integer exact in f64 (LAMMPS counts
/// steps in a signed 64-bit integer; a run this long would not end anyway).
pub const MAX_STEPS: u64 = 1 << 53;

/// Relative tolerance of "a whole number of steps": t / dt may differ from an integer by this
/// fraction (rounding of the decimal inputs), far below one step over any run.
pub const WHOLE_TOLERANCE: f64 = 1e-9;

/// Step counts of a run: settling, shaking, sampling, dumps, checkpoints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// Time step [s].
    pub dt: f64,
    /// Steps of settling before shaking starts (`settle_time / dt`).
    pub settle_steps: u64,
    /// Steps of shaking (`run_time / dt`).
    pub run_steps: u64,
    /// Steps between samples (`output_interval / dt`).
    pub sample_every: u64,
    /// Samples of the series: `run_steps / sample_every` (run_time is a whole number of
    /// output intervals).
    pub n_samples: u64,
    /// Steps between dump snapshots (`dump_interval / dt`).
    pub dump_every: Option<u64>,
    /// Steps between checkpoints (`restart_interval / dt`).
    pub restart_every: Option<u64>,
}

/// A schedule time that is not a whole number of steps, or too many of them.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ScheduleError {
    /// Dotted field name (`run.output_interval`).
    pub field: &'static str,
    pub message: String,
}

/// A time in seconds with at most 12 significant digits and no trailing zeros: plain between
/// 1e-3 and 1e6 (`0.05`, `1`), else in exponent form (`1.2e-5`).
pub fn seconds(t: f64) -> String {
    let s = format!("{t:.11e}");
    let Some((m, e)) = s.split_once('e') else {
        return s; // inf, NaN
    };
    let m = m.trim_end_matches('0').trim_end_matches('.');
    let short = format!("{m}e{e}");
    if t == 0.0 || (1e-3..1e6).contains(&t.abs()) {
        short.parse::<f64>().map_or(short, |v| v.to_string())
    } else {
        short
    }
}

/// A step count: plain up to 10^12 (`2.5`), else in exponent form (`1e296`).
fn count(n: f64) -> String {
    if n.abs() < 1e12 {
        let s = format!("{n:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{n:e}")
    }
}

/// `t / unit` as a whole number, or the error naming the nearest valid values `k unit`.
fn whole(
    t: f64,
    unit: f64,
    field: &'static str,
    what: &str,
    unit_name: &str,
    min: u64,
) -> Result<u64, ScheduleError> {
    let err = |message: String| ScheduleError { field, message };
    let n = t / unit;
    if !n.is_finite() || n > MAX_STEPS as f64 {
        return Err(err(format!(
            "{field} = {} s is {} {unit_name} of {} s, more than {MAX_STEPS} (2^53): the count would overflow and the run would never end",
            seconds(t),
            count(n),
            seconds(unit)
        )));
    }
    let r = n.round();
    if (n - r).abs() <= WHOLE_TOLERANCE * r.max(1.0) && r >= min as f64 {
        return Ok(r as u64);
    }
    let lo = (n.floor() as u64).max(min);
    let hi = (n.ceil() as u64).max(lo + 1);
    let realised = (r as u64).max(min);
    let option = |k: u64| format!("{} s ({k} {unit_name})", seconds(k as f64 * unit));
    let nearest = if n.floor() as u64 >= min {
        format!("{} or {}", option(lo), option(hi))
    } else {
        option(lo)
    };
    Err(err(format!(
        "{field} = {} s is {} {unit_name} of {} s, not a whole number: {what} would be {} s, not the {} s written in the outputs; nearest valid values: {nearest}",
        seconds(t),
        count(n),
        seconds(unit),
        seconds(realised as f64 * unit),
        seconds(t),
    )))
}

impl Schedule {
    /// The schedule of `run` at time step `dt`, or the first time that is not a whole number
    /// of steps (`settle_time` may be 0 steps, the others at least 1), or `run_time` not a
    /// whole number of output intervals, or a step count beyond [`MAX_STEPS`].
    pub fn of(run: &Run, dt: f64) -> Result<Self, ScheduleError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ScheduleError {
                field: "run.timestep",
                message: format!("the time step must be positive and finite, got {dt}"),
            });
        }
        let total = (run.settle_time + run.run_time) / dt;
        if total.is_nan() || total > MAX_STEPS as f64 {
            // a step so short that one output interval overflows: the step is at fault
            let field = if run.output_interval / dt > MAX_STEPS as f64 {
                "run.timestep"
            } else {
                "run.run_time"
            };
            return Err(ScheduleError {
                field,
                message: format!(
                    "settle_time + run_time = {} s are {} time steps of {} s, more than {MAX_STEPS} (2^53): the step count would overflow and the run would never end",
                    seconds(run.settle_time + run.run_time),
                    count(total),
                    seconds(dt)
                ),
            });
        }
        let steps = |t: f64, field, what, min| whole(t, dt, field, what, "time steps", min);
        let sample_every = steps(
            run.output_interval,
            "run.output_interval",
            "the realised sampling interval",
            1,
        )?;
        let settle_steps = steps(
            run.settle_time,
            "run.settle_time",
            "the realised settling time",
            0,
        )?;
        let run_steps = steps(run.run_time, "run.run_time", "the realised run time", 1)?;
        let n_samples = whole(
            run.run_time,
            sample_every as f64 * dt,
            "run.run_time",
            "the length of the series",
            "output intervals",
            1,
        )?;
        let dump_every = run
            .dump_interval
            .map(|t| steps(t, "run.dump_interval", "the realised dump interval", 1))
            .transpose()?;
        let restart_every = run
            .restart_interval
            .map(|t| {
                steps(
                    t,
                    "run.restart_interval",
                    "the realised restart interval",
                    1,
                )
            })
            .transpose()?;
        Ok(Self {
            dt,
            settle_steps,
            run_steps,
            sample_every,
            n_samples,
            dump_every,
            restart_every,
        })
    }

    /// Total steps of the run (settling and shaking).
    pub fn total_steps(&self) -> u64 {
        self.settle_steps + self.run_steps
    }
}

/// The default time step when `run.timestep` is absent: the largest step not above the
/// recommended t_c / 50 (physics.md: 1/20 to 1/70 of the contact time are usual) that divides
/// `output_interval` into a whole number of steps, dt = output_interval / ceil(output_interval
/// / (t_c / 50)), so the sampling interval is exact.
pub fn default_timestep(recommended: f64, output_interval: f64) -> f64 {
    let k = (output_interval / recommended).ceil();
    if k.is_finite() && k >= 1.0 {
        output_interval / k
    } else {
        recommended
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(output: f64, settle: f64, run_time: f64) -> Run {
        Run {
            output_interval: output,
            settle_time: settle,
            run_time,
            ..Run::default()
        }
    }

    #[test]
    fn whole_numbers_of_steps_pass_and_count_exactly() {
        let s = Schedule::of(&run(1e-4, 0.3, 10.0), 1e-6).unwrap();
        assert_eq!(
            (s.sample_every, s.settle_steps, s.run_steps, s.n_samples),
            (100, 300_000, 10_000_000, 100_000)
        );
    }

    #[test]
    fn a_fractional_interval_names_the_two_nearest_valid_values() {
        let e = Schedule::of(&run(1e-5, 0.0, 1.2e-3), 4e-6).unwrap_err();
        assert_eq!(e.field, "run.output_interval");
        assert!(e.message.contains("2.5 time steps"), "{e}");
        assert!(e.message.contains("would be 1.2e-5 s"), "{e}");
        assert!(
            e.message
                .contains("8e-6 s (2 time steps) or 1.2e-5 s (3 time steps)"),
            "{e}"
        );
    }

    #[test]
    fn default_step_divides_the_output_interval() {
        let dt = default_timestep(1.7e-6, 1e-4);
        assert!(dt <= 1.7e-6);
        assert_eq!((1e-4 / dt).round(), 59.0);
        assert!(Schedule::of(&run(1e-4, 0.3, 10.0), dt).is_ok());
    }
}
