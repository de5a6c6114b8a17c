//! `mpdt reproduce --stop-by`: start a run only if it is expected to finish in time, so a study
//! on a machine that lives a fixed time (a session, a batch job's wall-time limit) stops between
//! runs instead of leaving one half-trained where the next machine cannot resume it.

use std::time::{Duration, Instant};

use eval::Method;

/// The moment after which no run should still be going.
#[derive(Debug, Clone, Copy)]
pub struct Deadline {
    at: Instant,
}

impl Deadline {
    /// `budget` from now.
    pub fn after(budget: Duration) -> Self {
        Self {
            at: Instant::now() + budget,
        }
    }

    /// The time left, zero once the deadline has passed.
    pub fn left(&self) -> Duration {
        self.at.saturating_duration_since(Instant::now())
    }

    /// Whether a run expected to take `expected` seconds fits in the time left. A run with no
    /// estimate (the study's first) starts: only a finished run can say how long one takes.
    pub fn admits(&self, expected: Option<f64>) -> bool {
        expected.is_none_or(|s| s <= self.left().as_secs_f64())
    }
}

/// The expected wall seconds of a run of `method`, from the `(method, seconds)` of the study's
/// finished runs (training plus evaluation): the mean over the same method's, else over all.
/// A run resumed from a checkpoint is estimated as a whole run, so the estimate errs long.
pub fn expected_seconds(finished: &[(Method, f64)], method: Method) -> Option<f64> {
    let mean = |xs: Vec<f64>| (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64);
    let same = finished
        .iter()
        .filter(|(m, _)| *m == method)
        .map(|(_, s)| *s)
        .collect();
    mean(same).or_else(|| mean(finished.iter().map(|(_, s)| *s).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_methods_runs_estimate_first_then_any_run() {
        let done = [
            (Method::Dt, 100.0),
            (Method::Dt, 200.0),
            (Method::TaskDt, 400.0),
        ];
        assert_eq!(expected_seconds(&done, Method::Dt), Some(150.0));
        assert_eq!(expected_seconds(&done, Method::TaskDt), Some(400.0));
        // no finished run of the method: the mean of all finished runs
        let all = 700.0 / 3.0;
        assert_eq!(expected_seconds(&done, Method::TrajectoryDt), Some(all));
        assert_eq!(expected_seconds(&[], Method::Dt), None);
    }

    #[test]
    fn a_run_starts_if_it_fits_or_nothing_is_known() {
        let deadline = Deadline::after(Duration::from_secs(600));
        assert!(deadline.admits(None));
        assert!(deadline.admits(Some(10.0)));
        assert!(!deadline.admits(Some(601.0)));
        let passed = Deadline::after(Duration::ZERO);
        assert_eq!(passed.left(), Duration::ZERO);
        assert!(!passed.admits(Some(1.0)));
        assert!(passed.admits(None));
    }
}
