//! Prints the Sawyer scene's calibration numbers next to Meta-World's (measured
//! in MuJoCo 4.0.1 on Meta-World v2's reach scene with v3 weld settings): the
//! gripper-opening curve under a constant close command, the hand's lag behind a mocap moving
//! at 1 cm per step, the steady-state tracking error and the hand height at the mocap's floor.
//!
//! `cargo run --release -p physics_envs --example sawyer_calibration [-- PROBLEM]`: with a
//! problem id, under that problem's `[solver.<id>]` settings (e.g. `ml1-reach`).

use physics_envs::robots::sawyer::{SawyerModel, SceneParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut params = SceneParams::load()?;
    if let Some(problem) = std::env::args().nth(1) {
        params = params.for_problem(&problem);
    }
    let model = SawyerModel::with_params(params)?;
    let puck = model.params().puck.position;

    let mut scene = model.build(puck);
    let mut curve = Vec::new();
    for step in 1..=15 {
        scene.step(1.0)?;
        if [1, 2, 3, 5, 10, 15].contains(&step) {
            curve.push(format!("{:.3}", scene.gripper_opening()));
        }
    }
    println!(
        "| gripper opening after 1/2/3/5/10/15 close steps | {} | 0.999 / 0.983 / 0.957 / 0.881 / 0.587 / 0.284 |",
        curve.join(" / ")
    );

    let mut scene = model.build(puck);
    for _ in 0..40 {
        scene.move_mocap([1.0, 0.0, 0.0]);
        scene.step(-1.0)?;
    }
    let lag = scene.mocap_position() - scene.hand_position();
    println!(
        "| hand lag behind the mocap at 0.8 m/s along x (x; y, z) | {:.1} cm; {:.1}, {:.1} mm | 3.4 cm; ≤ 4 mm |",
        100.0 * lag.x,
        1000.0 * lag.y,
        1000.0 * lag.z
    );
    for _ in 0..40 {
        scene.step(-1.0)?;
    }
    let rest = scene.mocap_position().distance(scene.hand_position());
    println!(
        "| hand-mocap distance 40 steps after stopping | {:.2} mm | ≈ 5 mm (sag) |",
        1000.0 * rest
    );

    let mut scene = model.build(puck);
    for _ in 0..60 {
        scene.move_mocap([0.0, 0.0, -1.0]);
        scene.step(-1.0)?;
    }
    println!(
        "| hand z / TCP z with the mocap at its floor (0.05) | {:.3} / {:.3} | 0.046 / 0.001 |",
        scene.hand_position().z,
        scene.tcp_center().z
    );
    let home = model.build(puck);
    let h = home.hand_position();
    println!(
        "| hand after the reset | ({:.4}, {:.4}, {:.4}) | (0.0046, 0.6014, 0.1951) |",
        h.x, h.y, h.z
    );
    Ok(())
}
