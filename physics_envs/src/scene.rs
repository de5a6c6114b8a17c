//! What an environment looks like at one instant, for the headless rollout recorder
//! (`eval::record`): every collider as a world-frame triangle mesh marked with the part it
//! belongs to, goal markers, a caption, and the problem's cameras.
//!
//! The meshes come from the colliders the simulation steps, so a picture shows exactly what
//! collides; visual-only geometry (MuJoCo's meshes without contact, the Sawyer's URDF visuals)
//! is not drawn. Links without collision geometry (the Sawyer's arm) are drawn as bones
//! between their frames. Half-spaces (MuJoCo's ground plane) have no mesh: a camera draws the
//! ground.

use rapier3d::parry::shape::Shape;
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

/// What a mesh belongs to, which decides its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Part {
    /// The agent's body (a robot's links, the maze's ball).
    Robot,
    /// A free object the robot moves (the puck, ML10's objects).
    Object,
    /// An articulated fixture (ML10's drawer, window, door, …).
    Fixture,
    /// Fixed scenery: walls, table, floor.
    Scenery,
    /// A goal marker, not a collider.
    Goal,
}

/// One triangle mesh in world coordinates (m).
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// What it belongs to.
    pub part: Part,
    /// Vertex positions.
    pub vertices: Vec<[f32; 3]>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

/// A chain of robot links without collision geometry, drawn as a thick polyline.
#[derive(Debug, Clone, PartialEq)]
pub struct Bone {
    /// The link frames' origins along the chain, world frame (m).
    pub points: Vec<[f32; 3]>,
    /// Half the drawn thickness, m.
    pub radius: f32,
}

/// An environment's look at one instant.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Every mesh, in no particular order (a camera sorts by depth).
    pub meshes: Vec<Mesh>,
    /// Robot links without collision geometry.
    pub bones: Vec<Bone>,
    /// One line about the task and its state (the target velocity, the direction, …).
    pub caption: String,
}

/// Subdivisions of a ball or capsule around its axis, enough for a few hundred pixels.
const ROUND_SUBDIV: u32 = 12;

/// The boundary of `shape` at `pose` as a world-frame mesh; `None` for shapes without a finite
/// surface (half-spaces) or without a mesh in parry (height fields, voxels).
fn mesh_of(shape: &dyn Shape, pose: &Pose) -> Option<(Vec<Vector>, Vec<[u32; 3]>)> {
    let (vertices, triangles) = if let Some(s) = shape.as_ball() {
        s.to_trimesh(ROUND_SUBDIV, ROUND_SUBDIV / 2)
    } else if let Some(s) = shape.as_capsule() {
        s.to_trimesh(ROUND_SUBDIV, ROUND_SUBDIV / 2)
    } else if let Some(s) = shape.as_cuboid() {
        s.to_trimesh()
    } else if let Some(s) = shape.as_cylinder() {
        s.to_trimesh(ROUND_SUBDIV)
    } else if let Some(s) = shape.as_convex_polyhedron() {
        s.to_trimesh()
    } else if let Some(s) = shape.as_round_cuboid() {
        s.inner_shape.to_trimesh()
    } else if let Some(s) = shape.as_round_cylinder() {
        s.inner_shape.to_trimesh(ROUND_SUBDIV)
    } else if let Some(s) = shape.as_round_convex_polyhedron() {
        s.inner_shape.to_trimesh()
    } else if let Some(s) = shape.as_trimesh() {
        (s.vertices().to_vec(), s.indices().to_vec())
    } else {
        return None;
    };
    let world = vertices.iter().map(|&v| pose.transform_point(v)).collect();
    Some((world, triangles))
}

impl Scene {
    /// Every collider of `world` (compounds taken apart), each marked by `part_of` its body
    /// (`None` for a collider without one).
    ///
    /// Static scenery (a maze's walls, the Sawyer's table and walls) is meshed again on every
    /// call: a few boxes, cheap beside drawing the frame, so it is not cached.
    pub fn of_world(
        world: &PhysicsWorld,
        part_of: impl Fn(Option<RigidBodyHandle>) -> Part,
    ) -> Self {
        let mut scene = Self::default();
        for (_, collider) in world.colliders.iter() {
            let part = part_of(collider.parent());
            let pose = collider.position();
            match collider.shape().as_compound() {
                Some(compound) => {
                    for (local, shape) in compound.shapes() {
                        scene.push(part, shape.as_ref(), &(*pose * *local));
                    }
                }
                None => scene.push(part, collider.shape(), pose),
            }
        }
        scene
    }

    /// Adds `shape` at `pose` if it has a mesh.
    fn push(&mut self, part: Part, shape: &dyn Shape, pose: &Pose) {
        if let Some((vertices, triangles)) = mesh_of(shape, pose) {
            self.meshes.push(Mesh {
                part,
                vertices: vertices.iter().map(|v| v.to_array()).collect(),
                triangles,
            });
        }
    }

    /// Adds a ball of `radius` at `at` marking a goal (it does not collide).
    pub fn with_marker(mut self, at: [f32; 3], radius: f32) -> Self {
        self.push(
            Part::Goal,
            &Ball::new(radius),
            &Pose::from_translation(Vector::from_array(at)),
        );
        self
    }

    /// Adds a bone.
    pub fn with_bone(mut self, bone: Bone) -> Self {
        self.bones.push(bone);
        self
    }

    /// Sets the caption.
    pub fn with_caption(mut self, caption: impl Into<String>) -> Self {
        self.caption = caption.into();
        self
    }
}

/// The world plane a camera looks at, orthographically.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Plane {
    /// From −y towards +y: x to the right, z up (a side view of a robot running along x).
    Xz,
    /// From above: x to the right, y up (a top view).
    Xy,
    /// From +x towards −x: y to the right, z up (the Sawyer from its side, reaching right).
    Yz,
}

