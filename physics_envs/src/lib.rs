//! rapier3d re-implementations of the benchmark robots and their task families.
//!
//! A [`Problem`] is one benchmark (maze2d, cheetah-vel, ...): it knows its dimensions, episode
//! length and tasks, and builds an [`Env`] for a task. Robots (`robots/`) are rapier scenes built
//! from data files in `assets/`; task families (`tasks/`) add the task parameter, the reward and
//! the success test on top. [`VecEnv`] steps many environments on all cores.

pub mod assets;
pub mod bench;
pub mod delayed_reward;
pub mod env;
pub mod episode_end;
pub mod error;
pub mod maze_layout;
pub mod mutation;
pub mod obs_bounds;
pub mod paper_defaults;
pub mod problem;
pub use registry;
pub mod revision;
pub mod robots;
pub mod scene;
pub mod seeding;
pub mod tasks;
pub mod time_limit;
pub mod vec_env;

pub use env::{Env, Fault, Privileged, Step};
pub use episode_end::EpisodeEnd;
pub use error::{EnvError, ProblemError};
pub use maze_layout::MazeLayout;
pub use obs_bounds::ObsBounds;
pub use paper_defaults::{DataSource, PaperDefaults};
pub use problem::{
    EnvOptions, PROBLEM_IDS, PROBLEMS, Problem, ProblemEntry, ProblemSpec, RewardVariant, Split,
    Task, problem, problem_ids, register_problem,
};
pub use scene::{Bone, Camera, Mesh, Part, Plane, Scene};
pub use vec_env::VecEnv;
