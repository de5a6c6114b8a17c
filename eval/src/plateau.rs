//! Where a learning curve flattens: the rule a pilot study's curves are read with to choose a
//! shorter schedule's step count (the `standard` preset's). It was written when one run of the
//! first pilot (maze2d, Task-Learned-DT) had finished and is not tuned on the others, so that
//! the step count does not depend on which method it favours.
//!
//! One seed's curve `y₁ … yₙ` (zero-shot scores at increasing iterations):
//! - the plateau is its last ⌊n/2⌋ points: `level` their mean, `noise` their population std;
//! - the curve is still *trending* if the least-squares slope over those points is more than
//!   two standard errors from zero (a rise or a fall the noise does not explain);
//! - otherwise it is *flat from* the last iteration of the first window of three consecutive
//!   points after which every such window's mean lies within `noise` of `level` (the mean of
//!   three points has std `noise / √3`, so a window on the plateau passes with high probability
//!   and one on the rise does not).
//!
//! At least [`MIN_POINTS`] evaluations are needed; fewer tell nothing.

use serde::{Deserialize, Serialize};

use crate::{Curve, MeanStd};

/// The fewest curve points the rule reads: three for the plateau, three before it.
pub const MIN_POINTS: usize = 6;

/// Points averaged per window.
const WINDOW: usize = 3;

/// What the rule says of one curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Flatness {
    /// Flat from this iteration on.
    Flat {
        /// The iteration.
        from_iter: u64,
    },
    /// The plateau half still rises (slope over two standard errors).
    Rising,
    /// The plateau half falls (slope below minus two standard errors).
    Falling,
    /// Not trending, but some window after the start of the plateau half is off its level.
    Unsettled,
    /// Fewer than [`MIN_POINTS`] evaluations.
    TooShort,
}

impl Flatness {
    /// Applies the rule to `curve`.
    pub fn of(curve: &Curve) -> Self {
        let n = curve.scores.len();
        if n < MIN_POINTS {
            return Self::TooShort;
        }
        let tail = n - n / 2;
        let (x, y) = (&curve.iters[tail..], &curve.scores[tail..]);
        let stat = MeanStd::of(y).expect("the plateau half is not empty");
        if let Some(trend) = trend(x, y) {
            return trend;
        }
        let windows: Vec<f32> = curve
            .scores
            .windows(WINDOW)
            .map(|w| w.iter().sum::<f32>() / WINDOW as f32)
            .collect();
        let off = |w: &f32| (w - stat.mean).abs() > stat.std;
        // the last window off the level: the curve is flat from the end of the next one,
        // unless that window lies inside the plateau half itself
        match windows.iter().rposition(off) {
            None => Self::Flat {
                from_iter: curve.iters[WINDOW - 1],
            },
            Some(k) if k < tail => Self::Flat {
                from_iter: curve.iters[k + WINDOW],
            },
            Some(_) => Self::Unsettled,
        }
    }

    /// The iteration it is flat from, if it is.
    pub fn from_iter(self) -> Option<u64> {
        match self {
            Self::Flat { from_iter } => Some(from_iter),
            _ => None,
        }
    }

    /// A table cell: the iteration, or what kept the curve from being flat.
    pub fn cell(self) -> String {
        match self {
            Self::Flat { from_iter } => from_iter.to_string(),
            Self::Rising => "rising".into(),
            Self::Falling => "falling".into(),
            Self::Unsettled => "unsettled".into(),
            Self::TooShort => "–".into(),
        }
    }
}

/// `Rising` or `Falling` if the least-squares slope of `y` on `x` lies more than two standard
/// errors from zero.
fn trend(x: &[u64], y: &[f32]) -> Option<Flatness> {
    let m = x.len();
    if m < 3 {
        return None;
    }
    let xs: Vec<f64> = x.iter().map(|&v| v as f64).collect();
    let ys: Vec<f64> = y.iter().map(|&v| f64::from(v)).collect();
    let (mx, my) = (mean(&xs), mean(&ys));
    let sxx: f64 = xs.iter().map(|v| (v - mx).powi(2)).sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = xs
        .iter()
        .zip(&ys)
        .map(|(a, b)| (a - mx) * (b - my))
        .sum::<f64>()
        / sxx;
    let rss: f64 = xs
        .iter()
        .zip(&ys)
        .map(|(a, b)| (b - my - slope * (a - mx)).powi(2))
        .sum();
    let se = (rss / (m - 2) as f64 / sxx).sqrt();
    if slope.abs() <= 2.0 * se {
        None
    } else if slope > 0.0 {
        Some(Flatness::Rising)
    } else {
        Some(Flatness::Falling)
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(scores: &[f32]) -> Curve {
        Curve {
            iters: (1..=scores.len() as u64).map(|i| 20 * i).collect(),
            scores: scores.to_vec(),
        }
    }

    #[test]
    fn a_rise_to_a_noisy_plateau_is_flat_where_the_windows_reach_it() {
        // rises over the first four points, then alternates ±3 around 30
        let c = curve(&[0.0, 10.0, 18.0, 27.0, 33.0, 27.0, 33.0, 27.0, 33.0, 27.0]);
        // plateau: the last five, mean 29.4, std 2.94; the window (18, 27, 33) = 26 is off,
        // (27, 33, 27) = 29 and every later window are within it
        assert_eq!(Flatness::of(&c), Flatness::Flat { from_iter: 120 });
        assert_eq!(Flatness::of(&c).from_iter(), Some(120));
    }

    #[test]
    fn a_curve_flat_from_the_start_is_flat_from_its_first_window() {
        let c = curve(&[5.0, 6.0, 4.0, 5.0, 6.0, 4.0, 5.0, 6.0]);
        assert_eq!(Flatness::of(&c), Flatness::Flat { from_iter: 60 });
    }

    #[test]
    fn a_steady_rise_is_rising_and_a_decline_falling() {
        let up: Vec<f32> = (0..10).map(|i| i as f32 * 3.0 + (i % 2) as f32).collect();
        assert_eq!(Flatness::of(&curve(&up)), Flatness::Rising);
        let down: Vec<f32> = up.iter().rev().copied().collect();
        assert_eq!(Flatness::of(&curve(&down)), Flatness::Falling);
        assert_eq!(Flatness::of(&curve(&up)).cell(), "rising");
    }

    #[test]
    fn a_dip_inside_the_plateau_half_leaves_the_curve_unsettled() {
        // no trend in the plateau half (it is symmetric), but a dip inside it: the window
        // (0, 0, 0) lies 11.4 below its level, whose std is 9.9
        let c = curve(&[
            10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 20.0, 20.0, 0.0, 0.0, 0.0, 20.0, 20.0,
        ]);
        assert_eq!(Flatness::of(&c), Flatness::Unsettled);
    }

    #[test]
    fn too_few_points_say_nothing() {
        let c = curve(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(Flatness::of(&c), Flatness::TooShort);
        assert_eq!(Flatness::TooShort.cell(), "–");
    }
}
