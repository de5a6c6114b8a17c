//! The data files under `assets/`, embedded at build time so the binary runs from anywhere.
//! Editing an asset triggers a rebuild (cargo tracks `include_str!`).

/// `assets/maze2d/medium.toml`: the D4RL medium layout and point-mass parameters.
pub const MAZE2D_MEDIUM: (&str, &str) = (
    "assets/maze2d/medium.toml",
    include_str!("../../assets/maze2d/medium.toml"),
);

/// `assets/maze2d/tasks.toml`: the 26 goal tasks and the paper's train/test split.
pub const MAZE2D_TASKS: (&str, &str) = (
    "assets/maze2d/tasks.toml",
    include_str!("../../assets/maze2d/tasks.toml"),
);
