//! Meta-World's articulated fixtures (drawer, window, …) on rapier: static housing colliders on a
//! fixed body at the task's anchor and one moving link on a slide or hinge joint.
//!
//! | | |
//! |---|---|
//! | housing | every `[[fixture.X.part]]` collider on one fixed body at the anchor pose |
//! | link | a dynamic body with the MuJoCo-compiled mass, COM and principal inertia; an impulse joint to the housing body at the link's origin |
//! | joint | `slide` (prismatic) or `hinge` (revolute) along `axis`; damping and the button's spring as a force-based motor, `force = stiffness·(springref − q) − damping·q̇` |
//! | limits | `effective_range` where MuJoCo's soft limit yields under the scripted experts, else `range` |
//! | contacts | the link collides with its own housing (MuJoCo's parent filter never filters a world-welded parent), the gripper and free objects |
//!
//! Source: the collision geoms of Meta-World v2.0.0's `objects/assets/*.xml` (the meshes are
//! visual only); values in `assets/ml10/fixtures.toml`.
//!
//! Deliberate deviation: MuJoCo's joint armature (0.001 on every fixture joint) is left out; it
//! adds 1 g (slide) or 0.001 kg·m² (hinge) to a link of 0.38–2.2 kg.

use std::collections::BTreeMap;

use rapier3d::prelude::*;
use serde::Deserialize;

use crate::ProblemError;
use crate::assets::{ML10_FIXTURES, parse_toml};

/// One collider in its body's frame.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum ColliderSpec {
    /// A box, axis-aligned unless `quat` turns it.
    Box {
        /// Centre.
        center: [f32; 3],
        /// Half extents.
        half_extents: [f32; 3],
        /// Orientation (w, x, y, z) in the body frame.
        quat: Option<[f32; 4]>,
    },
    /// A round cylinder along `axis`.
    Cylinder {
        /// Centre.
        center: [f32; 3],
        /// Direction of the long axis (sign irrelevant).
        axis: [f32; 3],
        /// Radius.
        radius: f32,
        /// Half length.
        half_length: f32,
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: [f32; 3],
        /// Radius.
        radius: f32,
    },
    /// A capsule along `axis`.
    Capsule {
        /// Centre.
        center: [f32; 3],
        /// Direction of the long axis (sign irrelevant).
        axis: [f32; 3],
        /// Radius.
        radius: f32,
        /// Half length of the segment.
        half_length: f32,
    },
}

impl ColliderSpec {
    /// The rapier collider builder, placed in its body's frame.
    pub fn builder(&self) -> ColliderBuilder {
        let along = |axis: [f32; 3]| Rotation::from_rotation_arc(Vector::Y, vec3(axis).normalize());
        match *self {
            ColliderSpec::Box {
                center,
                half_extents: [x, y, z],
                quat: q,
            } => ColliderBuilder::cuboid(x, y, z).position(Pose::from_parts(
                vec3(center),
                q.map_or(Rotation::IDENTITY, quat),
            )),
            ColliderSpec::Cylinder {
                center,
                axis,
                radius,
                half_length,
            } => ColliderBuilder::cylinder(half_length, radius)
                .position(Pose::from_parts(vec3(center), along(axis))),
            ColliderSpec::Capsule {
                center,
                axis,
                radius,
                half_length,
            } => ColliderBuilder::capsule_y(half_length, radius)
                .position(Pose::from_parts(vec3(center), along(axis))),
            ColliderSpec::Sphere { center, radius } => {
                ColliderBuilder::ball(radius).translation(vec3(center))
            }
        }
    }
}

/// A static part of the housing.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    /// The XML body's name.
    pub name: String,
    /// Its origin in the anchor frame.
    pub pos: [f32; 3],
    /// Its collision geoms in its frame.
    pub colliders: Vec<ColliderSpec>,
}

/// The kind of a fixture joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// A prismatic joint (MuJoCo `slide`), q in metres.
    Slide,
    /// A revolute joint (MuJoCo `hinge`), q in radians.
    Hinge,
}

