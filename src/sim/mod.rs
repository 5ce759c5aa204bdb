//! Physics plants for the humanoid (DESIGN §6.3).
//!
//! [`Plant`] is what any physics backend offers the controllers and the metrics: the measured
//! state in the conventions of [`crate::robot`], link poses, per-foot contact wrenches, joint
//! torque and gripper commands, external wrenches, and a fixed-step [`Plant::step`]. The
//! default backend is [`RapierPlant`] (rapier's reduced-coordinate multibody); with the cargo
//! feature `mujoco`, `MujocoPlant` runs the same scene in MuJoCo 3.17.0. [`build_plant`] makes
//! either from a [`PlantConfig`], with a scenario's objects.
//!
//! # Conventions
//!
//! - `q = [x, y, z, qx, qy, qz, qw, q_1 … q_n]` and `v = [v_base; ω_base; q̇_1 … q̇_n]` with the
//!   base linear and angular velocity in the base frame, joints in [`Model`] order
//!   (Pinocchio's free-flyer convention, the one of [`crate::robot`]).
//! - Bodies are indexed as in [`Model`]: 0 is the floating base, `k ≥ 1` is moved by joint
//!   `k − 1`. Poses are body frames (the URDF link frames) in the world.
//! - Wrenches are [`Force`]s `[linear; angular]` in world axes with the moment about a stated
//!   point (the body frame origin for external wrenches, the sole frame origin for contacts).
//! - Time is an integer tick count of the fixed base step ([`Plant::dt`], 1 ms by default);
//!   no wall-clock time enters.
//! - Commands are held (zero-order hold) until replaced: a torque set once acts on every later
//!   step, and so does an external wrench until it is cleared.
//!
//! # World objects
//!
//! Besides the robot and the floor a plant may hold the objects of a scenario file: doors
//! ([`world::door`]: leaf on a damped, rubbing hinge, sprung lever, latch), punch targets
//! ([`world::target`]: boxes that register hits with their impact speed), and the grasps of
//! the grippers on door levers ([`world::grasp`]). [`build_plant`] builds them; the
//! [`Plant`] read-outs ([`Plant::door_state`], [`Plant::held_door`],
//! [`Plant::last_grasp_attempt`], [`Plant::target_touches`], [`Plant::world_boxes_into`]) are
//! the ground truth for the metrics and for perception's occluders, never for the assistance.
//! A [`Plant::reset`] starts a new trial: doors shut, latched and at rest, grasps released,
//! touches forgotten.
//!
//! # Files
//!
//! This file holds the trait and the small types every layer above uses; `config.rs` the
//! settings and [`build_plant`]; `engine.rs` the plumbing written once for both engines (the
//! `Plant` methods over an engine trait: command checks, gripper transitions, grasp attempts,
//! latch updates, read-outs); [`world`] the engine-neutral objects; `rapier/` and `mujoco/` only
//! what their engine does differently. The engines never import each other.

mod config;
mod engine;
#[cfg(feature = "mujoco")]
mod mujoco;
mod rapier;
pub mod world;

pub use config::{PlantBackend, PlantConfig, build_plant};
#[cfg(feature = "mujoco")]
pub use mujoco::MujocoPlant;
pub use rapier::RapierPlant;
pub use world::door::{DoorConfig, DoorGeometry, DoorState};
pub use world::grasp::{GraspAttempt, GraspConfig, GraspOffset, GraspOutcome, grasp_offset};
pub use world::target::TargetTouch;
pub use world::{DoorId, TargetId, WorldBox, WorldBoxKind};

use nalgebra::{DVector, Isometry3, Vector3};

use crate::robot::{Force, FrameIndex, Model};

/// Left or right (feet, grippers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// 0 for left, 1 for right: the index into per-side arrays.
    #[inline]
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// What a gripper is commanded to do. Closing it within tolerance of a door lever grasps the
/// lever, opening it releases (see [`world::grasp`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GripperCommand {
    #[default]
    Open,
    Closed,
}

