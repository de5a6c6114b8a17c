//! The asset loaders under seeded byte mutations (`physics_envs::mutation`): the Sawyer's URDF
//! and scene TOML and the half-cheetah's MJCF each answer every mutated file with an error or
//! a model, never a panic.

use physics_envs::assets::{CHEETAH_VEL_TASKS, HALF_CHEETAH, SAWYER_SCENE, SAWYER_URDF};
use physics_envs::mutation::Mutator;
use physics_envs::robots::articulated::{ArticulatedModel, PhysicsParams};
use physics_envs::robots::sawyer::{SawyerModel, SceneParams};

/// Runs `load` on `cases` mutations of `original`; returns how many loaded.
fn survive<T, E>(
    name: &str,
    original: &str,
    cases: u64,
    load: impl Fn(&str) -> Result<T, E>,
) -> u64 {
    let mut loaded = 0;
    Mutator::new(original.as_bytes(), 0x5eed).each_case(name, cases, |_, bytes| {
        loaded += u64::from(load(&String::from_utf8_lossy(bytes)).is_ok());
    });
    loaded
}

#[test]
fn scene_toml_mutations_give_errors_not_panics() {
    let loaded = survive("scene.toml", SAWYER_SCENE.1, 3000, SceneParams::parse);
    assert!(loaded < 3000, "some mutations must be refused");
}

#[test]
fn urdf_mutations_give_errors_not_panics() {
    let params = SceneParams::load().unwrap();
    survive("sawyer.urdf", SAWYER_URDF.1, 2000, |xml| {
        SawyerModel::from_urdf(xml, params.clone())
    });
}

#[test]
fn mjcf_mutations_give_errors_not_panics() {
    let tasks: toml::Table = toml::from_str(CHEETAH_VEL_TASKS.1).unwrap();
    let physics: PhysicsParams = tasks["physics"].clone().try_into().unwrap();
    survive("half_cheetah.xml", HALF_CHEETAH.1, 2000, |xml| {
        ArticulatedModel::from_mjcf(HALF_CHEETAH.0, xml, physics)
    });
}
