//! Torque-driven articulated robots described in MJCF, simulated as one rapier multibody.
//!
//! The MJCF file (under `assets/`) is parsed once by `rapier3d-mjcf`, which compiles MuJoCo's
//! defaults, `inertiafromgeom`/`settotalmass` masses and joint frames. The insertion into a
//! world is ours, because the references' robots need what the generic loader does not do
//! (measured with rapier 0.36):
//!
//! - reduced coordinates only (impulse-joint chains of these robots blow up);
//! - a planar root (MuJoCo `rootx`/`rootz`/`rooty`) becomes one 3-DoF joint to a fixed anchor,
//!   not a chain through massless bodies; a `<freejoint>` root stays a free multibody root;
//! - joint damping, armature and springs are set per DoF, after zeroing rapier's hidden default
//!   damping of 0.1 on every angular DoF; the springs are integrated implicitly;
//! - `<motor>` actuators are torques τ = gear·clip(u) applied as equal and opposite body
//!   torques on every physics step (rapier projects them by Jᵀ onto exactly that DoF);
//! - no self-collision (MuJoCo's contype 1 / conaffinity 0 on the robot), no sleeping;
//! - the state is read from the generalised coordinates, never from the link velocities,
//!   which lag one substep behind.
//!
//! A world is rebuilt from the parsed model at every reset: cheap (≈0.3 ms) and it leaves no
//! contact cache behind, so an episode depends only on its initial state.

use std::path::Path;

use rapier3d::prelude::*;
use rapier3d_mjcf::{MjcfDofKind, MjcfLoaderOptions, MjcfRobot};

use serde::Deserialize;

use crate::robots::robot_world::{RobotWorld, is_finite};
use crate::robots::soft_limit::SoftLimit;
use crate::scene::{Part, Scene};
use crate::{Fault, ProblemError};

/// Simulation settings MJCF does not carry to rapier (`[physics]` in a task file).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsParams {
    /// rapier solver substeps per physics step (`num_solver_iterations`).
    pub substeps: usize,
    /// Contact softness, natural frequency in Hz: MuJoCo's contact `solref` (timeconst 0.02,
    /// dampratio 1) with `solimp` dmax is a spring of ω = 1/(dmax·timeconst): 8.4 Hz for the
    /// ant (dmax 0.95), 9.95 Hz for the cheetah (0.8). rapier's default (30 Hz, ζ = 10) lets
    /// the ant's feet slide where MuJoCo's hold.
    pub contact_hz: f32,
    /// Contact damping ratio (MuJoCo's `solref` dampratio).
    pub contact_damping_ratio: f32,
    /// The hinge joints' soft limits; the values of the MJCF's joint defaults, which
    /// rapier3d-mjcf does not read.
    pub limits: SoftLimit,
}

/// How the robot's root body moves relative to the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RootKind {
    /// Translation along x and z, rotation about y: MuJoCo's `rootx`, `rootz`, `rooty`.
    Planar,
    /// A 6-DoF floating base: MuJoCo's `<freejoint>`.
    Free,
}

impl RootKind {
    /// Entries of the root in MuJoCo's `qpos` (planar: x, z, θ; free: position and w-first
    /// quaternion).
    pub fn nq(self) -> usize {
        match self {
            RootKind::Planar => 3,
            RootKind::Free => 7,
        }
    }

    /// Entries of the root in MuJoCo's `qvel`.
    pub fn nv(self) -> usize {
        match self {
            RootKind::Planar => 3,
            RootKind::Free => 6,
        }
    }
}

/// One hinge joint of the robot, in MuJoCo's qpos order.
#[derive(Debug, Clone, PartialEq)]
pub struct HingeSpec {
    /// The MJCF joint name.
    pub name: String,
    /// Joint range [lo, hi] in radians.
    pub range: [f32; 2],
    joint: usize,
    parent: usize,
    child: usize,
}

/// One `<motor>` actuator.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorSpec {
    /// The index of the driven joint in [`ArticulatedModel::hinges`].
    pub hinge: usize,
    /// Torque per unit of control, N·m.
    pub gear: f32,
    /// Control bounds [lo, hi]; controls are clipped to them.
    pub ctrl_range: [f32; 2],
}