/// The moving link's joint.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// The XML joint's name.
    pub name: String,
    /// Slide or hinge.
    pub kind: JointKind,
    /// Axis in the anchor frame.
    pub axis: [f32; 3],
    /// MuJoCo's range.
    pub range: [f32; 2],
    /// The range rapier enforces where MuJoCo's soft limit yields (see the file's comments).
    pub effective_range: Option<[f32; 2]>,
    /// Joint damping (N·s/m or N·m·s/rad).
    pub damping: f32,
    /// MuJoCo's armature (not simulated, see the module docs).
    pub armature: f32,
    /// Spring stiffness.
    #[serde(default)]
    pub stiffness: f32,
    /// The spring's rest coordinate.
    #[serde(default)]
    pub springref: f32,
}

impl JointSpec {
    /// The limits rapier enforces.
    pub fn limits(&self) -> [f32; 2] {
        self.effective_range.unwrap_or(self.range)
    }
}

/// The moving link.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// The XML body's name.
    pub name: String,
    /// Its origin (where the joint sits) in the anchor frame at q = 0.
    pub pos: [f32; 3],
    /// The joint.
    pub joint: JointSpec,
    /// Mass, kg.
    pub mass: f32,
    /// Centre of mass in the link frame.
    pub com: [f32; 3],
    /// Principal moments of inertia.
    pub principal_inertia: [f32; 3],
    /// Orientation (w, x, y, z) of the principal axes in the link frame.
    pub inertia_quat: [f32; 4],
    /// Collision geoms in the link frame.
    pub colliders: Vec<ColliderSpec>,
    /// Named points in the link frame.
    #[serde(default)]
    pub sites: BTreeMap<String, [f32; 3]>,
    /// Named oriented frames in the link frame (mesh geoms an observation reads).
    #[serde(default)]
    pub frames: BTreeMap<String, FrameSpec>,
}

/// A frame fixed to a link.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    /// Origin in the link frame.
    pub pos: [f32; 3],
    /// Orientation (w, x, y, z) in the link frame.
    pub quat: [f32; 4],
}

/// One fixture: housing parts and, for the articulated ones, a moving link.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixtureSpec {
    /// The anchor body's fixed orientation (w, x, y, z); the task sets only its position.
    pub anchor_quat: Option<[f32; 4]>,
    /// The static parts.
    pub part: Vec<PartSpec>,
    /// The moving link (none for a static fixture such as the basketball hoop).
    pub link: Option<LinkSpec>,
    /// Named points of the housing, in the anchor frame.
    #[serde(default)]
    pub sites: BTreeMap<String, [f32; 3]>,
}

/// A free object (MuJoCo `freejoint` body) of an ML10 scene: the sweep block, the basketball.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Mass, kg.
    pub mass: f32,
    /// Principal inertia about the centre of mass.
    pub diag_inertia: [f32; 3],
    /// Centre of mass in the body frame.
    pub com: [f32; 3],
    /// Coulomb friction.
    pub friction: f32,
    /// Collision geoms in the body frame.
    pub colliders: Vec<ColliderSpec>,
    /// Freeze the rotation (MuJoCo bodies with a principal inertia of 1e5).
    #[serde(default)]
    pub lock_rotations: bool,
    /// Named points in the body frame.
    #[serde(default)]
    pub sites: BTreeMap<String, [f32; 3]>,
}

/// The file: fixtures and free objects by name.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneParts {
    /// Fixtures by name.
    pub fixture: BTreeMap<String, FixtureSpec>,
    /// Free objects by name.
    pub object: BTreeMap<String, ObjectSpec>,
}

/// Every fixture and free object of `assets/ml10/fixtures.toml`, by name.
pub fn load_fixtures() -> Result<SceneParts, ProblemError> {
    let file: SceneParts = parse_toml(ML10_FIXTURES)?;
    for (name, f) in &file.fixture {
        let Some(link) = &f.link else { continue };
        let j = &link.joint;
        let [lo, hi] = j.limits();
        let bad = |message: String| ProblemError::Asset {
            file: ML10_FIXTURES.0.to_string(),
            message: format!("fixture.{name}.link.joint: {message}"),
        };
        if !(lo <= 0.0 && 0.0 <= hi) || lo >= hi {
            return Err(bad(format!("limits [{lo}, {hi}] must contain 0")));
        }
        if vec3(j.axis).length() < 1e-6 {
            return Err(bad("axis is zero".into()));
        }
    }
    Ok(file)
}

