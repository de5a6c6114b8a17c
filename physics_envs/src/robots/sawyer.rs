//! The Meta-World v2 Sawyer scene on rapier3d: the URDF arm as one multibody, a mocap weld on
//! the hand, two position-controlled fingers, the table, the walls and the puck.
//!
//! | | |
//! |---|---|
//! | arm | `assets/sawyer/sawyer.urdf` via rapier3d-urdf, fixed base, the fixed links folded into their parents ([`crate::robots::urdf_fold`]); 7 hinges (damping 10, armature 0.001) |
//! | hand control | a kinematic `mocap` body welded to `hand` by a fixed joint with softness 8.4 Hz (MuJoCo's solref 0.02); on a multibody link rapier applies it to the position correction only |
//! | gripper | slide joints `r_close` / `l_close`, force = 400·(ctrl − q), armature 100, damping 1000 |
//! | contacts | gripper base, claws and pads against table, walls and puck; Max friction combine |
//! | timestep | one rapier step of 0.0125 s per env step, 4 solver substeps of 6 Gauss-Seidel sweeps; a problem may set its own ([`SolverSettings`]: ML1-Reach 1 of 16) (Meta-World: 5 steps of 0.0025 s) |
//!
//! Source: Meta-World `objects/assets/xyz_base.xml`, `scene/basic_scene.xml`,
//! `sawyer_xyz_env.py` (`set_xyz_action`, `_reset_hand`, `reset_mocap_welds`), Meta-World v2.0.0; values in
//! `assets/sawyer/scene.toml`.
//!
//! Deliberate deviations: one rapier step of 0.0125 s with 4 solver substeps stands in for
//! MuJoCo's 5 steps of 0.0025 s (rapier rebuilds the multibody mass matrix at every solver
//! substep, which is most of the cost; the gripper closing curve and the hand lag stay close to Meta-World's,
//! docs/environments/ml1.md), and a problem that never grasps may take one substep
//! ([`SolverSettings`]: ML1-Reach); the contact softness is rapier's default (60 Hz, ζ 10) because the
//! spring MuJoCo's solref maps to lets the pads bounce off the puck; the puck is a 16-sided prism
//! (see `puck_collider`); the reset starts from the arm pose Meta-World's reset ends in instead
//! of the straight arm (see `scene.toml`), and the result of that reset, identical for every
//! task because Meta-World has no reset noise, is computed once per model ([`SawyerModel::home`]);
//! rapier has no torsional friction, so condim 4 acts as condim 3.

use std::collections::BTreeMap;
use std::path::Path;

use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot, urdf_rs};
use serde::Deserialize;

use crate::assets::{SAWYER_SCENE, SAWYER_URDF, parse_toml};
use crate::robots::fixture::{BuiltFixture, FixtureSpec, ObjectSpec};
use crate::robots::robot_world::{RobotWorld, is_finite};
use crate::robots::urdf_fold::{FoldedRobot, LinkFrame, check_joint_links, fold_fixed_links};
use crate::scene::{Bone, Part, Scene};
use crate::{Fault, ProblemError};

/// `[physics]` of the scene file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenePhysics {
    /// Physics timestep, s.
    pub timestep: f32,
    /// Physics steps per environment step.
    pub frame_skip: usize,
    /// Gravity, m/s².
    pub gravity: [f32; 3],
    /// rapier solver iterations per physics step.
    pub solver_iterations: usize,
    /// Projected Gauss-Seidel iterations in each solver iteration (rapier's
    /// `num_internal_pgs_iterations`, default 1): the mocap weld and the squeezed grasp are
    /// stiff coupled constraints on one multibody, and a single sweep leaves them unconverged.
    pub pgs_iterations: usize,
    /// Fold the links on fixed joints (head, right_hand, hand, the pads) into their parents
    /// before building the multibody (see [`crate::robots::urdf_fold`]): the same dynamics with
    /// 10 links instead of 15.
    pub fold_fixed_links: bool,
    /// Contact spring natural frequency, Hz.
    pub contact_hz: f32,
    /// Contact spring damping ratio.
    pub contact_damping_ratio: f32,
    /// rapier's unbiased relax passes per substep (`num_internal_stabilization_iterations`):
    /// 0 keeps the momentum the weld and the grasp give a carried object.
    pub stabilization_iterations: usize,
}

/// `[arm]`: the seven hinges.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmParams {
    /// Joint damping, N·m·s/rad.
    pub damping: f32,
    /// Joint armature, kg·m².
    pub armature: f32,
    /// The arm pose the reset procedure starts from, rad.
    pub reset_qpos: [f32; 7],
}

/// `[mocap]`: the welded target that moves the hand.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MocapParams {
    /// Weld spring natural frequency, Hz.
    pub weld_hz: f32,
    /// Weld spring damping ratio.
    pub weld_damping_ratio: f32,
    /// The hand's rest offset from the mocap (world frame, m): the sag MuJoCo's soft weld
    /// leaves under gravity, which rapier's hard weld does not.
    pub weld_offset: [f32; 3],
    /// Metres of mocap motion per unit of action per env step.
    pub action_scale: f32,
    /// Lower bound of the mocap position.
    pub low: [f32; 3],
    /// Upper bound of the mocap position.
    pub high: [f32; 3],
    /// Mocap orientation (w, x, y, z).
    pub quat: [f32; 4],
    /// Iterations of the hand reset.
    pub reset_iterations: usize,
    /// Where the hand reset puts the mocap.
    pub hand_init: [f32; 3],
}