/// A parsed robot: everything needed to build fresh worlds for it.
#[derive(Debug, Clone)]
pub struct ArticulatedModel {
    robot: MjcfRobot,
    root: RootKind,
    root_body: usize,
    hinges: Vec<HingeSpec>,
    actuators: Vec<ActuatorSpec>,
    timestep: f32,
    physics: PhysicsParams,
    /// Each hinge's inverse inertia at qpos0 (MuJoCo's `dof_invweight0`), for the soft limits.
    inv_weight: Vec<f32>,
}

fn asset_error(file: &str, message: impl Into<String>) -> ProblemError {
    ProblemError::Asset {
        file: file.to_string(),
        message: message.into(),
    }
}

/// The free axis of a one-DoF MJCF joint in its parent frame (rapier puts it on local x).
fn joint_axis(joint: &GenericJoint) -> Vector {
    joint.local_frame1.rotation * Vector::X
}

impl ArticulatedModel {
    /// Parses `xml` (named `file` in errors) and checks that the robot is one this module can
    /// build: a planar or free root and hinge joints driven by `<motor>` actuators.
    pub fn from_mjcf(file: &str, xml: &str, physics: PhysicsParams) -> Result<Self, ProblemError> {
        let options = MjcfLoaderOptions {
            skip_plane_geoms: false,
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            ..Default::default()
        };
        let (robot, model) = MjcfRobot::from_str(xml, options, Path::new("."))
            .map_err(|e| asset_error(file, format!("{e:#}")))?;
        let root_dof = robot
            .qpos_dofs
            .first()
            .ok_or_else(|| asset_error(file, "the model has no joints"))?;
        // A body with several joints is split by the loader into a chain through massless
        // intermediate bodies; the root is the real body at the end of that chain.
        let root_id = robot.bodies[root_dof.body].mjcf_body_id;
        let root_body = robot
            .bodies
            .iter()
            .position(|b| b.mjcf_body_id == root_id && !b.is_intermediate)
            .ok_or_else(|| asset_error(file, "the root body is missing"))?;
        let root_joints: Vec<usize> = (0..robot.joints.len())
            .filter(|&j| robot.bodies[robot.joints[j].link2].mjcf_body_id == root_id)
            .collect();
        let root = match root_dof.kind {
            MjcfDofKind::Free => RootKind::Free,
            MjcfDofKind::Slide => {
                let axes: Vec<Vector> = root_joints
                    .iter()
                    .map(|&j| joint_axis(&robot.joints[j].joint))
                    .collect();
                let planar = [Vector::X, Vector::Z, Vector::Y];
                let is_planar = axes.len() == 3
                    && axes
                        .iter()
                        .zip(planar)
                        .all(|(a, p)| (*a - p).length() < 1e-5)
                    && robot.joints[root_joints[0]].link1 == 0;
                if !is_planar {
                    return Err(asset_error(
                        file,
                        "the root must be a <freejoint> or slide x, slide z, hinge y from the world",
                    ));
                }
                RootKind::Planar
            }
            other => {
                return Err(asset_error(
                    file,
                    format!("unsupported root joint kind {other:?}"),
                ));
            }
        };
        let mut hinges = Vec::new();
        for dof in robot.qpos_dofs.iter().skip(root_joints.len().max(1)) {
            let j = dof
                .joint
                .ok_or_else(|| asset_error(file, "a free joint below the root"))?;
            let joint = &robot.joints[j];
            let name = joint.name.clone().unwrap_or_default();
            if dof.kind != MjcfDofKind::Hinge {
                return Err(asset_error(
                    file,
                    format!("joint '{name}': only hinge joints are supported below the root"),
                ));
            }
            let limit = joint.joint.limits[3];
            hinges.push(HingeSpec {
                name,
                range: [limit.min, limit.max],
                joint: j,
                parent: joint.link1,
                child: joint.link2,
            });
        }
        let mut actuators = Vec::new();
        for (i, binding) in robot.actuators.iter().enumerate() {
            let a = &binding.actuator;
            let hinge = binding
                .joint_index
                .and_then(|j| hinges.iter().position(|h| h.joint == j))
                .ok_or_else(|| {
                    asset_error(file, format!("actuator {i} does not drive a hinge joint"))
                })?;
            let range = a.ctrl_range.unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
            actuators.push(ActuatorSpec {
                hinge,
                gear: a.gear[0] as f32,
                ctrl_range: [range[0] as f32, range[1] as f32],
            });
        }
        let mut this = Self {
            robot,
            root,
            root_body,
            hinges,
            actuators,
            timestep: model.option.timestep as f32,
            physics,
            inv_weight: Vec::new(),
        };
        let mut nominal = this
            .try_build(&this.qpos0(), &vec![0.0; this.nv()])
            .map_err(|e| asset_error(file, e))?;
        this.inv_weight = nominal.inverse_inertia();
        Ok(this)
    }

