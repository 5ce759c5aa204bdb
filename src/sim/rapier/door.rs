//! A scenario door in the rapier world: the bodies and impulse joints of the door that
//! `sim::world::door` lays out (its module documentation has the frames and the latch rule).
//!
//! - Hinge: an impulse revolute joint frame → leaf. Viscous damping is its velocity motor
//!   (`target 0`, force-based, damping = `hinge_damping_n_m_s_per_rad`), integrated implicitly
//!   by the solver. Limits `[0, max_opening_rad]`, the upper one 0 while latched.
//! - Coulomb friction: a second impulse joint frame → leaf that locks nothing and only carries
//!   a stiff velocity motor on the hinge axis whose torque is capped at `hinge_friction_n_m`:
//!   the leaf sticks below that torque and slides against exactly that torque above it. One
//!   motor per axis cannot be both viscous and Coulomb, hence the two joints.
//! - Lever: an impulse revolute joint leaf → handle with a force-based position motor at 0 (the
//!   return spring, `handle_spring_stiffness_n_m_per_rad`, rapier's implicit spring: stable at
//!   any stiffness) and limits `[0, handle_range_rad]`.
//! - The frame is a fixed body with environment colliders; the leaf a dynamic body whose
//!   collider touches the robot only; the lever a dynamic body without collider.
//!
//! The angles are read off the body poses (twist about the joint axes) and the rates off the
//! body velocities.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::dynamics::{
    GenericJointBuilder, ImpulseJointHandle, JointAxesMask, JointAxis, MassProperties, MotorModel,
    RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::geometry::ColliderBuilder;
use rapier3d_f64::math::{Matrix as GlamMatrix, Vector as GlamVector};
use rapier3d_f64::pipeline::PhysicsWorld;

use super::axis::x_onto;
use super::groups::{DOOR_GROUPS, ENVIRONMENT_GROUPS};
use crate::scenario::schema::Door;
use crate::sim::DoorState;
use crate::sim::world::convert::{glam, isometry, na, pose};
use crate::sim::world::door::{DoorConfig, DoorGeometry, LeverInertia, PlantDoor};

/// One door's bodies and joints in the rapier world (its latch state and wrenches are the
/// plant's `PlantDoor`).
#[derive(Debug, Clone)]
pub(super) struct RapierDoor {
    max_opening_rad: f64,
    leaf: RigidBodyHandle,
    pub handle: RigidBodyHandle,
    hinge: ImpulseJointHandle,
}

impl RapierDoor {
    /// Builds the frame, leaf, lever and their joints of a door laid out as `geometry`, the
    /// leaf shut and latched.
    pub fn build(
        world: &mut PhysicsWorld,
        door: &Door,
        geometry: &DoorGeometry,
        config: &DoorConfig,
        friction: f64,
    ) -> RapierDoor {
        let t_world_door = geometry.door_pose;

        let frame = world
            .bodies
            .insert(RigidBodyBuilder::fixed().pose(pose(&t_world_door)));
        for (centre, half) in &geometry.frame_boxes {
            world.colliders.insert_with_parent(
                ColliderBuilder::cuboid(half.x, half.y, half.z)
                    .position(pose(centre))
                    .friction(friction)
                    .collision_groups(ENVIRONMENT_GROUPS),
                frame,
                &mut world.bodies,
            );
        }

        let leaf = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(pose(&t_world_door))
                .can_sleep(false),
        );
        let half = geometry.leaf_half_extents;
        world.colliders.insert_with_parent(
            ColliderBuilder::cuboid(half.x, half.y, half.z)
                .translation(GlamVector::new(0.0, 0.0, half.z))
                .mass(door.leaf_mass_kg)
                .friction(friction)
                .collision_groups(DOOR_GROUPS),
            leaf,
            &mut world.bodies,
        );

