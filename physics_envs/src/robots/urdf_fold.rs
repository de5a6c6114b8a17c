//! Folding the links that hang on fixed joints into their parents, before rapier3d-urdf builds
//! the multibody.
//!
//! rapier's multibody spends most of a step assembling the joint-space mass matrix, one 6 × n
//! quadratic form per link, and a link on a fixed joint costs as much there as a moving one. A
//! fixed link moves rigidly with its parent, so moving its collision shapes and inertia into the
//! parent leaves the dynamics unchanged and drops the work: the Sawyer goes from 15 links to 10.
//! MuJoCo's URDF import does the same by default (`compiler fusestatic`). Every link of the
//! original keeps a [`LinkFrame`] — the link whose body now carries it, its pose there and its
//! collision shapes' indices — so its frame (the hand, a pad) can still be read and addressed.

use std::ops::Range;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion};
use rapier3d::prelude::{MassProperties, Pose, Rotation, Vector};
use rapier3d_urdf::urdf_rs::{self, JointType, Robot};

/// Where a URDF link's frame lives after folding.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkFrame {
    /// The link name.
    pub name: String,
    /// The remaining link whose body carries this frame (the link itself when it was kept).
    pub host: String,
    /// The frame's pose in the host's frame.
    pub offset: Pose,
    /// This link's collision shapes, as indices into the host's collision list.
    pub colliders: Range<usize>,
}

/// A URDF with its fixed links folded into their parents.
#[derive(Debug, Clone)]
pub struct FoldedRobot {
    /// The robot with no fixed joints left.
    pub robot: Robot,
    /// Every link of the original robot, in the original order.
    pub frames: Vec<LinkFrame>,
}

impl FoldedRobot {
    /// `robot` as it is: every link its own host.
    pub fn unfolded(robot: &Robot) -> Self {
        let frames = robot
            .links
            .iter()
            .map(|l| LinkFrame {
                name: l.name.clone(),
                host: l.name.clone(),
                offset: Pose::IDENTITY,
                colliders: 0..l.collision.len(),
            })
            .collect();
        Self {
            robot: robot.clone(),
            frames,
        }
    }

    /// The frame of the original link `name`.
    pub fn frame(&self, name: &str) -> Option<&LinkFrame> {
        self.frames.iter().find(|f| f.name == name)
    }
}

/// Checks what [`fold_fixed_links`] and the URDF loader rely on and `urdf_rs` does not check:
/// every joint names links that exist, and no link is the child of two joints.
pub fn check_joint_links(robot: &Robot) -> Result<(), String> {
    let exists = |name: &str| robot.links.iter().any(|l| l.name == name);
    for j in &robot.joints {
        for link in [&j.parent.link, &j.child.link] {
            if !exists(link) {
                return Err(format!(
                    "joint '{}' names link '{link}', which does not exist",
                    j.name
                ));
            }
        }
        if robot
            .joints
            .iter()
            .filter(|o| o.child.link == j.child.link)
            .count()
            > 1
        {
            return Err(format!(
                "link '{}' is the child of more than one joint",
                j.child.link
            ));
        }
    }
    Ok(())
}

/// Folds every fixed joint of `robot` (checked by [`check_joint_links`]): the child link's
/// collision shapes and visuals move into
/// the parent at the joint's pose, its inertia is added to the parent's, and its child joints
/// re-attach to the parent. Parents fold before children, so a chain of fixed links ends in the
/// first moving (or root) link above it.
pub fn fold_fixed_links(robot: &Robot) -> FoldedRobot {
    let FoldedRobot {
        robot: mut out,
        mut frames,
    } = FoldedRobot::unfolded(robot);
    let is_fixed_child = |joints: &[urdf_rs::Joint], link: &str| {
        joints
            .iter()
            .any(|j| j.joint_type == JointType::Fixed && j.child.link == link)
    };
    while let Some(j) = out.joints.iter().position(|j| {
        j.joint_type == JointType::Fixed && !is_fixed_child(&out.joints, &j.parent.link)
    }) {
        let joint = out.joints.remove(j);
        let (parent, child) = (joint.parent.link, joint.child.link);
        let to_parent = isometry(&joint.origin);
        let into_parent = |o: &urdf_rs::Pose| urdf_pose(&(to_parent * isometry(o)));
        let c = out.links.remove(
            out.links
                .iter()
                .position(|l| l.name == child)
                .expect("check_joint_links: joints name existing links"),
        );
        let host = out
            .links
            .iter_mut()
            .find(|l| l.name == parent)
            .expect("check_joint_links: joints name existing links");
        let start = host.collision.len();
        host.collision.extend(c.collision.into_iter().map(|mut s| {
            s.origin = into_parent(&s.origin);
            s
        }));
        host.visual.extend(c.visual.into_iter().map(|mut s| {
            s.origin = into_parent(&s.origin);
            s
        }));
        let moved = mass_properties(&c.inertial).transform_by(&pose(&to_parent));
        host.inertial = urdf_inertial(&(mass_properties(&host.inertial) + moved));
        for other in out.joints.iter_mut().filter(|o| o.parent.link == child) {
            other.parent.link = parent.clone();
            other.origin = into_parent(&other.origin);
        }
        let offset = pose(&to_parent);
        for f in frames.iter_mut().filter(|f| f.host == child) {
            f.host = parent.clone();
            f.offset = offset * f.offset;
            f.colliders = f.colliders.start + start..f.colliders.end + start;
        }
    }
    FoldedRobot { robot: out, frames }
}

