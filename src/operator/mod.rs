//! Synthetic operators (DESIGN §7): population profiles and the seeded draw of one operator
//! ([`profile`]), and the motor model that turns an intended reach into the controller poses a
//! VR tracker reports ([`motor`]).

pub mod motor;
pub mod profile;

pub use crate::scenario::Problem;
pub use motor::{MotorModel, ReachError, TRACKER_RATE_HZ, TrackedReach, TrackedSample};
pub use profile::{
    AwarenessParams, AwarenessProfile, Distribution, Domain, MAX_REDRAWS, MotorParams,
    MotorProfile, OperatorParams, OperatorProfile, ProfileError, TimingParams, TimingProfile,
    TrackingParams, TrackingProfile, load_profile, parse_profile,
};