    /// The root's kind.
    pub fn root(&self) -> RootKind {
        self.root
    }

    /// The hinge joints in MuJoCo's qpos order.
    pub fn hinges(&self) -> &[HingeSpec] {
        &self.hinges
    }

    /// The actuators in MJCF order (the action order).
    pub fn actuators(&self) -> &[ActuatorSpec] {
        &self.actuators
    }

    /// MuJoCo's `nq`.
    pub fn nq(&self) -> usize {
        self.root.nq() + self.hinges.len()
    }

    /// MuJoCo's `nv`.
    pub fn nv(&self) -> usize {
        self.root.nv() + self.hinges.len()
    }

    /// The physics timestep from `<option timestep>`, s.
    pub fn timestep(&self) -> f32 {
        self.timestep
    }

    /// The model's nominal `qpos` (MuJoCo's `qpos0`): the root where the MJCF puts it, every
    /// hinge at 0.
    pub fn qpos0(&self) -> Vec<f32> {
        let mut q = vec![0.0; self.nq()];
        if self.root == RootKind::Free {
            let pose = self.robot.bodies[self.root_body].body.position();
            q[..3].copy_from_slice(&pose.translation.to_array());
            let r = pose.rotation;
            q[3..7].copy_from_slice(&[r.w, r.x, r.y, r.z]);
        }
        q
    }

    /// Builds a world holding the robot in state (`qpos`, `qvel`), MuJoCo layouts. A free
    /// root's quaternion is normalised, as MuJoCo does.
    pub fn build(&self, qpos: &[f32], qvel: &[f32]) -> Articulation {
        self.try_build(qpos, qvel)
            .expect("from_mjcf built this model once, so it builds")
    }