/// The contact between one foot and the environment after the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootContact {
    /// Total normal force, N (sum of the normal impulses divided by the step).
    pub normal_force: f64,
    /// Wrench the environment exerts on the foot: world axes, moment about the sole frame
    /// origin.
    pub wrench: Force,
    /// Number of contact points that carried an impulse.
    pub active_points: usize,
}

impl FootContact {
    /// Adds one contact point's `force` (world) acting at `point`, its moment about `origin`.
    pub(crate) fn add_point_force(
        &mut self,
        point: &Vector3<f64>,
        origin: &Vector3<f64>,
        force: &Vector3<f64>,
    ) {
        self.wrench.linear += force;
        self.wrench.angular += (point - origin).cross(force);
        self.active_points += 1;
    }
}

/// A world object by its place in the scenario's `objects` list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorldObjectId {
    Door(DoorId),
    PunchTarget(TargetId),
}

/// A movable body of a world object, for external wrenches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectBody {
    /// The leaf; its frame is the door frame while shut ([`DoorState::leaf_pose`]).
    DoorLeaf(DoorId),
    /// The lever; its frame's origin is on the spindle ([`DoorState::handle_pose`]).
    DoorHandle(DoorId),
}

/// Why a plant refused a command or a state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error("{what} has {found} entries, expected {expected}")]
    WrongLength {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    #[error("{what}[{index}] is {value}, expected a finite number")]
    NotFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("body index {body} is out of range (the model has {n_bodies} bodies)")]
    NoSuchBody { body: usize, n_bodies: usize },
    #[error("{what} {index} does not exist (the plant has {count})")]
    NoSuchObject {
        what: &'static str,
        index: usize,
        count: usize,
    },
    #[error("the model has no link or frame named `{name}` ({purpose})")]
    NoSuchLink { name: String, purpose: &'static str },
    #[error("link `{link}` has a collision geometry the plant cannot use: {reason}")]
    UnsupportedCollision { link: String, reason: String },
    #[error("cannot read the URDF collisions: {message}")]
    Urdf { message: String },
    #[error("the {backend} plant is not in this build: {fix}")]
    BackendUnavailable {
        backend: &'static str,
        fix: &'static str,
    },
    #[error("MuJoCo: {message}")]
    Mujoco { message: String },
    #[error("invalid plant setting `{field}` = {value}: expected {expected}")]
    InvalidConfig {
        field: &'static str,
        value: String,
        expected: &'static str,
    },
}

/// A physics backend for the humanoid (see the module documentation for the conventions).
pub trait Plant {
    /// The robot model the plant was built from.
    fn model(&self) -> &Model;

    /// Fixed base step, s.
    fn dt(&self) -> f64;

    /// Steps taken since construction (or the last [`Plant::reset`]).
    fn tick(&self) -> u64;

    /// Simulated time, `tick · dt`, s.
    fn time(&self) -> f64 {
        self.tick() as f64 * self.dt()
    }

    /// Measured configuration `q` (length nq).
    fn configuration(&self) -> &DVector<f64>;

    /// Measured velocity `v` (length nv).
    fn velocity(&self) -> &DVector<f64>;

    /// World pose of body `body` (its URDF link frame).
    fn body_pose(&self, body: usize) -> Isometry3<f64>;

    /// World pose of a model frame (palm, sole, camera …), from its body's pose.
    fn frame_pose(&self, frame: FrameIndex) -> Isometry3<f64> {
        let frame = &self.model().frames()[frame];
        self.body_pose(frame.body) * frame.placement.to_isometry()
    }

    /// Contact of one foot with the environment during the last step.
    fn foot_contact(&self, foot: Side) -> FootContact;

    /// Puts the robot at `(q, v)` and sets the tick count to 0; commands are kept, the contact
    /// read-out is cleared until the next step (the backend's own contact cache may persist).
    /// World objects start a new trial: doors shut, latched and at rest with no wrench, grasps
    /// released and the last grasp attempts and target touches forgotten. A gripper commanded
    /// closed stays closed on nothing until it is opened and closed again.
    fn reset(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), PlantError>;

