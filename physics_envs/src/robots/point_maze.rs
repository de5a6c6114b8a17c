//! The D4RL point mass in a maze, on rapier3d.
//!
//! | | |
//! |---|---|
//! | body | sphere r = 0.1, 4.18879 kg, two slide joints (x = row axis, y = column axis) |
//! | actuators | force = 100·u per axis, u clipped to [−1, 1] |
//! | joint damping | 1 N·s/m per axis, applied implicitly like MuJoCo's Euler integrator |
//! | velocity | clipped to [−5, 5] per axis before every step (`clip_velocity`) |
//! | contacts | frictionless, ball vs walls only; gravity 0 |
//! | timestep | 0.01 s, one physics step per env step |
//!
//! Source: D4RL `d4rl/pointmaze/maze_model.py` (`point_maze`, `MazeEnv.step`), values in
//! `assets/maze2d/medium.toml`. The scene works in qpos coordinates: the ball's world position
//! *is* qpos and the wall boxes are shifted by −`wall_offset`, which is D4RL's geometry moved by
//! a constant (−1.2, −1.2).
//!
//! Deviations, deliberate: adjacent wall cells are merged into larger boxes (same union, fewer
//! colliders, no internal edges); the ball's rotation is locked (frictionless contacts make it
//! irrelevant) and it moves only in the plane, so MuJoCo's ground plane is not needed.

use rapier3d::prelude::*;
use serde::Deserialize;

use crate::scene::{Part, Scene};
use crate::{Fault, MazeLayout};

/// The point mass's physical parameters (`[point_mass]` in the asset).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassParams {
    /// Sphere radius, m.
    pub radius: f32,
    /// Mass, kg.
    pub mass: f32,
    /// Motor gear, N per unit of control.
    pub gear: f32,
    /// Slide-joint damping, N·s/m.
    pub damping: f32,
    /// Per-axis velocity clip applied before each step, m/s.
    pub velocity_clip: f32,
    /// Physics timestep, s.
    pub timestep: f32,
    /// Control bounds [lo, hi].
    pub ctrl_range: [f32; 2],
    /// Contact friction coefficient.
    pub friction: f32,
}

/// A rapier world holding the maze walls and the ball.
pub struct PointMaze {
    world: PhysicsWorld,
    ball: RigidBodyHandle,
    params: PointMassParams,
}

impl PointMaze {
    /// Builds the scene with the ball at rest at the qpos origin; [`Self::set_state`] places it.
    pub fn new(layout: &MazeLayout, params: &PointMassParams, wall_half_z: f32) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = params.timestep;
        world.integration_parameters.num_solver_iterations = 1;
        let cell = |i: usize| i as f32 - layout.wall_offset;
        for block in layout.wall_blocks() {
            // Cell i spans [i − offset − 0.5, i − offset + 0.5]; a block spans its cells.
            let (r0, r1) = (cell(block.row0) - 0.5, cell(block.row1 - 1) + 0.5);
            let (c0, c1) = (cell(block.col0) - 0.5, cell(block.col1 - 1) + 0.5);
            let wall = ColliderBuilder::cuboid(0.5 * (r1 - r0), 0.5 * (c1 - c0), wall_half_z)
                .translation(Vector::new(0.5 * (r0 + r1), 0.5 * (c0 + c1), 0.0))
                .friction(params.friction)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(0.0);
            world.insert_collider(wall, None);
        }
        let body = RigidBodyBuilder::dynamic()
            .locked_axes(LockedAxes::TRANSLATION_LOCKED_Z | LockedAxes::ROTATION_LOCKED)
            // rapier damps as v ← v / (1 + dt·c) after the force update: with c = d/m this is
            // MuJoCo's implicit joint damping m·dv/dt = F − d·v.
            .linear_damping(params.damping / params.mass)
            .angular_damping(0.0)
            .can_sleep(false);
        let ball = ColliderBuilder::ball(params.radius)
            .mass(params.mass)
            .friction(params.friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(0.0);
        let (ball, _) = world.insert(body, ball);
        Self {
            world,
            ball,
            params: params.clone(),
        }
    }

    /// Places the ball at `qpos` with velocity `qvel`.
    pub fn set_state(&mut self, qpos: [f32; 2], qvel: [f32; 2]) {
        let body = &mut self.world.bodies[self.ball];
        body.set_translation(Vector::new(qpos[0], qpos[1], 0.0), true);
        body.set_linvel(Vector::new(qvel[0], qvel[1], 0.0), true);
    }

    /// Ball position in qpos coordinates.
    pub fn qpos(&self) -> [f32; 2] {
        let t = self.world.bodies[self.ball].translation();
        [t.x, t.y]
    }

    /// The walls and the ball (qpos coordinates, the ball at height 0).
    pub fn scene(&self) -> Scene {
        Scene::of_world(&self.world, |body| {
            if body == Some(self.ball) {
                Part::Robot
            } else {
                Part::Scenery
            }
        })
    }

    /// Ball velocity.
    pub fn qvel(&self) -> [f32; 2] {
        let v = self.world.bodies[self.ball].linvel();
        [v.x, v.y]
    }

    /// One physics step under control `u` (clipped to the control range), after clipping the
    /// velocity as D4RL's `step` does. A non-finite or quarantined result is reported as a fault.
    pub fn step(&mut self, u: [f32; 2]) -> Result<(), Fault> {
        let p = &self.params;
        let [lo, hi] = p.ctrl_range;
        let body = &mut self.world.bodies[self.ball];
        let v = body.linvel();
        let clip = p.velocity_clip;
        body.set_linvel(
            Vector::new(v.x.clamp(-clip, clip), v.y.clamp(-clip, clip), 0.0),
            true,
        );
        body.reset_forces(true);
        body.add_force(
            Vector::new(
                p.gear * u[0].clamp(lo, hi),
                p.gear * u[1].clamp(lo, hi),
                0.0,
            ),
            true,
        );
        self.world.step();
        if !self.world.quarantine().is_empty() {
            return Err(Fault::Quarantined);
        }
        let (q, v) = (self.qpos(), self.qvel());
        if q.iter().chain(v.iter()).all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(Fault::NonFiniteState)
        }
    }
}
