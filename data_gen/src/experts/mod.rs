//! Scripted experts, one file per task family.

pub mod grid_plan;
pub mod metaworld;
pub mod waypoint;
