//! The study: run configurations, training, zero-shot evaluation, presets, the job plan and
//! the reports, as library functions over the workspace's crates.

pub mod deadline;
pub mod evaluate;
pub mod lock;
pub mod paper;
pub mod plan;
pub mod preset;
pub mod progress;
pub mod report;
pub mod reproduce;
pub mod reuse;
pub mod train;

pub use deadline::Deadline;
pub use evaluate::EvalInputs;
pub use plan::{Ablation, Part, RunSpec, Shard};
pub use preset::Preset;
pub use reproduce::{Study, StudyOptions};
pub use train::{RunConfig, TrainOptions, run_config, train_run};

/// A clap value parser over the built-in problem ids, so `--help` lists them. A problem
/// registered at run time is not among them: the library functions take any registered id.
pub fn problem_id_parser() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(physics_envs::PROBLEM_IDS)
}
