//! Task families: the task parameter, reward and success test on top of a robot.

pub mod maze_goal;
