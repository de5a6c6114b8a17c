//! A new prompting method in one file: Task-Once-Learned-DT, the minimalist prompt with the
//! task parameter c given once instead of three times (`[c, z_R.., z_s.., z_a..]` instead of the
//! paper's `[c, z_R.., c, z_s.., c, z_a..]`), registered as a prompt layout and compared with
//! Task-Learned-DT zero-shot on maze2d by the same study functions as the paper's methods
//! (`docs/extending.md`):
//!
//! ```text
//! cargo run --release --example task_once_prompt -- runs/task-once-maze2d quick
//! ```
//!
//! A layout is a token list over c and the learned tokens; the model embeds, attends and
//! back-propagates through it as through the built-in lists, and the learned prompt length,
//! learning-rate rule and everything else follow the problem's paper defaults.

use model::{Method, PromptLayout, PromptToken, register_prompt_layout};
use mpdt::study::{Study, StudyOptions};

/// `[c, z_R1..n, z_s1..n, z_a1..n]`: one task token, then the learned tokens grouped by type.
fn task_once(n: usize) -> Vec<PromptToken> {
    std::iter::once(PromptToken::Task)
        .chain((0..3).flat_map(|kind| (0..n).map(move |i| PromptToken::Z { kind, i })))
        .collect()
}

/// The one registry line: from here on the method is known to training, checkpoints, the
/// evaluation and the tables.
fn register() -> model::Result<Method> {
    register_prompt_layout(PromptLayout {
        id: "task-once-learned-dt",
        name: "Task-Once-Learned-DT",
        summary: "The task parameter once, then the learned prompt",
        tokens: task_once,
    })
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = args
        .next()
        .unwrap_or_else(|| "runs/task-once-maze2d".into());
    let preset = args.next().unwrap_or_else(|| "quick".into());
    let method = register()?;
    let options = StudyOptions {
        preset,
        methods: Some(vec![method, Method::TaskLearnedDt]),
        ..StudyOptions::new("maze2d", &out)
    };
    Study::new(options)?.run_all()?;
    println!("report: {out}/report.md");
    Ok(())
}

#[cfg(test)]
mod tests {
    use eval::StudyResults;

    use super::*;

    /// The layout's list for n = 2, and the whole maze2d study on the smoke budget with it
    /// beside Task-Learned-DT: trained, evaluated zero-shot, in the report's table.
    #[test]
    fn a_new_prompt_layout_runs_through_the_study() {
        use PromptToken::{Task as C, Z};
        let z = |kind, i| Z { kind, i };
        assert_eq!(
            task_once(2),
            vec![C, z(0, 0), z(0, 1), z(1, 0), z(1, 1), z(2, 0), z(2, 1)]
        );
        let method = register().unwrap();
        let out = tempfile::tempdir().unwrap();
        let options =
            StudyOptions::smoke("maze2d", out.path(), vec![method, Method::TaskLearnedDt]);
        Study::new(options).unwrap().run_all().unwrap();
        let results = StudyResults::load(&out.path().join("results.json")).unwrap();
        let unseen = &results.problems[0].unseen;
        assert!(unseen.contains_key(&method), "{unseen:?}");
        assert!(unseen[&method].iter().all(|s| s.is_finite()));
        let run = out.path().join("runs/maze2d__task-once-learned-dt__s1");
        let policy = model::Policy::load(&run.join("checkpoint.safetensors")).unwrap();
        assert_eq!(policy.model.config.prompt.method(), method);
        assert_eq!(policy.model.config.prompt.prompt_tokens(), 1 + 3 * 10);
        let report = std::fs::read_to_string(out.path().join("report.md")).unwrap();
        assert!(report.contains("Task-Once-Learned-DT"), "{report}");
    }
}
