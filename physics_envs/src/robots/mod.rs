//! Robot scenes: rapier worlds built from the descriptions in `assets/`.

pub mod articulated;
pub mod fixture;
pub mod point_maze;
pub mod robot_world;
pub mod sawyer;
pub mod soft_limit;
pub mod urdf_fold;