    /// [`Self::build`], or what in the model prevents building it (a joint between bodies the
    /// loader did not create, bodies that do not form a tree).
    fn try_build(&self, qpos: &[f32], qvel: &[f32]) -> Result<Articulation, String> {
        assert_eq!(qpos.len(), self.nq(), "qpos length");
        assert_eq!(qvel.len(), self.nv(), "qvel length");
        let mut world = PhysicsWorld::new();
        world.gravity = self.robot.gravity;
        world.integration_parameters.dt = self.timestep;
        world.integration_parameters.num_solver_iterations = self.physics.substeps;
        let contact =
            SpringCoefficients::new(self.physics.contact_hz, self.physics.contact_damping_ratio);
        world.integration_parameters.contact_softness = contact;
        world.integration_parameters.static_contact_softness = contact;
        let robot = self.robot.clone();
        let mut handles = vec![None; robot.bodies.len()];
        let mut named = Vec::new();
        for (i, b) in robot.bodies.into_iter().enumerate() {
            if b.is_intermediate {
                continue;
            }
            let h = world.bodies.insert(b.body);
            if let Some(name) = b.name {
                named.push((name, h));
            }
            for c in b.colliders {
                world.colliders.insert_with_parent(c, h, &mut world.bodies);
            }
            world.bodies[h].recompute_mass_properties_from_colliders(&world.colliders);
            handles[i] = Some(h);
        }
        let body = |i: usize| need(handles[i], "a joint between two built bodies");
        let root_handle = body(self.root_body)?;
        let mb = &mut world.multibody_joints;
        if self.root == RootKind::Planar {
            let anchor = world.bodies.insert(RigidBodyBuilder::fixed());
            let origin = *world.bodies[root_handle].position();
            let planar = GenericJointBuilder::new(
                JointAxesMask::LIN_Y | JointAxesMask::ANG_X | JointAxesMask::ANG_Z,
            )
            .local_frame1(Pose::from_translation(origin.translation))
            .build();
            mb.insert(anchor, root_handle, planar, true)
                .ok_or_else(|| "the planar root joint cannot be inserted".to_string())?;
        }
        for h in &self.hinges {
            let mut joint = self.robot.joints[h.joint].joint;
            // Actuation is by torque pairs and limits are MuJoCo's soft ones (`soft_limit`):
            // the loader's motors and rapier's hard limits are off.
            joint.motor_axes = JointAxesMask::empty();
            joint.limit_axes = JointAxesMask::empty();
            mb.insert(body(h.parent)?, body(h.child)?, joint, true)
                .ok_or_else(|| "the bodies do not form a tree".to_string())?;
        }
        let link = *mb
            .rigid_body_link(root_handle)
            .ok_or_else(|| "the root is not in the multibody".to_string())?;
        let multibody = mb
            .get_multibody_mut(link.multibody)
            .ok_or_else(|| "the multibody is missing".to_string())?;
        // Settles the root's kind (a fixed anchor has no DoFs), which re-lays out the DoFs:
        // per-DoF parameters and assembly ids are only valid after this.
        multibody.forward_kinematics(&world.bodies, true);
        multibody.set_self_contacts_enabled(false);
        multibody.damping_mut().fill(0.0);
        let mut dofs = Vec::with_capacity(self.hinges.len());
        for h in &self.hinges {
            let child = body(h.child)?;
            let id = world
                .multibody_joints
                .rigid_body_link(child)
                .ok_or_else(|| "a hinge's link is missing".to_string())?
                .id;
            let joint = &self.robot.joints[h.joint];
            let multibody = world
                .multibody_joints
                .get_multibody_mut(link.multibody)
                .ok_or_else(|| "the multibody is missing".to_string())?;
            let l = multibody
                .link_mut(id)
                .ok_or_else(|| "a hinge's link is missing".to_string())?;
            let dof = l.assembly_id();
            l.joint
                .set_spring(3, joint.spring_stiffness_per_dof, joint.spring_ref);
            multibody.damping_mut()[dof] = joint.damping_per_dof;
            multibody.armature_mut()[dof] = joint.armature_per_dof;
            dofs.push(HingeLink {
                link: id,
                dof,
                parent: body(h.parent)?,
                child,
                axis: joint.joint.local_frame2.rotation * Vector::X,
                range: h.range,
                // Unset only in the load-time build that measures it, which never steps; NaN
                // would turn any use into a reported fault.
                inv_weight: self.inv_weight.get(dofs.len()).copied().unwrap_or(f32::NAN),
            });
        }
        let root_dof = world
            .multibody_joints
            .get_multibody(link.multibody)
            .ok_or_else(|| "the multibody is missing".to_string())?
            .link(link.id)
            .ok_or_else(|| "the root link is missing".to_string())?
            .assembly_id();
        let mut art = Articulation {
            world,
            multibody: link.multibody,
            root: self.root,
            root_body: root_handle,
            named,
            root_link: link.id,
            root_dof,
            hinges: dofs,
            actuators: self.actuators.clone(),
            limits: self.physics.limits,
            dt: self.timestep,
            torques: vec![0.0; self.hinges.len()],
        };
        art.set_state(qpos, qvel);
        Ok(art)
    }
}

/// `value`, or an error saying that `what` is missing.
fn need<T>(value: Option<T>, what: &str) -> Result<T, String> {
    value.ok_or_else(|| format!("{what} is missing"))
}

/// A hinge's place in the built multibody.
#[derive(Debug, Clone, Copy)]
struct HingeLink {
    link: usize,
    dof: usize,
    parent: RigidBodyHandle,
    child: RigidBodyHandle,
    /// The hinge axis in the child's frame.
    axis: Vector,
    /// Joint range [lo, hi], rad.
    range: [f32; 2],
    /// Inverse inertia at qpos0 (MuJoCo's `dof_invweight0`), for the soft limit.
    inv_weight: f32,
}

/// A built robot in its own world.
pub struct Articulation {
    world: PhysicsWorld,
    multibody: MultibodyIndex,
    root: RootKind,
    root_body: RigidBodyHandle,
    /// The MJCF bodies by name (the world body has none).
    named: Vec<(String, RigidBodyHandle)>,
    root_link: usize,
    root_dof: usize,
    hinges: Vec<HingeLink>,
    actuators: Vec<ActuatorSpec>,
    limits: SoftLimit,
    dt: f32,
    torques: Vec<f32>,
}

