//! Borrowing the one robot multibody of a rapier world, and checking it for blow-ups: shared by
//! the MJCF robots and the Sawyer.

use rapier3d::prelude::*;

/// A world that holds a robot as one multibody.
pub trait RobotWorld {
    /// The robot.
    fn robot(&self, index: MultibodyIndex) -> &Multibody;
    /// The bodies and the robot, borrowed together (forward kinematics needs both).
    fn bodies_and_robot(&mut self, index: MultibodyIndex) -> (&mut RigidBodySet, &mut Multibody);
}

impl RobotWorld for PhysicsWorld {
    fn robot(&self, index: MultibodyIndex) -> &Multibody {
        self.multibody_joints
            .get_multibody(index)
            .expect("the robot's multibody exists")
    }

    fn bodies_and_robot(&mut self, index: MultibodyIndex) -> (&mut RigidBodySet, &mut Multibody) {
        let mb = self
            .multibody_joints
            .get_multibody_mut(index)
            .expect("the robot's multibody exists");
        (&mut self.bodies, mb)
    }
}

/// Whether every generalised coordinate and velocity of `mb` is finite.
pub fn is_finite(mb: &Multibody) -> bool {
    mb.generalized_velocity().iter().all(|x| x.is_finite())
        && mb
            .links()
            .all(|l| l.joint().coords().iter().all(|x| x.is_finite()))
}
