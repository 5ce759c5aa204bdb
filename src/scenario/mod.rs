//! Scenario files: the world a trial runs in (DESIGN §5.2, §6.3, §9).
//!
//! [`schema`] holds the serde structs of a scenario file, [`load`] parses and validates one,
//! collecting every semantic error with its field path, and [`ranges`] holds each quantity's
//! physical range (outside the meaningful one an error, outside the plausible one a warning).

pub mod generate;
pub mod load;
pub mod ranges;
pub mod schema;

pub use load::{
    FileError, Problem, START_POSE_DOOR_CLEARANCE_M, ScenarioError, camera_tick_divisor,
    load_scenario, load_scenario_with_warnings, parse_scenario, parse_scenario_with_warnings,
    pose_of, start_distance_to_door, urdf_path,
};
pub use schema::{
    AssistanceSpec, Door, FiducialNoise, HeadCamera, HingeSide, Joystick, LinkSpec, Opening,
    PoseSpec, PunchTarget, RobotSpec, Scenario, StartPose, Success, TimeSpec, WorldObject,
};
