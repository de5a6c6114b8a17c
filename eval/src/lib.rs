//! Zero-shot evaluation: batched rollouts of a trained model, normalised scores, tables,
//! plots and reports.

pub mod score;

pub use score::{ScoreRefs, normalized_score};