fn vec3(v: [f32; 3]) -> Vector {
    Vector::new(v[0], v[1], v[2])
}

fn quat(q: [f32; 4]) -> Rotation {
    let [w, x, y, z] = q;
    Rotation::from_xyzw(x, y, z, w).normalize()
}

/// A fixture inserted into a world.
#[derive(Debug, Clone)]
pub struct BuiltFixture {
    spec: FixtureSpec,
    housing: RigidBodyHandle,
    /// The moving link's body and description.
    link: Option<(RigidBodyHandle, LinkSpec)>,
    /// The housing's world pose (the anchor).
    anchor: Pose,
}

impl FixtureSpec {
    /// Inserts the housing and the link at `anchor` (q = 0), the colliders in `groups`, with
    /// `friction` (combined by the larger coefficient, as MuJoCo does).
    pub fn insert(
        &self,
        world: &mut PhysicsWorld,
        anchor: [f32; 3],
        groups: InteractionGroups,
        friction: f32,
    ) -> BuiltFixture {
        let rotation = self.anchor_quat.map_or(Rotation::IDENTITY, quat);
        let anchor = Pose::from_parts(vec3(anchor), rotation);
        let housing = world.bodies.insert(RigidBodyBuilder::fixed().pose(anchor));
        let collider = |c: &ColliderSpec| {
            c.builder()
                .density(0.0)
                .friction(friction)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(groups)
        };
        for part in &self.part {
            for c in &part.colliders {
                let b = collider(c);
                let local = Pose::from_translation(vec3(part.pos)) * b.position;
                world
                    .colliders
                    .insert_with_parent(b.position(local), housing, &mut world.bodies);
            }
        }
        let link = self.link.as_ref().map(|l| {
            let body = Self::insert_link(world, l, anchor, &collider, housing);
            (body, l.clone())
        });
        BuiltFixture {
            spec: self.clone(),
            housing,
            link,
            anchor,
        }
    }

    /// The moving link `l` on its joint to `housing`.
    fn insert_link(
        world: &mut PhysicsWorld,
        l: &LinkSpec,
        anchor: Pose,
        collider: &dyn Fn(&ColliderSpec) -> ColliderBuilder,
        housing: RigidBodyHandle,
    ) -> RigidBodyHandle {
        let link = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(anchor * Pose::from_translation(vec3(l.pos)))
                .can_sleep(false)
                .additional_mass_properties(MassProperties::with_principal_inertia_frame(
                    vec3(l.com),
                    l.mass,
                    vec3(l.principal_inertia),
                    quat(l.inertia_quat),
                )),
        );
        for c in &l.colliders {
            world
                .colliders
                .insert_with_parent(collider(c), link, &mut world.bodies);
        }
        let j = &l.joint;
        let axis = vec3(j.axis).normalize();
        // What rapier's prismatic and revolute builders set up, on their one free axis.
        let (locked, free) = match j.kind {
            JointKind::Slide => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX),
            JointKind::Hinge => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX),
        };
        let joint = GenericJointBuilder::new(locked)
            .local_axis1(axis)
            .local_axis2(axis)
            .local_anchor1(vec3(l.pos))
            .local_anchor2(Vector::ZERO)
            .limits(free, j.limits())
            .motor_model(free, MotorModel::ForceBased)
            .motor_position(free, j.springref, j.stiffness, j.damping)
            .contacts_enabled(true)
            .build();
        world.impulse_joints.insert(housing, link, joint, true);
        link
    }
}

impl BuiltFixture {
    /// The fixture's description.
    pub fn spec(&self) -> &FixtureSpec {
        &self.spec
    }

    /// The anchor's world pose.
    pub fn anchor(&self) -> Pose {
        self.anchor
    }

    /// The housing body (fixed).
    pub fn housing(&self) -> RigidBodyHandle {
        self.housing
    }

    /// The link body.
    pub fn link(&self) -> RigidBodyHandle {
        self.moving().0
    }

    /// The housing and, if it has one, the link: every body of the fixture.
    pub fn bodies(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        std::iter::once(self.housing).chain(self.link.as_ref().map(|l| l.0))
    }