impl Plane {
    /// The world axes (0 = x, 1 = y, 2 = z) drawn to the right and up, the axis the camera
    /// looks along, and whether larger values along it are nearer the camera.
    pub fn axes(self) -> ([usize; 2], usize, bool) {
        match self {
            Self::Xz => ([0, 2], 1, false),
            Self::Xy => ([0, 1], 2, true),
            Self::Yz => ([1, 2], 0, true),
        }
    }
}

/// One camera of a problem (a `[[camera]]` table of its task file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// The plane it looks at.
    pub plane: Plane,
    /// Half the picture's width, m.
    pub half_width: f32,
    /// Half the picture's height, m (the pixels are square).
    pub half_height: f32,
    /// The world point at the picture's centre; with `follow`, only its z is kept.
    pub center: [f32; 3],
    /// Whether the picture's centre follows the robot's mean vertex in x and y, for robots
    /// that run away.
    #[serde(default)]
    pub follow: bool,
    /// Whether to draw the ground z = 0 (as a line with ticks in a side view, a grid from
    /// above).
    #[serde(default)]
    pub ground: bool,
    /// A cut-away: triangles lying wholly nearer the camera than this coordinate along the
    /// axis it looks along are not drawn (the Sawyer's retaining wall in front of the table).
    #[serde(default)]
    pub near_cut: Option<f32>,
}

/// A task file's `[[camera]]` tables, checked: at least one, each [`Camera::check`]ed, as an
/// asset error naming `file` and the table.
pub fn checked_cameras(
    file: &str,
    cameras: Vec<Camera>,
) -> Result<Vec<Camera>, crate::ProblemError> {
    let error = |message: String| crate::ProblemError::Asset {
        file: file.to_string(),
        message,
    };
    if cameras.is_empty() {
        return Err(error("no [[camera]] table: the recorder needs one".into()));
    }
    for (i, c) in cameras.iter().enumerate() {
        c.check()
            .map_err(|m| error(format!("[[camera]] number {}: {m}", i + 1)))?;
    }
    Ok(cameras)
}

impl Camera {
    /// A fixed camera on `plane` showing 2·`half_width` × 2·`half_height` m around `center`,
    /// with no ground line and no cut-away.
    pub fn fixed(plane: Plane, half_width: f32, half_height: f32, center: [f32; 3]) -> Self {
        Self {
            plane,
            half_width,
            half_height,
            center,
            follow: false,
            ground: false,
            near_cut: None,
        }
    }

    /// Checks that the picture has a positive finite size and a finite centre.
    pub fn check(&self) -> Result<(), String> {
        for (name, v) in [
            ("half_width", self.half_width),
            ("half_height", self.half_height),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v}: must be positive"));
            }
        }
        if self.center.iter().any(|c| !c.is_finite()) {
            return Err(format!("center = {:?}: must be finite", self.center));
        }
        if let Some(cut) = self.near_cut.filter(|c| !c.is_finite()) {
            return Err(format!("near_cut = {cut}: must be finite"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_collider_becomes_a_mesh_at_its_pose_and_half_spaces_none() {
        let mut world = PhysicsWorld::new();
        let body = world
            .bodies
            .insert(RigidBodyBuilder::dynamic().translation(Vector::new(1.0, 2.0, 3.0)));
        world.colliders.insert_with_parent(
            ColliderBuilder::cuboid(0.5, 0.5, 0.5),
            body,
            &mut world.bodies,
        );
        world.insert_collider(
            ColliderBuilder::new(SharedShape::halfspace(Vector::Z)),
            None,
        );
        world.insert_collider(ColliderBuilder::capsule_z(0.2, 0.1), None);
        let scene = Scene::of_world(&world, |b| {
            if b == Some(body) {
                Part::Robot
            } else {
                Part::Scenery
            }
        })
        .with_marker([0.0, 0.0, 1.0], 0.05);
        let parts: Vec<Part> = scene.meshes.iter().map(|m| m.part).collect();
        assert_eq!(parts, [Part::Robot, Part::Scenery, Part::Goal]);
        let cube = &scene.meshes[0];
        assert_eq!(cube.vertices.len(), 8);
        assert_eq!(cube.triangles.len(), 12);
        for v in &cube.vertices {
            for (x, c) in v.iter().zip([1.0, 2.0, 3.0]) {
                assert!(((x - c).abs() - 0.5).abs() < 1e-6, "{v:?}");
            }
        }
        let marker = &scene.meshes[2];
        for v in &marker.vertices {
            let r = (v[0].powi(2) + v[1].powi(2) + (v[2] - 1.0).powi(2)).sqrt();
            assert!((r - 0.05).abs() < 1e-5, "{v:?}");
        }
        let n = marker.vertices.len() as u32;
        assert!(marker.triangles.iter().flatten().all(|&i| i < n));
    }

    #[test]
    fn a_camera_needs_a_positive_width_and_a_finite_centre() {
        let camera = Camera::fixed(Plane::Xy, 1.0, 0.5, [0.0; 3]);
        assert!(camera.check().is_ok());
        let err = Camera {
            half_width: 0.0,
            ..camera
        }
        .check()
        .unwrap_err();
        assert!(err.contains("half_width = 0"), "{err}");
        let err = Camera {
            half_height: f32::INFINITY,
            ..camera
        }
        .check()
        .unwrap_err();
        assert!(err.contains("half_height = inf"), "{err}");
        let err = Camera {
            center: [0.0, f32::NAN, 0.0],
            ..camera
        }
        .check()
        .unwrap_err();
        assert!(err.contains("center"), "{err}");
    }
}
