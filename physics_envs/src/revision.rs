//! A problem's physics revision: what its datasets were simulated with, recorded in every
//! manifest so that data made before a change of the simulator are refused by training and
//! evaluation instead of being mixed silently with the new physics.
//!
//! The revision reads `{problem}-s{code}-{hash}`: `code` is the task family's simulator-code
//! revision (`SIM_REVISION` in its file), raised by hand when a change of its Rust code changes
//! what a step computes; `hash` is the first 12 hex digits of the sha256 of the robot file and
//! of the parsed simulation settings (episode, physics, scene), so an edit of those assets
//! changes it by itself. Task lists, splits and the `[paper]` table are not part of it: the
//! manifest records the tasks it holds.

use std::fmt::Debug;

use sha2::{Digest, Sha256};

/// The revision of `problem` whose simulator code is at revision `code`, with robot file
/// `robot` (empty if there is none) and simulation settings `settings` (hashed through their
/// `Debug` text, which prints every field and float exactly).
pub fn physics_revision(problem: &str, code: u32, robot: &str, settings: &impl Debug) -> String {
    let mut h = Sha256::new();
    h.update(robot.as_bytes());
    h.update([0]);
    h.update(format!("{settings:?}").as_bytes());
    let digest = h.finalize();
    format!("{problem}-s{code}-{}", hex::encode(&digest[..6]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{PROBLEM_IDS, problem};

    #[test]
    fn the_revision_follows_code_robot_and_settings_only() {
        let base = physics_revision("x", 1, "<mujoco/>", &(0.01_f32, 5_usize));
        assert_eq!(base.len(), "x-s1-".len() + 12, "{base}");
        assert_eq!(
            base,
            physics_revision("x", 1, "<mujoco/>", &(0.01_f32, 5_usize))
        );
        assert_ne!(
            base,
            physics_revision("x", 2, "<mujoco/>", &(0.01_f32, 5_usize))
        );
        assert_ne!(
            base,
            physics_revision("x", 1, "<mujoco />", &(0.01_f32, 5_usize))
        );
        assert_ne!(
            base,
            physics_revision("x", 1, "<mujoco/>", &(0.010001_f32, 5_usize))
        );
        // every problem has its own, and the three ML1 problems differ (reach has its own solver)
        let revisions: Vec<String> = PROBLEM_IDS
            .iter()
            .map(|id| problem(id).unwrap().spec().physics_revision.clone())
            .collect();
        for (id, r) in PROBLEM_IDS.iter().zip(&revisions) {
            assert!(r.starts_with(&format!("{id}-s")), "{r}");
        }
        let mut unique = revisions.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), revisions.len(), "{revisions:?}");
    }
}