    fn moving(&self) -> &(RigidBodyHandle, LinkSpec) {
        self.link
            .as_ref()
            .expect("an articulated fixture (one with a link)")
    }

    /// The joint axis in the world frame.
    pub fn world_axis(&self) -> Vector {
        self.anchor.rotation * vec3(self.moving().1.joint.axis).normalize()
    }

    /// The link's world pose at joint coordinate `q` (the joint's kinematics alone).
    pub fn pose_at(&self, q: f32) -> Pose {
        let origin = self.anchor * Pose::from_translation(vec3(self.moving().1.pos));
        match self.moving().1.joint.kind {
            JointKind::Slide => {
                Pose::from_parts(origin.translation + self.world_axis() * q, origin.rotation)
            }
            JointKind::Hinge => Pose::from_parts(
                origin.translation,
                Rotation::from_axis_angle(self.world_axis(), q) * origin.rotation,
            ),
        }
    }

    /// The joint coordinate (slide: metres along the axis; hinge: radians about it).
    pub fn q(&self, world: &PhysicsWorld) -> f32 {
        let pose = *world.bodies[self.link()].position();
        let zero = self.pose_at(0.0);
        let axis = self.world_axis();
        match self.moving().1.joint.kind {
            JointKind::Slide => axis.dot(pose.translation - zero.translation),
            JointKind::Hinge => {
                let r = pose.rotation * zero.rotation.inverse();
                2.0 * Vector::new(r.x, r.y, r.z).dot(axis).atan2(r.w)
            }
        }
    }

    /// The joint velocity.
    pub fn qdot(&self, world: &PhysicsWorld) -> f32 {
        let rb = &world.bodies[self.link()];
        match self.moving().1.joint.kind {
            JointKind::Slide => self.world_axis().dot(rb.linvel()),
            JointKind::Hinge => self.world_axis().dot(rb.angvel()),
        }
    }

    /// Puts the link at coordinate `q`, at rest (MuJoCo's qpos write at reset).
    pub fn set_q(&self, world: &mut PhysicsWorld, q: f32) {
        let pose = self.pose_at(q);
        let rb = &mut world.bodies[self.link()];
        rb.set_position(pose, true);
        rb.set_linvel(Vector::ZERO, true);
        rb.set_angvel(Vector::ZERO, true);
    }

    /// A site of the housing, in world coordinates.
    pub fn housing_site(&self, name: &str) -> Vector {
        let p = self
            .spec
            .sites
            .get(name)
            .unwrap_or_else(|| panic!("fixture housing has no site '{name}'"));
        self.anchor * vec3(*p)
    }

    /// A site of the link, in world coordinates.
    pub fn site(&self, world: &PhysicsWorld, name: &str) -> Vector {
        let p = self
            .moving()
            .1
            .sites
            .get(name)
            .unwrap_or_else(|| panic!("fixture link has no site '{name}'"));
        *world.bodies[self.link()].position() * vec3(*p)
    }

    /// A frame of the link, in world coordinates.
    pub fn frame(&self, world: &PhysicsWorld, name: &str) -> Pose {
        let f = self
            .moving()
            .1
            .frames
            .get(name)
            .unwrap_or_else(|| panic!("fixture link has no frame '{name}'"));
        *world.bodies[self.link()].position() * Pose::from_parts(vec3(f.pos), quat(f.quat))
    }

    /// The link's world pose (MuJoCo's body `xpos`, `xquat`).
    pub fn link_pose(&self, world: &PhysicsWorld) -> Pose {
        *world.bodies[self.link()].position()
    }

    /// The link origin in world coordinates (MuJoCo's body `xpos`).
    pub fn link_position(&self, world: &PhysicsWorld) -> Vector {
        world.bodies[self.link()].translation()
    }

    /// Whether the link's state is finite (a static fixture always is).
    pub fn is_finite(&self, world: &PhysicsWorld) -> bool {
        self.link.as_ref().is_none_or(|(h, _)| {
            let rb = &world.bodies[*h];
            rb.translation().is_finite() && rb.linvel().is_finite() && rb.angvel().is_finite()
        })
    }
}
