//! The data files under `assets/`, embedded at build time so the binary runs from anywhere.
//! Editing an asset triggers a rebuild (cargo tracks `include_str!`). Each constant is the
//! pair (path under the repository, contents), so errors can name the file.

use crate::ProblemError;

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

/// `assets/cheetah_vel/half_cheetah.xml`: the planar half-cheetah (MJCF).
pub const HALF_CHEETAH: (&str, &str) = (
    "assets/cheetah_vel/half_cheetah.xml",
    include_str!("../../assets/cheetah_vel/half_cheetah.xml"),
);

/// `assets/cheetah_vel/tasks.toml`: the 40 goal velocities, split and episode settings.
pub const CHEETAH_VEL_TASKS: (&str, &str) = (
    "assets/cheetah_vel/tasks.toml",
    include_str!("../../assets/cheetah_vel/tasks.toml"),
);

/// `assets/ant_dir/ant.xml`: the ant (MJCF).
pub const ANT: (&str, &str) = (
    "assets/ant_dir/ant.xml",
    include_str!("../../assets/ant_dir/ant.xml"),
);

/// `assets/ant_dir/tasks.toml`: the 50 goal directions, split and episode settings.
pub const ANT_DIR_TASKS: (&str, &str) = (
    "assets/ant_dir/tasks.toml",
    include_str!("../../assets/ant_dir/tasks.toml"),
);

/// Parses a TOML asset, naming the file and the field in the error.
pub fn parse_toml<T: serde::de::DeserializeOwned>(asset: (&str, &str)) -> Result<T, ProblemError> {
    toml::from_str(asset.1).map_err(|e| ProblemError::Asset {
        file: asset.0.to_string(),
        message: e.to_string(),
    })
}

/// `assets/sawyer/sawyer.urdf`: the Sawyer arm with Meta-World's two-finger gripper.
pub const SAWYER_URDF: (&str, &str) = (
    "assets/sawyer/sawyer.urdf",
    include_str!("../../assets/sawyer/sawyer.urdf"),
);

/// `assets/sawyer/scene.toml`: physics, mocap, gripper, table, walls and puck of the scene.
pub const SAWYER_SCENE: (&str, &str) = (
    "assets/sawyer/scene.toml",
    include_str!("../../assets/sawyer/scene.toml"),
);

/// `assets/ml1/tasks.toml`: the 50 ML1 tasks (object and goal positions) and the split.
pub const ML1_TASKS: (&str, &str) = (
    "assets/ml1/tasks.toml",
    include_str!("../../assets/ml1/tasks.toml"),
);

/// `assets/ml10/tasks.toml`: the ten ML10 meta-tasks, 50 tasks each, and the split.
pub const ML10_TASKS: (&str, &str) = (
    "assets/ml10/tasks.toml",
    include_str!("../../assets/ml10/tasks.toml"),
);

/// `assets/ml10/fixtures.toml`: the articulated fixtures of the ML10 scenes.
pub const ML10_FIXTURES: (&str, &str) = (
    "assets/ml10/fixtures.toml",
    include_str!("../../assets/ml10/fixtures.toml"),
);