/// `[gripper]`: the finger actuators and sites.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperParams {
    /// Position-actuator gain, N/m.
    pub kp: f32,
    /// Slide-joint damping, N·s/m.
    pub damping: f32,
    /// Slide-joint armature, kg.
    pub armature: f32,
    /// Natural frequency of the slide joints' limits, Hz: MuJoCo's soft limit as a spring.
    pub limit_hz: f32,
    /// Damping ratio of the slide joints' limits.
    pub limit_damping_ratio: f32,
    /// The end-effector site in each claw's frame.
    pub site_offset: [f32; 3],
    /// Site distance that reads as a fully open gripper.
    pub opening_scale: f32,
}

/// `[friction]`: Coulomb coefficients.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionParams {
    /// Table, walls, claws and gripper base.
    pub default: f32,
    /// Finger pads.
    pub pad: f32,
    /// The puck.
    pub puck: f32,
}

/// A fixed box of the scene.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Centre, world frame.
    pub center: [f32; 3],
    /// Half extents.
    pub half_extents: [f32; 3],
}

/// `[floor]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorSpec {
    /// Height of the floor plane.
    pub height: f32,
}

/// `[puck]`: the object of reach, push and pick-place.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PuckParams {
    /// Cylinder radius.
    pub radius: f32,
    /// Cylinder half height.
    pub half_height: f32,
    /// Mass, kg.
    pub mass: f32,
    /// Principal inertia, kg·m².
    pub diag_inertia: [f32; 3],
    /// Rest position before a task places it.
    pub position: [f32; 3],
}

/// `[solver.<problem id>]`: one problem's solver budget, in place of `[physics]`'s. The
/// substeps are the cost of a step and only the grasp needs them (docs/environments/ml1.md).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    /// rapier solver iterations per physics step.
    pub solver_iterations: usize,
    /// Projected Gauss-Seidel iterations in each solver iteration.
    pub pgs_iterations: usize,
}

/// The whole scene file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneParams {
    /// Physics settings.
    pub physics: ScenePhysics,
    /// Per-problem solver settings, keyed by problem id.
    #[serde(default)]
    pub solver: BTreeMap<String, SolverSettings>,
    /// Arm joints.
    pub arm: ArmParams,
    /// Mocap weld.
    pub mocap: MocapParams,
    /// Fingers.
    pub gripper: GripperParams,
    /// Frictions.
    pub friction: FrictionParams,
    /// The table.
    pub table: BoxSpec,
    /// The retaining walls.
    pub wall: Vec<BoxSpec>,
    /// The floor.
    pub floor: FloorSpec,
    /// The puck.
    pub puck: PuckParams,
}

impl SceneParams {
    /// Parses the embedded `assets/sawyer/scene.toml`.
    pub fn load() -> Result<Self, ProblemError> {
        Self::parse(SAWYER_SCENE.1)
    }

    /// Parses a scene file's text (errors name `assets/sawyer/scene.toml`).
    pub fn parse(text: &str) -> Result<Self, ProblemError> {
        parse_toml((SAWYER_SCENE.0, text))
    }

    /// These parameters with `problem`'s `[solver.<id>]` settings, where the file has them.
    pub fn for_problem(mut self, problem: &str) -> Self {
        if let Some(s) = self.solver.get(problem) {
            self.physics.solver_iterations = s.solver_iterations;
            self.physics.pgs_iterations = s.pgs_iterations;
        }
        self
    }
}

/// The arm's joint names in DoF order.
pub const ARM_JOINTS: [&str; 7] = [
    "right_j0", "right_j1", "right_j2", "right_j3", "right_j4", "right_j5", "right_j6",
];
/// The finger joints: right, left.
pub const FINGER_JOINTS: [&str; 2] = ["r_close", "l_close"];

/// Collision groups: robot, puck, static scenery, fixtures.
const ROBOT: Group = Group::GROUP_1;
const PUCK: Group = Group::GROUP_2;
const STATIC: Group = Group::GROUP_3;
/// The ML10 fixtures: a moving link collides with its own housing.
const FIXTURE: Group = Group::GROUP_4;

/// The floor is a large box under `floor.height` (MuJoCo's plane), m.
const FLOOR_HALF_SIZE: f32 = 5.0;

fn groups(member: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(member, filter, InteractionTestMode::And)
}

fn vec3(v: [f32; 3]) -> Vector {
    Vector::new(v[0], v[1], v[2])
}

/// The arm and gripper state after the hand reset: the start of every episode.
#[derive(Debug, Clone, PartialEq)]
pub struct HomeState {
    /// Generalised coordinates of the multibody (rapier DoF order).
    pub coords: Vec<f32>,
    /// Generalised velocities.
    pub velocities: Vec<f32>,
    /// The mocap position.
    pub mocap: [f32; 3],
}

/// The parsed robot and scene, and the reset state derived from them.
#[derive(Clone)]
pub struct SawyerModel {
    params: SceneParams,
    robot: UrdfRobot,
    /// The name of each link `robot` builds a body for, in its order.
    link_names: Vec<String>,
    /// Every URDF link's frame on those bodies.
    frames: Vec<LinkFrame>,
    joint_names: Vec<String>,
    home: HomeState,
    /// A meta-task's own spring for contacts with fixed bodies (table, walls, fixtures), in
    /// place of `[physics]`'s ([`SawyerModel::with_static_contact`]).
    static_contact: Option<ContactSpring>,
}

