//! Who drives a trial (DESIGN §7). [`Operator`] is the one seam: at every control tick the
//! trial shows its driver a [`DisplayedScene`] and the driver answers with a [`Command`].
//! Nothing else decides what the robot's hands do.
//!
//! The drivers: the synthetic operator of the studies ([`SyntheticOperator`]: population
//! profiles and one seeded draw in [`profile`], the motor model in [`motor`], the beliefs of the
//! remote scene in [`awareness`], the DC and DC-AA behaviour in [`policy`]); the scripted
//! operator of the assisted runs ([`ScriptedOperator`]); the demonstrator who records the
//! training demonstrations ([`demonstrator`]); the template follower of the scripted door runs
//! ([`TemplateFollower`]); and the scripted stand, reach, push and punch runs ([`Script`]).

pub mod awareness;
pub mod demonstrator;
mod follower;
pub mod motor;
pub mod policy;
pub mod profile;
mod script;
mod scripted;

pub use crate::scenario::Problem;
pub use awareness::Awareness;
pub use demonstrator::{DemonstrationSpec, HumanReach, Submovements, TimedStream};
pub use follower::TemplateFollower;
pub use motor::{MotorModel, ReachError, TRACKER_RATE_HZ, TrackedReach, TrackedSample};
pub use policy::{
    FallBackReason, OperatorAction, OperatorDoorModel, OperatorEvent, ReachKind, SyntheticOperator,
};
pub use profile::{
    AwarenessParams, AwarenessProfile, CognitionParams, CognitionProfile, Distribution, Domain,
    MAX_REDRAWS, MotorParams, MotorProfile, OperatorParams, OperatorProfile, ProfileError,
    TimingParams, TimingProfile, TrackingParams, TrackingProfile, load_profile, parse_profile,
    parse_profile_with_warnings, profile_ranges,
};
pub use script::{SETTLED_FROM, Script, ScriptDriver, ScriptedPush};
pub use scripted::{ScriptedOperator, ScriptedOperatorSpec};

use nalgebra::{UnitQuaternion, Vector3};

use crate::assist::{AssistState, GripperAction, OperatorInput};
use crate::control::IkTargets;
use crate::pose::Pose;

/// A driver of a trial (module documentation).
pub trait Operator {
    /// Called once before the first control tick, with the scene as it first shows: where the
    /// robot's hands stand is where a scripted motion starts from, and where the operator's
    /// controllers are anchored (the real hands, whatever the display's registration error).
    fn begin(&mut self, scene: &DisplayedScene<'_>) {
        let _ = scene;
    }

    /// What the driver does at this control tick, having seen `scene`.
    fn act(&mut self, scene: &DisplayedScene<'_>) -> Command;

    /// Where a scripted driver means the robot to settle (known after [`Operator::begin`]): the
    /// trial measures the palms and the chest against it. Default: nowhere in particular.
    fn settle_goals(&self) -> Option<SettleGoals> {
        None
    }
}

/// Poses a scripted run should hold from `from_s` on (world; `None`: not measured).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleGoals {
    pub from_s: f64,
    /// Left and right palm.
    pub palms: [Option<Pose>; 2],
    pub chest: Option<UnitQuaternion<f64>>,
}

/// What a driver sends at one control tick.
// Returned by value once per control tick: boxing the larger variant would allocate every tick.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// The VR controllers: the tracked hand, its trigger, the assistance's buttons and
    /// joystick. The trial's assistance turns them into the operated palm's target (in direct
    /// control it passes the hand through).
    Controllers(OperatorInput),
    /// A scripted stream that sets the kinematics-streaming targets itself (palms, forearms,
    /// chest, with their velocities) and the operated hand's gripper, bypassing the
    /// assistance.
    Stream {
        targets: IkTargets,
        gripper: Option<GripperAction>,
    },
}

/// The two ways of driving the robot (paper §IV-C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Method {
    /// Direct control: the robot's hand follows the operator's.
    Direct,
    /// Direct control with the assistive autonomy.
    Assisted,
}

impl Method {
    pub const ALL: [Method; 2] = [Method::Direct, Method::Assisted];

    /// The paper's name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Direct => "DC",
            Method::Assisted => "DC-AA",
        }
    }

    /// From `dc` or `dc-aa` (any case).
    pub fn parse(text: &str) -> Option<Method> {
        match text.to_ascii_lowercase().as_str() {
            "dc" => Some(Method::Direct),
            "dc-aa" => Some(Method::Assisted),
            _ => None,
        }
    }
}

/// What the VR display shows the operator at one control tick. In a world without a door the
/// door is drawn at the origin, shut.
#[derive(Debug, Clone, Copy)]
pub struct DisplayedScene<'a> {
    pub time_s: f64,
    /// The robot's head camera, the operator's viewpoint (world).
    pub eye: Vector3<f64>,
    /// The operated hand's palm as drawn.
    pub palm: Pose,
    /// Both palms (left, right) and the chest as drawn.
    pub palms: [Pose; 2],
    pub chest: Pose,
    /// Whether the operated hand is closed.
    pub gripper_closed: bool,
    /// The door as drawn: its frame, the lever's turn and the leaf's opening.
    pub door: Pose,
    pub lever_angle_rad: f64,
    pub leaf_angle_rad: f64,
    /// The assistance panel.
    pub panel: AssistState,
    /// The ghost's palm path while a preview shows.
    pub preview: Option<&'a [Pose]>,
    /// How much of that path the ghost has played so far (1: all of it; it plays in real time
    /// when the interface plays the preview first).
    pub preview_shown: f64,
}