    /// Commands the joint torques (length n, joint order), held until the next call. Each is
    /// saturated at the joint's effort limit, as an actuator would.
    fn set_joint_torques(&mut self, tau: &DVector<f64>) -> Result<(), PlantError>;

    /// The torques that act on the joints (the commands after saturation).
    fn joint_torques(&self) -> &DVector<f64>;

    /// Commands a gripper.
    fn set_gripper(&mut self, hand: Side, command: GripperCommand);

    /// The last gripper command.
    fn gripper(&self, hand: Side) -> GripperCommand;

    /// Applies an external wrench to a body (world axes, moment about the body frame origin),
    /// held until replaced or cleared.
    fn set_external_wrench(&mut self, body: usize, wrench: Force) -> Result<(), PlantError>;

    /// Removes every external wrench.
    fn clear_external_wrenches(&mut self);

    /// Advances the simulation by one base step.
    fn step(&mut self);

    /// Why the state after the last step is no longer a state the simulation can go on from
    /// (a non-finite or absurdly large entry of `q` or `v`, or an engine that reset itself
    /// after its own instability check), `None` while it is one.
    fn divergence(&self) -> Option<String>;

    /// Number of doors in the world (0 for a backend without world objects, the default).
    fn door_count(&self) -> usize {
        0
    }

    /// A door's state after the last step (`None` for an unknown door).
    fn door_state(&self, door: DoorId) -> Option<DoorState> {
        let _ = door;
        None
    }

    /// The geometry of a door (frames of its parts in the door frame).
    fn door_geometry(&self, door: DoorId) -> Option<&DoorGeometry> {
        let _ = door;
        None
    }

    /// The door whose lever a hand holds.
    fn held_door(&self, hand: Side) -> Option<DoorId> {
        let _ = hand;
        None
    }

    /// What the last close of a hand's gripper did (`None` before the first close since the
    /// last reset).
    fn last_grasp_attempt(&self, hand: Side) -> Option<GraspAttempt> {
        let _ = hand;
        None
    }

    /// Every touch of a punch target since the last reset, in order.
    fn target_touches(&self) -> &[TargetTouch] {
        &[]
    }

    /// Applies an external wrench to a world object's body (world axes, moment about the
    /// body frame origin), held until replaced or cleared by
    /// [`Plant::clear_external_wrenches`].
    fn set_object_wrench(&mut self, body: ObjectBody, wrench: Force) -> Result<(), PlantError> {
        let _ = wrench;
        let index = match body {
            ObjectBody::DoorLeaf(d) | ObjectBody::DoorHandle(d) => d.index(),
        };
        Err(PlantError::NoSuchObject {
            what: "door",
            index,
            count: 0,
        })
    }

    /// Replaces the contents of `out` with the world objects' boxes at their current poses
    /// (door leaves, door frames, punch targets): allocation-free once `out` has the capacity.
    fn world_boxes_into(&self, out: &mut Vec<WorldBox>) {
        out.clear();
    }
}

/// Checks that a wrench is finite.
pub(crate) fn check_force(what: &'static str, wrench: &Force) -> Result<(), PlantError> {
    let values = wrench.linear.iter().chain(wrench.angular.iter());
    if let Some((index, &value)) = values.enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(PlantError::NotFinite { what, index, value });
    }
    Ok(())
}

/// Checks a command vector's length and finiteness.
pub(crate) fn check_vector(
    what: &'static str,
    values: &DVector<f64>,
    expected: usize,
) -> Result<(), PlantError> {
    if values.len() != expected {
        return Err(PlantError::WrongLength {
            what,
            expected,
            found: values.len(),
        });
    }
    if let Some((index, &value)) = values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(PlantError::NotFinite { what, index, value });
    }
    Ok(())
}