/// A contact spring: natural frequency and damping ratio.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpring {
    /// Natural frequency, Hz.
    pub hz: f32,
    /// Damping ratio.
    pub damping_ratio: f32,
}

impl SawyerModel {
    /// Parses the embedded URDF and scene file and runs the hand reset once.
    pub fn load() -> Result<Self, ProblemError> {
        Self::with_params(SceneParams::load()?)
    }

    /// The embedded URDF with scene parameters `params` (for calibration and tests).
    pub fn with_params(params: SceneParams) -> Result<Self, ProblemError> {
        Self::from_urdf(SAWYER_URDF.1, params)
    }

    /// The arm of URDF text `xml` (errors name `assets/sawyer/sawyer.urdf`) in the scene of
    /// `params`.
    pub fn from_urdf(xml: &str, params: SceneParams) -> Result<Self, ProblemError> {
        Self::build_model(xml, params, None)
    }

    /// The parsed arm in the scene of `params`, with its own fixed-body contact spring if
    /// given, and the home state computed once with it.
    fn build_model(
        xml: &str,
        params: SceneParams,
        static_contact: Option<ContactSpring>,
    ) -> Result<Self, ProblemError> {
        let (mut robot, urdf) = load_urdf(xml, &params).map_err(|message| ProblemError::Asset {
            file: SAWYER_URDF.0.to_string(),
            message,
        })?;
        let link_names = robot
            .links
            .iter()
            .map(|l| urdf.robot.links[l.urdf_link_index].name.clone())
            .collect::<Vec<_>>();
        let joint_names = robot
            .joints
            .iter()
            .map(|j| urdf.robot.joints[j.urdf_joint_index].name.clone())
            .collect::<Vec<_>>();
        for name in ARM_JOINTS.iter().chain(&FINGER_JOINTS) {
            if !joint_names.iter().any(|j| j == name) {
                return Err(ProblemError::Asset {
                    file: SAWYER_URDF.0.to_string(),
                    message: format!("joint '{name}' missing"),
                });
            }
        }
        let frame = |name: &str| {
            urdf.frame(name).ok_or_else(|| ProblemError::Asset {
                file: SAWYER_URDF.0.to_string(),
                message: format!("link '{name}' missing"),
            })
        };
        for name in ["hand", "rightclaw", "leftclaw"] {
            frame(name)?;
        }
        for pad in ["rightpad", "leftpad"] {
            let f = frame(pad)?;
            for c in &mut robot.links[host_index(&link_names, f)].colliders[f.colliders.clone()] {
                c.collider.set_friction(params.friction.pad);
            }
        }
        let mut model = Self {
            params,
            robot,
            link_names,
            frames: urdf.frames,
            joint_names,
            home: HomeState {
                coords: Vec::new(),
                velocities: Vec::new(),
                mocap: [0.0; 3],
            },
            static_contact,
        };
        model.home = model.run_hand_reset()?;
        Ok(model)
    }

    /// The embedded URDF with `params` and `spring` for every contact with a fixed body.
    /// rapier's contact springs act on accelerations, so a light object squeezed against the
    /// table gives way more than a heavy one: the basketball sinks into it under the fingers at
    /// the scene's 60 Hz.
    pub fn with_static_contact(
        params: SceneParams,
        spring: ContactSpring,
    ) -> Result<Self, ProblemError> {
        Self::build_model(SAWYER_URDF.1, params, Some(spring))
    }

    /// The scene parameters.
    pub fn params(&self) -> &SceneParams {
        &self.params
    }

    /// The state every episode starts from.
    pub fn home(&self) -> &HomeState {
        &self.home
    }

    /// Meta-World's `_reset_hand` from the configured start pose: `reset_iterations` times,
    /// mocap at `hand_init`, gripper open, one env step.
    fn run_hand_reset(&self) -> Result<HomeState, ProblemError> {
        let mut scene = self.build_nominal();
        let start = self.params.arm.reset_qpos;
        scene.set_arm_qpos(&start);
        let hand = scene.hand_position();
        scene.set_mocap([hand.x, hand.y, hand.z]);
        for _ in 0..self.params.mocap.reset_iterations {
            scene.set_mocap(self.params.mocap.hand_init);
            scene.step(-1.0).map_err(|fault| ProblemError::Asset {
                file: SAWYER_SCENE.0.to_string(),
                message: format!("the hand reset faulted ({fault:?}): check [arm] reset_qpos"),
            })?;
        }
        let mb = scene.world.robot(scene.multibody);
        Ok(HomeState {
            coords: coords_of(mb),
            velocities: mb.generalized_velocity().iter().copied().collect(),
            mocap: self.params.mocap.hand_init,
        })
    }

    /// A scene at the home state with the puck at `puck` (at rest, upright).
    pub fn build(&self, puck: [f32; 3]) -> SawyerScene {
        let mut scene = self.at_home(self.build_nominal());
        scene.place_object(puck);
        scene
    }

    /// A scene at the home state with `fixture` at `anchor` in place of the puck (the ML10
    /// scenes; the fixture's joint at 0).
    pub fn build_fixture(&self, fixture: &FixtureSpec, anchor: [f32; 3]) -> SawyerScene {
        self.at_home(self.build_world(SceneObject::None, Some((fixture, anchor))))
    }