/// A URDF inertial as rapier mass properties: the centre of mass at the inertial origin and the
/// tensor turned by its rpy into the link frame.
pub fn mass_properties(inertial: &urdf_rs::Inertial) -> MassProperties {
    let frame = isometry(&inertial.origin);
    let i = &inertial.inertia;
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let r = frame.rotation.to_rotation_matrix();
    let link = r.matrix() * tensor * r.matrix().transpose();
    let t = frame.translation.vector;
    MassProperties::with_inertia_matrix(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        inertial.mass.value as f32,
        rapier3d::math::Matrix::from_cols_array(&std::array::from_fn(|k| {
            link[(k % 3, k / 3)] as f32
        })),
    )
}

/// Mass properties as a URDF inertial in the link frame (rpy 0, the full tensor): the form
/// rapier3d-urdf reads exactly, since it takes only the inertial origin's translation.
fn urdf_inertial(m: &MassProperties) -> urdf_rs::Inertial {
    let t = m.reconstruct_inertia_matrix();
    let at = |r: usize, c: usize| f64::from(t.col(c)[r]);
    urdf_rs::Inertial {
        origin: urdf_rs::Pose {
            xyz: urdf_rs::Vec3(m.local_com.to_array().map(f64::from)),
            rpy: urdf_rs::Vec3([0.0; 3]),
        },
        mass: urdf_rs::Mass {
            value: f64::from(m.mass()),
        },
        inertia: urdf_rs::Inertia {
            ixx: at(0, 0),
            ixy: at(0, 1),
            ixz: at(0, 2),
            iyy: at(1, 1),
            iyz: at(1, 2),
            izz: at(2, 2),
        },
    }
}

/// A URDF pose (xyz, then fixed-axis roll-pitch-yaw) as an isometry, in f64 so that folded
/// chains do not accumulate rounding.
fn isometry(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [r, pitch, y] = *p.rpy;
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(r, pitch, y),
    )
}

fn urdf_pose(iso: &Isometry3<f64>) -> urdf_rs::Pose {
    let (r, p, y) = iso.rotation.euler_angles();
    let t = iso.translation.vector;
    urdf_rs::Pose {
        xyz: urdf_rs::Vec3([t.x, t.y, t.z]),
        rpy: urdf_rs::Vec3([r, p, y]),
    }
}

fn pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &str = r#"<robot name="t">
      <link name="a"><inertial><origin xyz="0 0 0.1"/><mass value="2"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial></link>
      <joint name="ab" type="fixed"><parent link="a"/><child link="b"/>
        <origin xyz="0.5 0 0" rpy="0 0 1.5707963268"/></joint>
      <link name="b"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
        <collision><geometry><box size="1 1 1"/></geometry></collision></link>
      <joint name="bc" type="fixed"><parent link="b"/><child link="c"/>
        <origin xyz="0 0.2 0"/></joint>
      <link name="c"><collision><origin xyz="0 0 0.3"/><geometry><sphere radius="0.1"/></geometry></collision></link>
      <joint name="cd" type="revolute"><parent link="c"/><child link="d"/>
        <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="d"/>
    </robot>"#;

    #[test]
    fn a_fixed_chain_folds_into_its_first_kept_link() {
        let robot = urdf_rs::read_from_string(URDF).unwrap();
        let folded = fold_fixed_links(&robot);
        let names: Vec<&str> = folded.robot.links.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, ["a", "d"]);
        assert_eq!(folded.robot.joints.len(), 1);
        let a = &folded.robot.links[0];
        assert_eq!(a.collision.len(), 2);
        // c sits 0.2 along b's y, which is a's -x, from b at (0.5, 0, 0).
        let c = folded.frame("c").unwrap();
        assert_eq!((c.host.as_str(), c.colliders.clone()), ("a", 1..2));
        assert!(c.offset.translation.distance(Vector::new(0.3, 0.0, 0.0)) < 1e-6);
        let sphere = &a.collision[1].origin.xyz;
        assert!((sphere[0] - 0.3).abs() < 1e-9 && (sphere[2] - 0.3).abs() < 1e-9);
        let cd = &folded.robot.joints[0];
        assert_eq!(cd.parent.link, "a");
        assert!((cd.origin.xyz[0] - 0.3).abs() < 1e-9 && (cd.origin.xyz[2] - 0.4).abs() < 1e-9);
        // Masses add; the centre of mass is the mass-weighted mean; b's x inertia axis lies
        // along a's y after the quarter turn.
        let m = mass_properties(&a.inertial);
        assert!((m.mass() - 3.0).abs() < 1e-6);
        let com = Vector::new(0.5 / 3.0, 0.1 / 3.0, 0.2 / 3.0);
        assert!(m.local_com.distance(com) < 1e-6);
        let i = m.reconstruct_inertia_matrix();
        let (ca, cb) = (
            Vector::new(0.0, 0.0, 0.1) - com,
            Vector::new(0.5, 0.1, 0.0) - com,
        );
        let shift = |d: Vector, k: usize, mass: f32| mass * (d.length_squared() - d[k] * d[k]);
        let iyy = 0.2 + 0.01 + shift(ca, 1, 2.0) + shift(cb, 1, 1.0);
        assert!((i.col(1)[1] - iyy).abs() < 1e-5, "{} vs {iyy}", i.col(1)[1]);
    }
}
