//! The paper's normalised score.

use serde::{Deserialize, Serialize};

/// The two reference returns of a task: R_random (mean of 100 uniform-random episodes) and
/// R_expert (the best return among the task's stored expert episodes). Both episodes end as the
/// evaluation's do, so R_random may exceed R_expert (ML1-Reach: a random arm never succeeds and
/// collects reward for all 501 steps, the expert succeeds within 50); the score is then still
/// 100 at the expert's return and 0 at random's, and higher for a shorter success.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScoreRefs {
    /// R_random.
    pub random: f32,
    /// R_expert.
    pub expert: f32,
}

/// `100·(R − R_random)/(R_expert − R_random)` (the minimalist-prompt authors'
/// `compute_episode_length_normalized_score`; D4RL `get_normalized_score` × 100).
/// Returns `None` when the references coincide and the score is undefined; a negative span is
/// kept, as the author's code keeps it.
///
/// ```
/// use eval::{ScoreRefs, normalized_score};
/// let refs = ScoreRefs { random: -300.0, expert: -20.0 };
/// assert_eq!(normalized_score(-20.0, refs), Some(100.0));
/// assert_eq!(normalized_score(-160.0, refs), Some(50.0));
/// // an ML1-Reach-like span: a random arm out-earns the quick expert
/// let reach = ScoreRefs { random: 800.0, expert: 300.0 };
/// assert_eq!(normalized_score(900.0, reach), Some(-20.0));
/// assert_eq!(normalized_score(1.0, ScoreRefs { random: 5.0, expert: 5.0 }), None);
/// ```
pub fn normalized_score(ret: f32, refs: ScoreRefs) -> Option<f32> {
    let span = refs.expert - refs.random;
    (span.abs() > f32::EPSILON).then(|| 100.0 * (ret - refs.random) / span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expert_is_100_random_is_0() {
        let refs = ScoreRefs {
            random: 13.13,
            expert: 277.39,
        };
        assert!((normalized_score(277.39, refs).unwrap() - 100.0).abs() < 1e-4);
        assert!(normalized_score(13.13, refs).unwrap().abs() < 1e-4);
        assert!((normalized_score(145.26, refs).unwrap() - 50.0).abs() < 1e-3);
        assert!(normalized_score(0.0, refs).unwrap() < 0.0);
        assert_eq!(
            normalized_score(
                1.0,
                ScoreRefs {
                    random: 2.0,
                    expert: 2.0
                }
            ),
            None
        );
    }
}
