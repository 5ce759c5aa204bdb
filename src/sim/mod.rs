//! Physics plants for the humanoid (DESIGN §6.3).
//!
//! [`Plant`] is what any physics backend offers the controllers and the metrics: the measured
//! state in the conventions of [`crate::robot`], link poses, per-foot contact wrenches, joint
//! torque and gripper commands, external wrenches, and a fixed-step [`Plant::step`]. The
//! default backend is [`RapierPlant`] (rapier's reduced-coordinate multibody).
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

mod hold;
mod rapier;

pub use hold::{JointHold, JointHoldGains};
pub use rapier::{RapierConfig, RapierPlant};

use nalgebra::{DVector, Isometry3};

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

/// What a gripper is commanded to do. A grasp joint is created by the scene when a closed
/// gripper is within reach of a handle (DESIGN §6.3, a later issue); until then this is the
/// commanded state only.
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
    #[error("the model has no link or frame named `{name}` ({purpose})")]
    NoSuchLink { name: String, purpose: &'static str },
    #[error("link `{link}` has a collision geometry the plant cannot use: {reason}")]
    UnsupportedCollision { link: String, reason: String },
    #[error("cannot read the URDF collisions: {message}")]
    Urdf { message: String },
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
