//! The rollout recorder on real problems: one GIF per chosen episode, as many frames as the
//! stride keeps (the reset, every `stride`-th step, the last step), each the film's size, and
//! the recorded outcome the one the evaluation scored.

use eval::record::{RecordChoice, Recorder};
use eval::{BatchPolicy, EpisodeContext, EvalError, EvalTask, RolloutConfig, ScoreRefs};
use physics_envs::problem;

/// Pushes every episode the same way: all actions `value`.
struct Constant(f32, usize);

impl BatchPolicy for Constant {
    fn act(&mut self, contexts: &[EpisodeContext<'_>]) -> Result<Vec<f32>, EvalError> {
        Ok(vec![self.0; contexts.len() * self.1])
    }
}

/// (frames, width, height) of a GIF, decoded.
fn decode(path: &std::path::Path) -> (usize, u16, u16) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let (w, h) = (decoder.width(), decoder.height());
    let mut frames = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!((frame.width, frame.height), (w, h), "a full-size frame");
        frames += 1;
    }
    (frames, w, h)
}

fn record(id: &str, tasks: &[usize], episodes: usize, choice: RecordChoice) {
    let p = problem(id).unwrap();
    let spec = p.spec();
    let dir = tempfile::tempdir().unwrap();
    let mut recorder = Recorder::new(spec, "Test-DT", dir.path(), choice.clone());
    let eval_tasks: Vec<EvalTask> = tasks
        .iter()
        .map(|&i| {
            EvalTask::expert(
                i,
                ScoreRefs {
                    random: 0.0,
                    expert: 1.0,
                },
            )
        })
        .collect();
    let config = RolloutConfig::new(3).episodes_per_task(episodes);
    let mut policy = Constant(0.3, spec.act_dim);
    let out = eval::rollout_observed(p.as_ref(), &eval_tasks, &config, &mut policy, &mut recorder)
        .unwrap();
    let wanted: Vec<(usize, usize)> = tasks
        .iter()
        .flat_map(|&t| (0..episodes).map(move |e| (t, e)))
        .filter(|&(t, e)| choice.contains(t, e))
        .collect();
    let mut got: Vec<(usize, usize)> = recorder
        .recordings()
        .iter()
        .map(|r| (r.task, r.episode))
        .collect();
    got.sort();
    assert_eq!(got, wanted, "{id}: one GIF per chosen episode");
    let stride = recorder.stride();
    assert_eq!(stride, spec.episode_len.div_ceil(eval::record::MAX_FRAMES));
    let (w, h) = recorder.frame_size();
    for r in recorder.recordings() {
        let k = tasks.iter().position(|&t| t == r.task).unwrap();
        assert_eq!(
            r.outcome, out.tasks[k].episodes[r.episode],
            "the scored episode"
        );
        let len = r.outcome.length;
        let frames = 1 + len / stride + usize::from(!len.is_multiple_of(stride));
        assert_eq!(
            r.frames, frames,
            "{id}: reset, every {stride}th step, the last"
        );
        assert_eq!(r.path, recorder.path(r.task, r.episode));
        assert_eq!(
            decode(&r.path),
            (frames, w as u16, h as u16),
            "{}",
            r.path.display()
        );
    }
}

#[test]
fn maze2d_records_the_chosen_episodes_of_the_chosen_tasks() {
    let choice = RecordChoice {
        episodes: 1,
        tasks: Some(vec![6]),
    };
    record("maze2d", &[1, 6], 2, choice);
}

#[test]
fn the_sawyer_is_filmed_from_two_sides() {
    let p = problem("ml1-push").unwrap();
    assert_eq!(p.spec().cameras.len(), 2);
    let choice = RecordChoice {
        episodes: 1,
        tasks: None,
    };
    record("ml1-push", &[4], 1, choice);
}
