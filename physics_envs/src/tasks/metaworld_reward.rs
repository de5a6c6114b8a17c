//! Meta-World's reward building blocks: dm_control's `tolerance` with the long-tail and gaussian sigmoids,
//! the Hamacher product, and the gripper-caging rewards (the base class's, used by push and
//! basketball, pick-place's own and sweep's own).
//!
//! Source: Meta-World v2 `metaworld/envs/reward_utils.py`, `sawyer_xyz_env.py`
//! (`_gripper_caging_reward`), `sawyer_pick_place_v2.py` and `sawyer_sweep_v2.py` (their own
//! `_gripper_caging_reward`); the tolerance functions come from
//! dm_control's `rewards.py`.

use rapier3d::prelude::Vector;

/// The long-tail sigmoid's scale for value_at_margin = 0.1: √(1/0.1 − 1) = 3.
const LONG_TAIL_SCALE: f32 = 3.0;

/// `tolerance(x, bounds = (lo, hi), margin, sigmoid = "long_tail", value_at_margin = 0.1)`:
/// 1 inside the bounds, 1 / (1 + (3·d/margin)²) outside at distance d, 0 outside if margin is 0.
pub fn tolerance(x: f32, lo: f32, hi: f32, margin: f32) -> f32 {
    if (lo..=hi).contains(&x) {
        return 1.0;
    }
    if margin <= 0.0 {
        return 0.0;
    }
    let d = if x < lo { lo - x } else { x - hi } / margin;
    1.0 / (1.0 + (LONG_TAIL_SCALE * d).powi(2))
}

/// The gaussian sigmoid's scale for value_at_margin = 0.1: √(−2 ln 0.1).
const GAUSSIAN_SCALE: f32 = 2.145_966;

/// `tolerance(x, bounds = (lo, hi), margin, sigmoid = "gaussian", value_at_margin = 0.1)`:
/// 1 inside the bounds, exp(−½ (s·d/margin)²) outside at distance d, 0 outside if margin is 0.
pub fn tolerance_gaussian(x: f32, lo: f32, hi: f32, margin: f32) -> f32 {
    if (lo..=hi).contains(&x) {
        return 1.0;
    }
    if margin <= 0.0 {
        return 0.0;
    }
    let d = if x < lo { lo - x } else { x - hi } / margin;
    (-0.5 * (GAUSSIAN_SCALE * d).powi(2)).exp()
}

/// `rect_prism_tolerance(curr, zero, one)`: 1 outside the axis-aligned box spanned by the
/// corners `zero` and `one`; inside, the product over the axes of (curr − zero)/(one − zero),
/// 0 at the `zero` corner.
pub fn rect_prism_tolerance(curr: Vector, zero: Vector, one: Vector) -> f32 {
    let (c, z, o) = (curr.to_array(), zero.to_array(), one.to_array());
    let inside = (0..3).all(|k| (z[k].min(o[k])..=z[k].max(o[k])).contains(&c[k]));
    if !inside {
        return 1.0;
    }
    (0..3).map(|k| (c[k] - z[k]) / (o[k] - z[k])).product()
}

/// The Hamacher t-norm a·b / (a + b − a·b), 0 when both are 0.
pub fn hamacher_product(a: f32, b: f32) -> f32 {
    let denominator = a + b - a * b;
    if denominator > 0.0 {
        a * b / denominator
    } else {
        0.0
    }
}

/// What the caging rewards read from the scene.
#[derive(Debug, Clone, Copy)]
pub struct CagingInput {
    /// Gripper command `a[3]`.
    pub grip: f32,
    /// Object position now.
    pub obj: Vector,
    /// Object position at reset.
    pub obj_init: Vector,
    /// Tool centre point now.
    pub tcp: Vector,
    /// Tool centre point at reset.
    pub tcp_init: Vector,
    /// Left and right pad positions now.
    pub pads: [Vector; 2],
    /// Left and right pad positions the caging margins are measured from (Meta-World reads
    /// its init pads as live views, so its envs pass the current pads here).
    pub pads_init: [Vector; 2],
}

fn xz_distance(a: Vector, b: Vector) -> f32 {
    ((a.x - b.x).powi(2) + (a.z - b.z).powi(2)).sqrt()
}

