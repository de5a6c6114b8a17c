//! A SAC learner's episode stream on a real task (maze2d, dense reward): complete episodes in
//! order, every step accounted for, and the same stream for the same seeds.

use data_gen::Quality;
use data_gen::sac_stream::{LearnerStream, learn_task, quality_slice};
use indicatif::ProgressBar;
use model::sac::SacConfig;
use physics_envs::tasks::maze_goal::Maze2d;
use physics_envs::{EnvOptions, RewardVariant};

fn run(seed: u64) -> LearnerStream {
    let maze = Maze2d::load().unwrap();
    let sac = SacConfig::default()
        .seed(seed)
        .hidden(vec![32, 32])
        .batch_size(32)
        .learning_starts(600);
    let options = EnvOptions::default().reward(RewardVariant::Dense);
    learn_task(&maze, 3, options, sac, 1500, seed, &ProgressBar::hidden()).unwrap()
}

#[test]
fn the_stream_holds_every_step_in_order_and_is_reproducible() {
    let stream = run(2);
    assert_eq!(stream.faulted, 0);
    let steps: usize = stream.episodes.iter().map(|e| e.len()).sum();
    assert_eq!(steps as u64, stream.env_steps);
    assert!(stream.env_steps >= 1500);
    assert!(stream.episodes.len() >= 2);
    for e in &stream.episodes {
        assert!(e.actions.iter().all(|a| (-1.0..=1.0).contains(a)));
    }
    assert_eq!(stream, run(2));
    assert_ne!(stream, run(3));
    let returns: Vec<f32> = stream.episodes.iter().map(|e| e.ret()).collect();
    let n = stream.episodes.len();
    assert_eq!(
        quality_slice(&returns, Quality::Expert, 1).unwrap(),
        n - 1..n
    );
}
