//! Robot scenes: rapier worlds built from the descriptions in `assets/`.

pub mod point_maze;