/// The xz caging term, the gripping gate and the combination shared by both rewards.
fn combine(input: &CagingInput, caging_y: f32, xz_thresh: f32, high_density: bool) -> f32 {
    let margin = xz_distance(input.obj_init, input.tcp_init) - xz_thresh;
    let caging_xz = tolerance(xz_distance(input.tcp, input.obj), 0.0, xz_thresh, margin);
    let caging = hamacher_product(caging_y, caging_xz);
    let gripping = if caging > 0.97 {
        input.grip.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let caged_and_gripped = hamacher_product(caging, gripping);
    if high_density {
        (caged_and_gripped + caging) / 2.0
    } else {
        caged_and_gripped
    }
}

/// The base class's `_gripper_caging_reward` (push uses obj_radius 0.015, pad threshold 0.05,
/// xz threshold 0.005, high density). Each pad's margin is measured from the pad's *current*
/// y to the object's initial y, as Meta-World does.
pub fn gripper_caging(
    input: &CagingInput,
    obj_radius: f32,
    pad_success_thresh: f32,
    xz_thresh: f32,
    high_density: bool,
) -> f32 {
    let cage = |pad: Vector| {
        let margin = ((pad.y - input.obj_init.y).abs() - pad_success_thresh).abs();
        tolerance(
            (pad.y - input.obj.y).abs(),
            obj_radius,
            pad_success_thresh,
            margin,
        )
    };
    let caging_y = hamacher_product(cage(input.pads[0]), cage(input.pads[1]));
    combine(input, caging_y, xz_thresh, high_density)
}

/// Pick-place's own `_gripper_caging_reward`: signed pad offsets (positive when the object is
/// between the pads), margins from the object's current y to each pad's initial y, pad
/// margin 0.05, xz margin 0.005, object radius 0.015, always high density.
pub fn pick_place_caging(input: &CagingInput) -> f32 {
    const PAD: f32 = 0.05;
    const XZ: f32 = 0.005;
    const RADIUS: f32 = 0.015;
    let [left, right] = input.pads;
    let [left_init, right_init] = input.pads_init;
    let margin = |pad_init: Vector| ((input.obj.y - pad_init.y).abs() - PAD).abs();
    let left_cage = tolerance(left.y - input.obj.y, RADIUS, PAD, margin(left_init));
    let right_cage = tolerance(input.obj.y - right.y, RADIUS, PAD, margin(right_init));
    combine(input, hamacher_product(left_cage, right_cage), XZ, true)
}

/// sweep-v2's own `_gripper_caging_reward`: signed pad offsets and margins as pick-place's, a
/// second "gripping" tolerance with bounds (r, r + 0.01), an xz term of 0.005, the gate at
/// caging > 0.95 and (caging + gripping) / 2; the grip command is not read.
pub fn sweep_caging(input: &CagingInput) -> f32 {
    const PAD: f32 = 0.05;
    const RADIUS: f32 = 0.02;
    const GRIP_BAND: f32 = 0.01;
    const XZ: f32 = 0.005;
    let [left, right] = input.pads;
    let [left_init, right_init] = input.pads_init;
    let margin = |pad_init: Vector| ((input.obj.y - pad_init.y).abs() - PAD).abs();
    let (dl, dr) = (left.y - input.obj.y, input.obj.y - right.y);
    let (ml, mr) = (margin(left_init), margin(right_init));
    let y_cage = hamacher_product(
        tolerance(dl, RADIUS, PAD, ml),
        tolerance(dr, RADIUS, PAD, mr),
    );
    let y_grip = hamacher_product(
        tolerance(dl, RADIUS, RADIUS + GRIP_BAND, ml),
        tolerance(dr, RADIUS, RADIUS + GRIP_BAND, mr),
    );
    let xz_margin = xz_distance(input.obj_init, input.tcp_init) - XZ;
    let caging_xz = tolerance(xz_distance(input.tcp, input.obj), 0.0, XZ, xz_margin);
    let caging = hamacher_product(y_cage, caging_xz);
    let gripping = if caging > 0.95 { y_grip } else { 0.0 };
    (caging + gripping) / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_is_one_inside_and_a_tenth_at_the_margin() {
        assert_eq!(tolerance(0.03, 0.0, 0.05, 0.2), 1.0);
        assert!((tolerance(0.25, 0.0, 0.05, 0.2) - 0.1).abs() < 1e-6);
        assert!((tolerance(-0.2, 0.0, 0.05, 0.2) - 0.1).abs() < 1e-6);
        assert_eq!(tolerance(0.3, 0.0, 0.05, 0.0), 0.0);
    }

    #[test]
    fn gaussian_tolerance_is_a_tenth_at_the_margin() {
        assert_eq!(tolerance_gaussian(0.004, 0.0, 0.005, 0.1), 1.0);
        assert!((tolerance_gaussian(0.105, 0.0, 0.005, 0.1) - 0.1).abs() < 1e-5);
        assert_eq!(tolerance_gaussian(0.3, 0.0, 0.05, 0.0), 0.0);
    }

    #[test]
    fn rect_prism_tolerance_is_one_outside_and_grows_from_the_zero_corner() {
        let (zero, one) = (Vector::new(0.1, -0.1, 0.0), Vector::new(-0.1, 0.1, 0.2));
        assert_eq!(
            rect_prism_tolerance(Vector::new(0.2, 0.0, 0.1), zero, one),
            1.0
        );
        assert_eq!(rect_prism_tolerance(zero, zero, one), 0.0);
        let mid = rect_prism_tolerance(Vector::new(0.0, 0.0, 0.1), zero, one);
        assert!((mid - 0.125).abs() < 1e-6, "{mid}");
    }

    #[test]
    fn hamacher_product_is_a_t_norm() {
        assert_eq!(hamacher_product(0.0, 0.0), 0.0);
        assert_eq!(hamacher_product(1.0, 0.4), 0.4);
        assert!((hamacher_product(0.5, 0.5) - 1.0 / 3.0).abs() < 1e-6);
    }
}