    /// A scene at the home state with the free `object` at `position` (at rest, upright) and,
    /// where the meta-task has one, a static `fixture` at its anchor.
    pub fn build_object(
        &self,
        object: &ObjectSpec,
        position: [f32; 3],
        fixture: Option<(&FixtureSpec, [f32; 3])>,
    ) -> SawyerScene {
        self.at_home(self.build_world(SceneObject::Free(object, position), fixture))
    }

    fn at_home(&self, mut scene: SawyerScene) -> SawyerScene {
        scene.set_coords(&self.home.coords, &self.home.velocities);
        scene.set_mocap(self.home.mocap);
        scene
    }

    /// A scene with every joint at zero (the URDF's nominal pose) and the mocap on the hand.
    pub fn build_nominal(&self) -> SawyerScene {
        self.build_world(SceneObject::Puck, None)
    }

    /// The arm, the scenery, the scene's free object and its fixture.
    fn build_world(
        &self,
        object: SceneObject,
        fixture: Option<(&FixtureSpec, [f32; 3])>,
    ) -> SawyerScene {
        let p = &self.params;
        let mut world = PhysicsWorld::new();
        world.gravity = vec3(p.physics.gravity);
        world.integration_parameters.dt = p.physics.timestep;
        world.integration_parameters.num_solver_iterations = p.physics.solver_iterations;
        world.integration_parameters.num_internal_pgs_iterations = p.physics.pgs_iterations;
        world
            .integration_parameters
            .num_internal_stabilization_iterations = p.physics.stabilization_iterations;
        let contact =
            SpringCoefficients::new(p.physics.contact_hz, p.physics.contact_damping_ratio);
        world.integration_parameters.contact_softness = contact;
        world.integration_parameters.static_contact_softness = self
            .static_contact
            .map_or(contact, |s| SpringCoefficients::new(s.hz, s.damping_ratio));
        // Recycled contacts keep their points (and gap) until a pair moves 5 cm: a closing
        // finger then pushes against a stale gap and the grasp has almost no normal force.
        world.integration_parameters.contact_recycling = false;
        // rapier solves friction only in the relax pass by default; a squeezed puck then slides
        // out of the pads while they are lifted.
        world.integration_parameters.friction_in_bias_pass = true;

        let handles = self.robot.clone().insert_using_multibody_joints(
            &mut world.bodies,
            &mut world.colliders,
            &mut world.multibody_joints,
            UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
        let bodies: Vec<(String, RigidBodyHandle)> = self
            .link_names
            .iter()
            .cloned()
            .zip(handles.links.iter().map(|l| l.body))
            .collect();
        let frames: Vec<(String, BodyFrame)> = self
            .frames
            .iter()
            .map(|f| {
                let body = bodies[host_index(&self.link_names, f)].1;
                let offset = f.offset;
                (f.name.clone(), BodyFrame { body, offset })
            })
            .collect();
        let frame = |name: &str| {
            frames
                .iter()
                .find(|(n, _)| n == name)
                .expect("link checked at load")
                .1
        };
        let (hand, claws, pads) = (
            frame("hand"),
            [frame("rightclaw").body, frame("leftclaw").body],
            [frame("rightpad"), frame("leftpad")],
        );
        let root = world
            .multibody_joints
            .rigid_body_link(hand.body)
            .expect("the hand is a multibody link")
            .multibody;
        let mb = world
            .multibody_joints
            .get_multibody_mut(root)
            .expect("multibody exists");
        mb.forward_kinematics(&world.bodies, true);
        mb.set_self_contacts_enabled(false);
        mb.damping_mut().fill(0.0);
        let dof_of = |world: &PhysicsWorld, name: &str| {
            let j = self
                .joint_names
                .iter()
                .position(|n| n == name)
                .expect("joint checked at load");
            let child = handles.joints[j].link2;
            let l = world
                .multibody_joints
                .rigid_body_link(child)
                .expect("joint child is a multibody link");
            let mb = world
                .multibody_joints
                .get_multibody(l.multibody)
                .expect("multibody");
            (l.id, mb.link(l.id).expect("link").assembly_id())
        };
        let arm: [(usize, usize); 7] = ARM_JOINTS.map(|n| dof_of(&world, n));
        let fingers: [(usize, usize); 2] = FINGER_JOINTS.map(|n| dof_of(&world, n));
        let mb = world
            .multibody_joints
            .get_multibody_mut(root)
            .expect("multibody exists");
        for &(_, dof) in &arm {
            mb.damping_mut()[dof] = p.arm.damping;
            mb.armature_mut()[dof] = p.arm.armature;
        }
        let limit = SpringCoefficients::new(p.gripper.limit_hz, p.gripper.limit_damping_ratio);
        for &(link, dof) in &fingers {
            mb.damping_mut()[dof] = p.gripper.damping;
            mb.armature_mut()[dof] = p.gripper.armature;
            // A multibody joint's softness acts on its limits (and dry friction, none here).
            mb.link_mut(link).expect("finger link").joint.data.softness = limit;
        }

        let robot_groups = groups(ROBOT, PUCK | STATIC | FIXTURE);
        for h in &handles.links {
            for c in &h.colliders {
                let co = &mut world.colliders[c.handle];
                co.set_collision_groups(robot_groups);
                co.set_friction_combine_rule(CoefficientCombineRule::Max);
            }
        }
        let static_groups = groups(STATIC, ROBOT | PUCK);
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());
        let boxes = std::iter::once(&p.table).chain(&p.wall);
        for b in boxes {
            let [hx, hy, hz] = b.half_extents;
            world.colliders.insert_with_parent(
                ColliderBuilder::cuboid(hx, hy, hz)
                    .translation(vec3(b.center))
                    .friction(p.friction.default)
                    .friction_combine_rule(CoefficientCombineRule::Max)
                    .collision_groups(static_groups),
                ground,
                &mut world.bodies,
            );
        }
        world.colliders.insert_with_parent(
            ColliderBuilder::cuboid(FLOOR_HALF_SIZE, FLOOR_HALF_SIZE, FLOOR_HALF_SIZE)
                .translation(Vector::new(0.0, 0.0, p.floor.height - FLOOR_HALF_SIZE))
                .friction(p.friction.default)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(static_groups),
            ground,
            &mut world.bodies,
        );

        let fixture = fixture.map(|(spec, anchor)| {
            spec.insert(
                &mut world,
                anchor,
                groups(FIXTURE, ROBOT | PUCK | FIXTURE),
                p.friction.default,
            )
        });
        let object = match object {
            SceneObject::Puck => Some(self.insert_puck(&mut world)),
            SceneObject::Free(spec, position) => Some(insert_object(&mut world, spec, position)),
            SceneObject::None => None,
        };

        let [w, x, y, z] = p.mocap.quat;
        let rotation = Rotation::from_xyzw(x, y, z, w).normalize();
        let hand_pose = *world.bodies[hand.body].position() * hand.offset;
        let sag = vec3(p.mocap.weld_offset);
        // The mocap starts where the weld already holds the hand, so a new scene is at rest.
        let mocap = world.bodies.insert(
            RigidBodyBuilder::kinematic_position_based()
                .pose(Pose::from_parts(hand_pose.translation - sag, rotation)),
        );
        let weld = FixedJointBuilder::new()
            .local_frame1(Pose::from_translation(rotation.inverse() * sag))
            .local_frame2(hand.offset)
            .softness(SpringCoefficients::new(
                p.mocap.weld_hz,
                p.mocap.weld_damping_ratio,
            ))
            .build();
        world.impulse_joints.insert(mocap, hand.body, weld, true);
        // The mass properties now rather than at the first step (the same values), so that
        // `SawyerScene::links` reports them on a fresh scene.
        for (_, rb) in world.bodies.iter_mut() {
            rb.recompute_mass_properties_from_colliders(&world.colliders);
            rb.wake_up(true);
        }
        SawyerScene {
            world,
            multibody: root,
            bodies,
            frames,
            arm,
            fingers,
            hand,
            claws,
            pads,
            mocap,
            object,
            fixture,
            mocap_position: hand_pose.translation,
            params: self.params.clone(),
        }
    }

