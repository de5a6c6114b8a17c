//! ML10's scenes under random arm motion: uniform random actions never fault, the fixture
//! joints stay near their effective limits, and the objects stay on the table.

use physics_envs::robots::fixture::load_fixtures;
use physics_envs::tasks::ml10::{MetaTask, MetaTaskScene, Ml10, TASKS_PER_META_TASK};
use physics_envs::{EnvOptions, EpisodeEnd, Problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Environment steps per meta-task in `cargo test` (10 time-limited episodes of 501 steps);
/// `MPDT_STABILITY_STEPS=100000 cargo test --release -p physics_envs --test ml10_stability --
/// --nocapture` runs the long version and prints each joint's worst overshoot.
const STEPS: usize = 5010;

fn steps() -> usize {
    std::env::var("MPDT_STABILITY_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(STEPS)
}

/// How far past the limit rapier enforces (the effective range) a joint may be pushed, m or rad:
/// this catches a link that escapes its joint, which moves it much further. The arm's weld is a
/// hard constraint and rapier's limits engage only once crossed, so a slamming hand pushes the
/// door past its stop: measured over these 5 010 steps, 0.062 rad past the enforced 0.04
/// (0.23 in 100 000 steps, so the long run fails here), the drawer 1 mm (53 mm), the button
/// 1.1 mm (1.1 mm), the window none (1.1 mm), the others none. MuJoCo's soft limits give way
/// less on the door: with Meta-World 3.1.1 under the same uniform-random actions
/// (`scripts/metaworld_fixture_overshoot.py`) the door closes 0.008 rad past 0 in 5 010 steps
/// (0.055 in 100 000) and the drawer opens 36 mm (42 mm) past its nominal end. The door's
/// extra give is a known gap (docs/environments/ml10.md), not a bound this test holds.
const LIMIT_SLACK: f32 = 0.15;

#[test]
fn random_motion_never_faults_and_keeps_fixtures_in_range() {
    let p = Ml10::load().unwrap();
    let parts = load_fixtures().unwrap();
    MetaTask::ALL.par_iter().enumerate().for_each(|(m, kind)| {
        let task = m * TASKS_PER_META_TASK + 11;
        let options = EnvOptions::default().episode_end(EpisodeEnd::TimeLimit);
        let mut env = p.make_env(task, options).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(m as u64);
        let limits = match kind.scene() {
            MetaTaskScene::Fixture(f) => {
                let link = parts.fixture[f.fixture()].link.as_ref().unwrap();
                Some(link.joint.limits())
            }
            _ => None,
        };
        env.reset(0);
        let mut worst = 0.0_f32;
        for t in 0..steps() {
            let action: Vec<f32> = (0..4).map(|_| rng.random_range(-1.0..=1.0)).collect();
            let step = env.step(&action).unwrap();
            assert!(
                step.fault.is_none(),
                "{} step {t}: {:?}",
                kind.id(),
                step.fault
            );
            assert!(
                step.obs.iter().all(|x| x.is_finite()),
                "{} step {t}",
                kind.id()
            );
            if let Some([lo, hi]) = limits {
                let q = *env.privileged().qpos.last().unwrap();
                worst = worst.max(lo - q).max(q - hi);
            }
            // Free objects and handles stay above the floor and inside the table's reach.
            let obj = &step.obs[4..7];
            assert!(
                obj[2] > -0.05 && obj[0].abs() < 1.0,
                "{} step {t}: object {obj:?}",
                kind.id()
            );
            if step.done() {
                env.reset(0);
            }
        }
        eprintln!(
            "{}: {} steps, worst joint overshoot {worst:.4}",
            kind.id(),
            steps()
        );
        assert!(
            worst <= LIMIT_SLACK,
            "{}: a joint went {worst} past its limit",
            kind.id()
        );
    });
}