impl Articulation {
    /// Places the robot in state (`qpos`, `qvel`), MuJoCo layouts, as seen from the nominal
    /// build pose (all generalised coordinates zero).
    fn set_state(&mut self, qpos: &[f32], qvel: &[f32]) {
        let (nq, nv) = (self.root.nq(), self.root.nv());
        if self.root == RootKind::Free {
            let r = Rotation::from_xyzw(qpos[4], qpos[5], qpos[6], qpos[3]).normalize();
            let pose = Pose::from_parts(Vector::new(qpos[0], qpos[1], qpos[2]), r);
            self.world.bodies[self.root_body].set_position(pose, true);
            let (bodies, mb) = self.world.bodies_and_robot(self.multibody);
            mb.forward_kinematics(bodies, true);
        }
        let ndofs = self.world.robot(self.multibody).ndofs();
        let mut disp = vec![0.0; ndofs];
        if self.root == RootKind::Planar {
            disp[self.root_dof..self.root_dof + 3].copy_from_slice(&qpos[..3]);
        }
        for (h, &q) in self.hinges.iter().zip(&qpos[nq..]) {
            disp[h.dof] = q;
        }
        let root_rotation = *self.world.bodies[self.root_body].rotation();
        let (root, root_dof) = (self.root, self.root_dof);
        // Field borrows, not `bodies_and_robot`: the hinges are read while the multibody
        // is written.
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .expect("multibody exists");
        mb.apply_displacements(&disp);
        let mut v = mb.generalized_velocity_mut();
        v.fill(0.0);
        match root {
            RootKind::Planar => {
                for i in 0..3 {
                    v[root_dof + i] = qvel[i];
                }
            }
            RootKind::Free => {
                // MuJoCo's free-joint angular velocity is in the body frame, rapier's in the
                // world frame.
                let w = root_rotation * Vector::new(qvel[3], qvel[4], qvel[5]);
                for i in 0..3 {
                    v[root_dof + i] = qvel[i];
                    v[root_dof + 3 + i] = w[i];
                }
            }
        }
        for (h, &qd) in self.hinges.iter().zip(&qvel[nv..]) {
            v[h.dof] = qd;
        }
        let (bodies, mb) = self.world.bodies_and_robot(self.multibody);
        mb.forward_kinematics(bodies, false);
        mb.update_rigid_bodies(bodies, true);
    }

    /// MuJoCo's `qpos`: root coordinates then hinge angles.
    pub fn qpos(&self) -> Vec<f32> {
        let mb = self.world.robot(self.multibody);
        let root = mb.link(self.root_link).expect("root link");
        let mut q = Vec::with_capacity(self.root.nq() + self.hinges.len());
        match self.root {
            RootKind::Planar => {
                let c = root.joint().coords();
                q.extend([c[0], c[2], c[4]]);
            }
            RootKind::Free => {
                let pose = self.world.bodies[self.root_body].position();
                let r = pose.rotation;
                q.extend(pose.translation.to_array());
                q.extend([r.w, r.x, r.y, r.z]);
            }
        }
        for h in &self.hinges {
            q.push(mb.link(h.link).expect("hinge link").joint().coords()[3]);
        }
        q
    }

    /// MuJoCo's `qvel`: root velocities (a free root's angular velocity in the body frame)
    /// then hinge velocities.
    pub fn qvel(&self) -> Vec<f32> {
        let mb = self.world.robot(self.multibody);
        let v = mb.generalized_velocity();
        let d = self.root_dof;
        let mut out = Vec::with_capacity(self.root.nv() + self.hinges.len());
        match self.root {
            RootKind::Planar => out.extend([v[d], v[d + 1], v[d + 2]]),
            RootKind::Free => {
                let r = self.world.bodies[self.root_body].rotation();
                let w = r.inverse() * Vector::new(v[d + 3], v[d + 4], v[d + 5]);
                out.extend([v[d], v[d + 1], v[d + 2]]);
                out.extend(w.to_array());
            }
        }
        out.extend(self.hinges.iter().map(|h| v[h.dof]));
        out
    }

    /// The root body's origin in world coordinates (gym's `get_body_com`, which is `xpos`).
    pub fn root_position(&self) -> Vector {
        self.world.bodies[self.root_body].translation()
    }

    /// Sets the world's gravity (tests of conservation laws switch it off).
    pub fn set_gravity(&mut self, gravity: Vector) {
        self.world.gravity = gravity;
    }

    /// Each named MJCF body's mass (kg) and world pose of its frame (MuJoCo's `xpos`/`xquat`),
    /// in MJCF order: what a cross-check compares with MuJoCo's compiled model.
    pub fn bodies(&self) -> Vec<(String, f32, Pose)> {
        self.named
            .iter()
            .map(|(name, h)| {
                let rb = &self.world.bodies[*h];
                (name.clone(), rb.mass(), *rb.position())
            })
            .collect()
    }