    /// The puck of reach, push and pick-place at its rest position.
    fn insert_puck(&self, world: &mut PhysicsWorld) -> RigidBodyHandle {
        let p = &self.params;
        let pk = &p.puck;
        let mass = MassProperties::new(Vector::ZERO, pk.mass, vec3(pk.diag_inertia));
        let puck = insert_free_body(world, RigidBodyBuilder::dynamic(), pk.position, mass);
        world.colliders.insert_with_parent(
            puck_collider(pk)
                .density(0.0)
                .friction(p.friction.puck)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(groups(PUCK, ROBOT | STATIC)),
            puck,
            &mut world.bodies,
        );
        puck
    }
}

/// What free object a scene holds.
enum SceneObject<'a> {
    /// The reach / push / pick-place puck of `[puck]`, at its rest position.
    Puck,
    /// An ML10 object at a position.
    Free(&'a ObjectSpec, [f32; 3]),
    /// None (the fixture scenes).
    None,
}

/// A dynamic body at `position` that never sleeps, its mass given by `mass` alone (its
/// colliders carry none, as MuJoCo's explicit inertials).
fn insert_free_body(
    world: &mut PhysicsWorld,
    builder: RigidBodyBuilder,
    position: [f32; 3],
    mass: MassProperties,
) -> RigidBodyHandle {
    world.bodies.insert(
        builder
            .translation(vec3(position))
            .can_sleep(false)
            .additional_mass_properties(mass),
    )
}

/// A free object at `position`, upright and at rest; it collides with everything.
fn insert_object(
    world: &mut PhysicsWorld,
    spec: &ObjectSpec,
    position: [f32; 3],
) -> RigidBodyHandle {
    let builder = RigidBodyBuilder::dynamic();
    let builder = if spec.lock_rotations {
        builder.lock_rotations()
    } else {
        builder
    };
    let mass = MassProperties::new(vec3(spec.com), spec.mass, vec3(spec.diag_inertia));
    let body = insert_free_body(world, builder, position, mass);
    for c in &spec.colliders {
        world.colliders.insert_with_parent(
            c.builder()
                .density(0.0)
                .friction(spec.friction)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(groups(PUCK, ROBOT | STATIC | FIXTURE)),
            body,
            &mut world.bodies,
        );
    }
    body
}

/// Sides of the prism standing in for the puck's cylinder.
const PUCK_SIDES: usize = 16;

