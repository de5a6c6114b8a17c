//! `mpdt train`: one run of [`mpdt::study::train`], under the run directory's lock.

use data_gen::Dataset;
use mpdt::study::lock::DirLock;
use mpdt::study::{TrainOptions, run_config, train_run};

/// Trains (or resumes) the run and prints where its checkpoint is.
pub fn run(args: &TrainOptions) -> anyhow::Result<()> {
    let _lock = DirLock::try_acquire(&args.out)?;
    let dataset = Dataset::open(&args.data)?;
    let config = run_config(args, &dataset)?;
    let checkpoint = train_run(&config, &args.out)?;
    println!(
        "trained {} for {} iterations ({} steps): {}",
        config.train.model.prompt.method().id(),
        checkpoint.iteration,
        checkpoint.step,
        args.out.join("checkpoint.safetensors").display()
    );
    Ok(())
}
