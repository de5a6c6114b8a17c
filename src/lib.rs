//! mpdt as a library: the study layer that the `mpdt` command is a thin shell over.
//!
//! The simulators, datasets, model and scoring live in the workspace's crates
//! (`physics_envs`, `data_gen`, `model`, `eval`); [`study`] joins them into what a researcher
//! runs: one training run from a dataset ([`study::train`]), its zero-shot evaluation
//! ([`study::evaluate`]), the budgets ([`study::preset`]) and the whole resumable study of a
//! problem with its report ([`study::reproduce`], [`study::report`]). A problem registered at
//! run time (`physics_envs::register_problem`) goes through the same functions as a built-in
//! one; `examples/cheetah_dir.rs` defines a task family in one file and runs its study.
//!
//! ```no_run
//! use mpdt::study::{Study, StudyOptions};
//!
//! // The maze2d study at the quick budget, as `mpdt reproduce --env maze2d` runs it.
//! let study = Study::new(StudyOptions::new("maze2d", "runs/maze2d-quick"))?;
//! study.run_all()?;
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod study;