/// The puck as a prism with [`PUCK_SIDES`] sides around the z axis, its faces tangent to the
/// cylinder. Flat faces give the pads face-to-face contact manifolds; parry's curved cylinder
/// gives the pads a single contact line whose reported distance lags, and the grasp slips.
fn puck_collider(pk: &PuckParams) -> ColliderBuilder {
    let n = PUCK_SIDES as f32;
    let corner = pk.radius / (std::f32::consts::PI / n).cos();
    let points: Vec<Vector> = (0..PUCK_SIDES)
        .flat_map(|i| {
            let a = (i as f32 + 0.5) * std::f32::consts::TAU / n;
            [-pk.half_height, pk.half_height]
                .map(|z| Vector::new(corner * a.cos(), corner * a.sin(), z))
        })
        .collect();
    ColliderBuilder::convex_hull(&points).expect("a prism is a valid convex hull")
}

/// The coordinates of a joint's free axes, in axis order.
fn free_coords(joint: &MultibodyJoint) -> impl Iterator<Item = f32> + '_ {
    (0..SPATIAL_DIM)
        .filter(|&axis| {
            !joint
                .data
                .locked_axes
                .contains(JointAxesMask::from_bits_truncate(1 << axis))
        })
        .map(|axis| joint.coords()[axis])
}

/// The coordinate of a one-DoF link's joint (a hinge angle or a slide position).
fn free_coord(mb: &Multibody, link: usize) -> f32 {
    let joint = mb.link(link).expect("robot link").joint();
    free_coords(joint).next().expect("a one-DoF joint")
}

/// The multibody's generalised coordinates in DoF order.
fn coords_of(mb: &Multibody) -> Vec<f32> {
    let mut out = vec![0.0; mb.ndofs()];
    for l in mb.links() {
        for (k, c) in free_coords(l.joint()).enumerate() {
            out[l.assembly_id() + k] = c;
        }
    }
    out
}

/// Parses the URDF, folds its fixed links when `[physics] fold_fixed_links` asks, and builds the
/// rapier bodies, colliders and joints.
fn load_urdf(xml: &str, params: &SceneParams) -> Result<(UrdfRobot, FoldedRobot), String> {
    let robot = urdf_rs::read_from_string(xml).map_err(|e| e.to_string())?;
    check_joint_links(&robot)?;
    let folded = if params.physics.fold_fixed_links {
        fold_fixed_links(&robot)
    } else {
        FoldedRobot::unfolded(&robot)
    };
    let options = UrdfLoaderOptions {
        make_roots_fixed: true,
        squeeze_empty_fixed_links: false,
        collider_blueprint: ColliderBuilder::default()
            .density(0.0)
            .friction(params.friction.default),
        rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
        ..Default::default()
    };
    let built = UrdfRobot::from_robot(&folded.robot, options, Path::new("."));
    Ok((built, folded))
}

/// The position of `frame`'s host among the built links (`link_names`, the robot's body order).
fn host_index(link_names: &[String], frame: &LinkFrame) -> usize {
    link_names
        .iter()
        .position(|l| *l == frame.host)
        .expect("a frame's host is a built link")
}

/// A URDF link's frame on the body that carries it.
#[derive(Debug, Clone, Copy)]
struct BodyFrame {
    body: RigidBodyHandle,
    offset: Pose,
}

/// The URDF links from the arm's base to the hand, in chain order (the URDF lists them so).
const ARM_CHAIN: [&str; 10] = [
    "right_arm_base_link",
    "right_l0",
    "right_l1",
    "right_l2",
    "right_l3",
    "right_l4",
    "right_l5",
    "right_l6",
    "right_hand",
    "hand",
];

/// Half the thickness the arm is drawn with, m (the Sawyer's links are about 8 cm across).
const ARM_RADIUS: f32 = 0.04;

/// A built scene: one world with the arm, the mocap, the scenery and the puck.
pub struct SawyerScene {
    world: PhysicsWorld,
    multibody: MultibodyIndex,
    /// Each body's link name and handle, in URDF order.
    bodies: Vec<(String, RigidBodyHandle)>,
    /// Every URDF link's frame, in URDF order.
    frames: Vec<(String, BodyFrame)>,
    /// (link id, DoF) of each arm hinge.
    arm: [(usize, usize); 7],
    /// (link id, DoF) of the right and left finger.
    fingers: [(usize, usize); 2],
    hand: BodyFrame,
    claws: [RigidBodyHandle; 2],
    pads: [BodyFrame; 2],
    mocap: RigidBodyHandle,
    /// The free object: the puck (reach, push, pick-place) or an ML10 object.
    object: Option<RigidBodyHandle>,
    /// The articulated fixture (ML10 scenes without a puck).
    fixture: Option<BuiltFixture>,
    mocap_position: Vector,
    params: SceneParams,
}

impl SawyerScene {
    /// Sets all generalised coordinates and velocities, from the nominal pose.
    fn set_coords(&mut self, coords: &[f32], velocities: &[f32]) {
        let (bodies, mb) = self.world.bodies_and_robot(self.multibody);
        let current = coords_of(mb);
        let disp: Vec<f32> = coords.iter().zip(&current).map(|(a, b)| a - b).collect();
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut()
            .iter_mut()
            .zip(velocities)
            .for_each(|(v, &x)| *v = x);
        mb.forward_kinematics(bodies, false);
        mb.update_rigid_bodies(bodies, true);
    }

