//! Experts, the dataset format and the engine of `mpdt gen`.
//!
//! A dataset directory holds one D4RL-style `.npz` per task (`observations`, `actions`,
//! `rewards`, `terminals`, `timeouts`), a small prompt set per task for Trajectory-DT, and a
//! `manifest.json` with provenance, return statistics and checksums. [`generate()`] writes one
//! atomically; [`Dataset::open`] reads it back and verifies every file it loads.

pub mod dataset;
pub mod delayed_copy;
pub mod episode;
pub mod error;
pub mod experts;
pub mod generate;
pub mod manifest;
pub mod npz;
pub mod policy;
pub mod recipe;
pub mod rollout;
pub mod sac_checkpoint;
pub mod sac_gen;
pub mod sac_log;
pub mod sac_rollouts;
pub mod sac_stream;
pub mod sac_streams;
pub mod summary;
pub mod training;

/// The git commit (short hash) the workspace was built from, or `unknown` outside a git
/// checkout: recorded in every manifest, run configuration and study report.
pub const BUILD_COMMIT: &str = env!("MPDT_GIT_COMMIT");

pub use dataset::Dataset;
pub use episode::{Episode, TaskArrays};
pub use error::DataError;
pub use generate::{GenConfig, GenReport, Quality, generate};
pub use manifest::{Manifest, TaskRecord};
pub use sac_gen::{SacGenConfig, SacMode, generate_sac, learns_with_sac};
pub use sac_rollouts::RolloutSizes;
pub use sac_streams::SacProgress;
pub use summary::{DataSummary, summarize};
pub use training::StateStatsSource;