    /// The robot's collision geometry (every moving body) and the fixed scenery.
    pub fn scene(&self) -> Scene {
        Scene::of_world(&self.world, |body| match body {
            Some(h) if !self.world.bodies[h].is_fixed() => Part::Robot,
            _ => Part::Scenery,
        })
    }

    /// World poses of the robot's links, root first.
    pub fn link_poses(&self) -> Vec<Pose> {
        self.world
            .robot(self.multibody)
            .links()
            .map(|l| *self.world.bodies[l.rigid_body_handle()].position())
            .collect()
    }

    /// The robot's centre of mass in world coordinates.
    pub fn center_of_mass(&self) -> Vector {
        let (mut m, mut c) = (0.0, Vector::ZERO);
        for link in self.world.robot(self.multibody).links() {
            let rb = &self.world.bodies[link.rigid_body_handle()];
            m += rb.mass();
            c += rb.mass() * rb.center_of_mass();
        }
        c / m
    }

    /// Total angular momentum of the robot's bodies about the world origin, from the
    /// generalised velocities (the link velocities lag a substep).
    pub fn angular_momentum(&self) -> Vector {
        let mb = self.world.robot(self.multibody);
        let v = mb.generalized_velocity();
        let mut l = Vector::ZERO;
        for (id, link) in mb.links().enumerate() {
            let rb = &self.world.bodies[link.rigid_body_handle()];
            let twist = mb.body_jacobian(id) * v;
            let lin = Vector::new(twist[0], twist[1], twist[2]);
            let ang = Vector::new(twist[3], twist[4], twist[5]);
            let props = rb.mass_properties().local_mprops;
            let r = glamx::Mat3::from_quat(*rb.rotation());
            let inertia = r * props.reconstruct_inertia_matrix() * r.transpose();
            l += rb.mass() * rb.center_of_mass().cross(lin) + inertia * ang;
        }
        l
    }

    /// Each hinge's inverse inertia diag(M⁻¹) at the current pose, armature included.
    fn inverse_inertia(&mut self) -> Vec<f32> {
        let (bodies, mb) = self.world.bodies_and_robot(self.multibody);
        let diag = mb.dof_inverse_inertia(bodies);
        self.hinges.iter().map(|h| diag[h.dof]).collect()
    }

    /// Runs one physics step under controls `ctrl` (one per actuator, clipped to the control
    /// range). A non-finite or quarantined result is a fault.
    pub fn step(&mut self, ctrl: &[f32]) -> Result<(), Fault> {
        self.torques.fill(0.0);
        for (a, &u) in self.actuators.iter().zip(ctrl) {
            self.torques[a.hinge] += a.gear * u.clamp(a.ctrl_range[0], a.ctrl_range[1]);
        }
        let mb = self
            .world
            .multibody_joints
            .get_multibody(self.multibody)
            .expect("multibody exists");
        let v = mb.generalized_velocity();
        for (h, tau) in self.hinges.iter().zip(&mut self.torques) {
            let q = mb.link(h.link).expect("hinge link").joint().coords()[3];
            *tau += self
                .limits
                .torque(h.range, q, v[h.dof], h.inv_weight, *tau, self.dt);
        }
        // Torques persist in rapier until reset; every link is some hinge's child or parent.
        for h in &self.hinges {
            self.world.bodies[h.child].reset_torques(false);
            self.world.bodies[h.parent].reset_torques(false);
        }
        for (h, &tau) in self.hinges.iter().zip(&self.torques) {
            let axis = *self.world.bodies[h.child].rotation() * h.axis;
            self.world.bodies[h.child].add_torque(axis * tau, false);
            self.world.bodies[h.parent].add_torque(-axis * tau, false);
        }
        self.world.step();
        if !self.world.quarantine().is_empty() {
            return Err(Fault::Quarantined);
        }
        let mb = self.world.robot(self.multibody);
        let finite = is_finite(mb)
            && self.world.bodies[self.root_body]
                .position()
                .translation
                .is_finite()
            && self.world.bodies[self.root_body].rotation().is_finite();
        if finite {
            Ok(())
        } else {
            Err(Fault::NonFiniteState)
        }
    }
}