    /// The seven arm angles (rad).
    pub fn arm_qpos(&self) -> [f32; 7] {
        let mb = self.world.robot(self.multibody);
        self.arm.map(|(link, _)| free_coord(mb, link))
    }

    /// Places the arm at `q` (rad), at rest, keeping the fingers where they are.
    pub fn set_arm_qpos(&mut self, q: &[f32; 7]) {
        let mut c = coords_of(self.world.robot(self.multibody));
        for (&(_, dof), &x) in self.arm.iter().zip(q) {
            c[dof] = x;
        }
        let v = vec![0.0; c.len()];
        self.set_coords(&c, &v);
    }

    /// The finger slide positions (m): right, left.
    pub fn finger_qpos(&self) -> [f32; 2] {
        let mb = self.world.robot(self.multibody);
        self.fingers.map(|(link, _)| free_coord(mb, link))
    }

    /// The finger slide velocities (m/s): right, left.
    pub fn finger_qvel(&self) -> [f32; 2] {
        let mb = self.world.robot(self.multibody);
        self.fingers.map(|(link, _)| {
            mb.generalized_velocity()[mb.link(link).expect("robot link").assembly_id()]
        })
    }

    /// The world pose of a rigid body of the scene.
    fn pose(&self, h: RigidBodyHandle) -> Pose {
        *self.world.bodies[h].position()
    }

    /// The world pose of a URDF link's frame on the body that carries it.
    fn frame_pose(&self, f: BodyFrame) -> Pose {
        self.pose(f.body) * f.offset
    }

    /// Each arm body's link name and mass properties in its frame (mass, centre of mass,
    /// inertia), in URDF order: with `fold_fixed_links` a body carries its folded links' inertia
    /// too. What a cross-check compares with MuJoCo's import of the same file.
    pub fn bodies(&self) -> Vec<(String, MassProperties)> {
        self.bodies
            .iter()
            .map(|(name, h)| {
                let rb = &self.world.bodies[*h];
                (name.clone(), rb.mass_properties().local_mprops)
            })
            .collect()
    }

    /// Every URDF link's name and the world pose of its frame (MuJoCo's `xpos`/`xquat` for the
    /// link's body), in URDF order, folded or not.
    pub fn link_frames(&self) -> Vec<(String, Pose)> {
        self.frames
            .iter()
            .map(|(name, f)| (name.clone(), self.frame_pose(*f)))
            .collect()
    }

    /// The `hand` frame's position (Meta-World's `hand` xpos, `obs[0:3]`).
    pub fn hand_position(&self) -> Vector {
        self.frame_pose(self.hand).translation
    }

    /// `rightEndEffector` and `leftEndEffector`.
    pub fn finger_sites(&self) -> [Vector; 2] {
        let offset = vec3(self.params.gripper.site_offset);
        self.claws.map(|c| self.pose(c) * offset)
    }

    /// The tool centre point: the mean of the two finger sites.
    pub fn tcp_center(&self) -> Vector {
        let [r, l] = self.finger_sites();
        (r + l) * 0.5
    }

    /// The pad bodies' positions: right, left.
    pub fn pad_positions(&self) -> [Vector; 2] {
        self.pads.map(|p| self.frame_pose(p).translation)
    }

    /// `obs[3]`: clip(‖right site − left site‖ / 0.1, 0, 1).
    pub fn gripper_opening(&self) -> f32 {
        let [r, l] = self.finger_sites();
        (r.distance(l) / self.params.gripper.opening_scale).clamp(0.0, 1.0)
    }

    fn object_handle(&self) -> RigidBodyHandle {
        self.object.expect("a scene with a free object")
    }

    /// The arm and gripper, the free object, the fixture and the scenery (table, walls,
    /// floor), as their colliders are, and the arm from its base to the hand as a bone (its
    /// links have no collision geometry here).
    pub fn scene(&self) -> Scene {
        let arm = self
            .link_frames()
            .into_iter()
            .filter(|(name, _)| ARM_CHAIN.contains(&name.as_str()))
            .map(|(_, pose)| pose.translation.to_array())
            .collect();
        let fixture: Vec<RigidBodyHandle> =
            self.fixture.iter().flat_map(BuiltFixture::bodies).collect();
        Scene::of_world(&self.world, |body| match body {
            Some(h) if Some(h) == self.object => Part::Object,
            Some(h) if fixture.contains(&h) => Part::Fixture,
            Some(h) if !self.world.bodies[h].is_fixed() => Part::Robot,
            _ => Part::Scenery,
        })
        .with_bone(Bone {
            points: arm,
            radius: ARM_RADIUS,
        })
    }

    /// The fixture of an ML10 scene built by [`SawyerModel::build_fixture`].
    pub fn fixture(&self) -> &BuiltFixture {
        self.built_fixture().expect("a scene built with a fixture")
    }

    /// The fixture, if the scene has one (articulated or static).
    pub fn built_fixture(&self) -> Option<&BuiltFixture> {
        self.fixture.as_ref()
    }

    /// The fixture joint's coordinate.
    pub fn fixture_q(&self) -> f32 {
        self.fixture().q(&self.world)
    }

    /// The fixture joint's velocity.
    pub fn fixture_qdot(&self) -> f32 {
        self.fixture().qdot(&self.world)
    }

