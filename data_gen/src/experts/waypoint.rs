//! D4RL's waypoint controller for the point mass.
//!
//! D4RL `d4rl/pointmaze/waypoint_controller.py` (p_gain 10, d_gain −1, solve_thresh 0.1,
//! vel_thresh 0.1): plan grid waypoints to the target cell whenever the target cell changes,
//! jitter every waypoint but the last by −U(0, 1)·0.2 per axis (towards the cell's centre in
//! qpos coordinates), then PD-track the current waypoint with
//! `clip(10·(aim − pos) − 1·qvel, −1, 1)`, advancing when within 0.1 and slow. The task counts
//! as solved when the target is within 0.1 and the per-step displacement below 0.1; then the
//! controller aims at the target itself.

use physics_envs::{MazeLayout, Privileged};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::grid_plan::greedy_path;
use crate::policy::Policy;

/// Proportional gain.
pub const P_GAIN: f32 = 10.0;
/// Derivative gain (on qvel).
pub const D_GAIN: f32 = -1.0;
/// Distance under which a waypoint (or the target) is reached.
pub const SOLVE_THRESH: f32 = 0.1;
/// Per-step displacement under which the ball counts as slow.
pub const VEL_THRESH: f32 = 0.1;
/// Jitter scale of intermediate waypoints.
pub const JITTER: f32 = 0.2;

fn norm(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn gridify(p: [f32; 2]) -> [usize; 2] {
    p.map(|x| x.round().max(0.0) as usize)
}

/// The controller's state between steps.
pub struct WaypointController {
    layout: MazeLayout,
    rng: ChaCha8Rng,
    target: Option<[usize; 2]>,
    waypoints: Vec<[f32; 2]>,
    index: usize,
    prev_loc: [f32; 2],
    solved: bool,
}

impl WaypointController {
    /// A controller for `layout`; `seed` drives the waypoint jitter.
    pub fn new(layout: MazeLayout, seed: u64) -> Self {
        Self {
            layout,
            rng: ChaCha8Rng::seed_from_u64(seed),
            target: None,
            waypoints: Vec::new(),
            index: 0,
            prev_loc: [0.0; 2],
            solved: false,
        }
    }

    /// Whether the last call found the task solved.
    pub fn solved(&self) -> bool {
        self.solved
    }

    fn plan(&mut self, location: [f32; 2], target: [usize; 2]) {
        let start = gridify(location);
        let path = greedy_path(&self.layout, start, target);
        self.waypoints = path
            .iter()
            .map(|&cell| {
                let p = cell.map(|x| x as f32);
                if cell == target {
                    p
                } else {
                    p.map(|x| x - self.rng.random::<f32>() * JITTER)
                }
            })
            .collect();
        self.index = 0;
        self.prev_loc = start.map(|x| x as f32);
        self.target = Some(target);
    }

    /// The action at `location` with velocity `velocity` towards the cell of `target`.
    pub fn control(
        &mut self,
        location: [f32; 2],
        velocity: [f32; 2],
        target: [f32; 2],
    ) -> [f32; 2] {
        let cell = gridify(target);
        if self.target != Some(cell) {
            self.plan(location, cell);
        }
        let goal = cell.map(|x| x as f32);
        let dist = norm(location, goal);
        let displacement = norm(self.prev_loc, location);
        let not_solved = dist >= SOLVE_THRESH || displacement >= VEL_THRESH;
        let aim = if not_solved {
            self.waypoints[self.index]
        } else {
            goal
        };
        let action = [0, 1]
            .map(|i| (P_GAIN * (aim[i] - location[i]) + D_GAIN * velocity[i]).clamp(-1.0, 1.0));
        if not_solved
            && norm(location, aim) < SOLVE_THRESH
            && displacement < VEL_THRESH
            && self.index + 1 < self.waypoints.len()
        {
            self.index += 1;
        }
        self.prev_loc = location;
        self.solved = !not_solved;
        action
    }
}

/// The waypoint controller as a [`Policy`] reading position, velocity and goal from the
/// privileged state.
pub struct WaypointExpert {
    layout: MazeLayout,
    controller: WaypointController,
}

impl WaypointExpert {
    /// An expert for `layout`.
    pub fn new(layout: MazeLayout) -> Self {
        Self {
            controller: WaypointController::new(layout.clone(), 0),
            layout,
        }
    }
}

impl Policy for WaypointExpert {
    fn reset(&mut self, seed: u64) {
        self.controller = WaypointController::new(self.layout.clone(), seed);
    }

    fn act(&mut self, _obs: &[f32], state: &Privileged) -> Vec<f32> {
        let q = [state.qpos[0], state.qpos[1]];
        let v = [state.qvel[0], state.qvel[1]];
        let g = [state.goal[0], state.goal[1]];
        self.controller.control(q, v, g).to_vec()
    }

    fn solved(&self) -> bool {
        self.controller.solved()
    }
}
