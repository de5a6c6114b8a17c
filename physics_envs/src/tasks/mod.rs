//! Task families: the task parameter, reward and success test on top of a robot.

pub mod ant_dir;
pub mod cheetah_vel;
pub mod locomotion;
pub mod maze_goal;
pub mod metaworld_reward;
pub mod ml1;
pub mod ml10;
pub mod ml10_fixture;
pub mod ml10_object;