    /// A site of the fixture's link, in world coordinates.
    pub fn fixture_site(&self, name: &str) -> Vector {
        self.fixture().site(&self.world, name)
    }

    /// A site of the fixture's housing, in world coordinates.
    pub fn fixture_housing_site(&self, name: &str) -> Vector {
        self.fixture().housing_site(name)
    }

    /// A site of the free object, in world coordinates.
    pub fn object_site(&self, spec: &ObjectSpec, name: &str) -> Vector {
        let p = spec
            .sites
            .get(name)
            .unwrap_or_else(|| panic!("object has no site '{name}'"));
        self.object_pose() * vec3(*p)
    }

    /// A frame of the fixture's link, in world coordinates.
    pub fn fixture_frame(&self, name: &str) -> Pose {
        self.fixture().frame(&self.world, name)
    }

    /// The fixture link's world pose.
    pub fn fixture_link_pose(&self) -> Pose {
        self.fixture().link_pose(&self.world)
    }

    /// The fixture link's origin (MuJoCo's body `xpos`).
    pub fn fixture_link_position(&self) -> Vector {
        self.fixture().link_position(&self.world)
    }

    /// Puts the fixture joint at `q`, at rest.
    pub fn set_fixture_q(&mut self, q: f32) {
        let fixture = self.fixture.as_ref().expect("a scene built with a fixture");
        fixture.set_q(&mut self.world, q);
    }

    /// The free object's position and orientation.
    pub fn object_pose(&self) -> Pose {
        self.pose(self.object_handle())
    }

    /// The free object's linear velocity.
    pub fn object_velocity(&self) -> Vector {
        self.world.bodies[self.object_handle()].linvel()
    }

    /// The mocap target's position.
    pub fn mocap_position(&self) -> Vector {
        self.mocap_position
    }

    /// Moves the mocap to `p`, clipped to the mocap bounds. MuJoCo mocap bodies teleport: the
    /// kinematic body is placed with zero velocity, and the soft weld pulls the hand after it.
    pub fn set_mocap(&mut self, p: [f32; 3]) {
        let (lo, hi) = (self.params.mocap.low, self.params.mocap.high);
        let clipped = Vector::new(
            p[0].clamp(lo[0], hi[0]),
            p[1].clamp(lo[1], hi[1]),
            p[2].clamp(lo[2], hi[2]),
        );
        self.mocap_position = clipped;
        let rb = &mut self.world.bodies[self.mocap];
        let pose = Pose::from_parts(clipped, *rb.rotation());
        rb.set_position(pose, true);
    }

    /// Meta-World's `set_xyz_action`: mocap += clip(a, −1, 1) · action_scale, then clipped.
    pub fn move_mocap(&mut self, a: [f32; 3]) {
        let s = self.params.mocap.action_scale;
        let m = self.mocap_position;
        self.set_mocap([
            m.x + a[0].clamp(-1.0, 1.0) * s,
            m.y + a[1].clamp(-1.0, 1.0) * s,
            m.z + a[2].clamp(-1.0, 1.0) * s,
        ]);
    }

    /// Puts the free object at `p`, upright and at rest (`_set_obj_xyz`).
    pub fn place_object(&mut self, p: [f32; 3]) {
        let puck = self.object_handle();
        let rb = &mut self.world.bodies[puck];
        rb.set_position(Pose::from_translation(vec3(p)), true);
        rb.set_linvel(Vector::ZERO, true);
        rb.set_angvel(Vector::ZERO, true);
    }

    /// One environment step (frame_skip physics steps) with gripper command `grip`
    /// (+1 closes): the finger actuators track [grip, −grip] clipped to [−1, 1].
    pub fn step(&mut self, grip: f32) -> Result<(), Fault> {
        let g = grip.clamp(-1.0, 1.0);
        let kp = self.params.gripper.kp;
        let q = self.finger_qpos();
        // MuJoCo position actuators are explicit forces kp·(ctrl − q), evaluated once per
        // physics step; rapier's position motors are constraints that lose their force once a
        // contact blocks the finger, so the force is applied directly, as a pair on claw and
        // hand, the reaction at the hand frame's origin. rapier keeps applied forces until they
        // are reset.
        let hand = self.frame_pose(self.hand);
        let axis = hand.rotation * Vector::Y;
        let mut on_hand = Vector::ZERO;
        for ((&claw, target), q) in self.claws.iter().zip([g, -g]).zip(q) {
            let f = axis * (kp * (target - q));
            let body = &mut self.world.bodies[claw];
            body.reset_forces(false);
            body.add_force(f, true);
            on_hand -= f;
        }
        let body = &mut self.world.bodies[self.hand.body];
        body.reset_forces(false);
        body.add_force_at_point(on_hand, hand.translation, true);
        for _ in 0..self.params.physics.frame_skip {
            self.world.step();
        }
        if !self.world.quarantine().is_empty() {
            return Err(Fault::Quarantined);
        }
        let mb = self.world.robot(self.multibody);
        let object_finite = self.object.is_none_or(|h| {
            let rb = &self.world.bodies[h];
            rb.translation().is_finite() && rb.linvel().is_finite()
        });
        let fixture_finite = self
            .fixture
            .as_ref()
            .is_none_or(|f| f.is_finite(&self.world));
        let finite = is_finite(mb) && object_finite && fixture_finite;
        if finite {
            Ok(())
        } else {
            Err(Fault::NonFiniteState)
        }
    }
}
