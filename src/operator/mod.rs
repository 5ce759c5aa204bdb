//! Synthetic operators (DESIGN §7): population profiles and the seeded draw of one operator
//! ([`profile`]), the motor model that turns an intended reach into the controller poses a VR
//! tracker reports ([`motor`]), the operator's beliefs of the remote scene ([`awareness`]) and
//! its DC and DC-AA behaviour ([`policy`]).

pub mod awareness;
pub mod motor;
pub mod policy;
pub mod profile;

pub use crate::scenario::Problem;
pub use awareness::Awareness;
pub use motor::{MotorModel, ReachError, TRACKER_RATE_HZ, TrackedReach, TrackedSample};
pub use policy::{
    DisplayedScene, FallBackReason, Method, OperatorAction, OperatorDoorModel, OperatorEvent,
    ReachKind, SyntheticOperator,
};
pub use profile::{
    AwarenessParams, AwarenessProfile, Distribution, Domain, MAX_REDRAWS, MotorParams,
    MotorProfile, OperatorParams, OperatorProfile, ProfileError, TimingParams, TimingProfile,
    TrackingParams, TrackingProfile, load_profile, parse_profile,
};