        let lever = LeverInertia::of(door, config, geometry);
        let handle = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(pose(&(t_world_door * geometry.handle_in_leaf)))
                .additional_mass_properties(MassProperties::with_inertia_matrix(
                    GlamVector::ZERO,
                    lever.mass,
                    GlamMatrix::from_diagonal(glam(&lever.diagonal)),
                ))
                .can_sleep(false),
        );

        let hinge_frame = Isometry3::from_parts(
            Translation3::from(geometry.hinge_point.coords),
            x_onto(&geometry.hinge_axis),
        );
        let mut hinge = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(pose(&hinge_frame))
            .local_frame2(pose(&hinge_frame))
            .limits(JointAxis::AngX, [0.0, 0.0])
            .contacts_enabled(false);
        if door.hinge_damping_n_m_s_per_rad > 0.0 {
            hinge = hinge
                .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                .motor_velocity(JointAxis::AngX, 0.0, door.hinge_damping_n_m_s_per_rad);
        }
        let hinge = world
            .impulse_joints
            .insert(frame, leaf, hinge.build(), true);
        if door.hinge_friction_n_m > 0.0 {
            let friction_joint = GenericJointBuilder::new(JointAxesMask::empty())
                .local_frame1(pose(&hinge_frame))
                .local_frame2(pose(&hinge_frame))
                .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                .motor_velocity(JointAxis::AngX, 0.0, config.friction_stick_damping)
                .motor_max_force(JointAxis::AngX, door.hinge_friction_n_m)
                .contacts_enabled(false);
            world
                .impulse_joints
                .insert(frame, leaf, friction_joint.build(), true);
        }

        let k = door.handle_spring_stiffness_n_m_per_rad;
        let spindle_in_handle =
            Isometry3::from_parts(Translation3::identity(), x_onto(&geometry.handle_axis));
        let lever_joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(pose(&(geometry.handle_in_leaf * spindle_in_handle)))
            .local_frame2(pose(&spindle_in_handle))
            .limits(JointAxis::AngX, [0.0, door.handle_range_rad])
            .motor_model(JointAxis::AngX, MotorModel::ForceBased)
            .motor_position(JointAxis::AngX, 0.0, k, lever.spring_damping)
            .contacts_enabled(false);
        world
            .impulse_joints
            .insert(leaf, handle, lever_joint.build(), true);

        RapierDoor {
            max_opening_rad: config.max_opening_rad,
            leaf,
            handle,
            hinge,
        }
    }

    /// World pose of the leaf frame.
    pub fn leaf_pose(&self, world: &PhysicsWorld) -> Isometry3<f64> {
        isometry(world.bodies[self.leaf].position())
    }

    fn poses(&self, world: &PhysicsWorld) -> (Isometry3<f64>, Isometry3<f64>) {
        (
            isometry(world.bodies[self.leaf].position()),
            isometry(world.bodies[self.handle].position()),
        )
    }

    /// Opening angle and lever angle from the body poses.
    pub fn angles(&self, world: &PhysicsWorld, g: &DoorGeometry) -> (f64, f64) {
        let (leaf, handle) = self.poses(world);
        let opening = twist_angle(
            &(g.door_pose.rotation.inverse() * leaf.rotation),
            &g.hinge_axis,
        );
        let turn = twist_angle(&(leaf.rotation.inverse() * handle.rotation), &g.handle_axis);
        (opening, turn)
    }

    /// The bolt in the strike (the hinge's upper limit 0) or retracted.
    pub fn set_latched(&self, world: &mut PhysicsWorld, latched: bool) {
        let upper = if latched { 0.0 } else { self.max_opening_rad };
        if let Some(joint) = world.impulse_joints.get_mut(self.hinge, true) {
            joint.data.set_limits(JointAxis::AngX, [0.0, upper]);
        }
    }

    /// Back to the start of a trial: shut, lever at rest, at rest, latched.
    pub fn reset(&self, world: &mut PhysicsWorld, geometry: &DoorGeometry) {
        let shut = geometry.door_pose;
        let lever = shut * geometry.handle_in_leaf;
        for (body, at) in [(self.leaf, shut), (self.handle, lever)] {
            let rb = &mut world.bodies[body];
            rb.set_position(pose(&at), true);
            rb.set_linvel(GlamVector::ZERO, true);
            rb.set_angvel(GlamVector::ZERO, true);
        }
        self.set_latched(world, true);
    }

    /// Queues this step's external wrenches of `door` (user forces persist in rapier: reset
    /// first).
    pub fn apply_wrenches(&self, world: &mut PhysicsWorld, door: &PlantDoor) {
        let h = door.geometry.leaf_half_extents.z;
        for (body, wrench, com_in_body) in [
            (self.leaf, door.leaf_wrench, Point3::new(0.0, 0.0, h)),
            (self.handle, door.handle_wrench, Point3::origin()),
        ] {
            let rb = &mut world.bodies[body];
            rb.reset_forces(false);
            rb.reset_torques(false);
            if let Some(w) = wrench {
                let frame = isometry(rb.position());
                let com = frame * com_in_body;
                // Moment about the frame origin → about the centre of mass.
                let torque = w.angular + (frame.translation.vector - com.coords).cross(&w.linear);
                rb.add_force(glam(&w.linear), true);
                rb.add_torque(glam(&torque), true);
            }
        }
    }

    /// The read-out of [`DoorState`] of `door`.
    pub fn state(&self, world: &PhysicsWorld, door: &PlantDoor) -> DoorState {
        let (leaf, handle) = self.poses(world);
        let g = &door.geometry;
        let (opening, turn) = self.angles(world, g);
        let leaf_rb = &world.bodies[self.leaf];
        let handle_rb = &world.bodies[self.handle];
        let leaf_omega = na(leaf_rb.angvel());
        let handle_omega = na(handle_rb.angvel());
        let opening_rate = leaf_omega.dot(&(g.door_pose.rotation * g.hinge_axis));
        let turn_rate = (handle_omega - leaf_omega).dot(&(leaf.rotation * g.handle_axis));
        g.state_at(
            leaf,
            handle,
            [opening, opening_rate, turn, turn_rate],
            door.latched,
        )
    }
}

/// Signed rotation angle of `rotation` about the unit `axis` (its twist component), in
/// `(−π, π]`. Exact for a rotation about `axis`.
fn twist_angle(rotation: &UnitQuaternion<f64>, axis: &Vector3<f64>) -> f64 {
    let q = rotation.quaternion();
    let along = q.imag().dot(axis);
    let angle = 2.0 * along.atan2(q.w);
    if angle > std::f64::consts::PI {
        angle - 2.0 * std::f64::consts::PI
    } else if angle <= -std::f64::consts::PI {
        angle + 2.0 * std::f64::consts::PI
    } else {
        angle
    }
}
