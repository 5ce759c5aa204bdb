//! Why a trial could not be set up or run: one error for every way a study's trials can fail
//! before or while they run, each naming the file, field or value at fault.

use std::path::PathBuf;

use crate::assist::{AutonomyError, BindError};
use crate::control::{IkError, WbcError};
use crate::perception::PerceptionError;
use crate::robot::{MissingFrame, RobotFileError, UrdfError};
use crate::scenario::FileError;
use crate::sim::PlantError;
use crate::training::{DoorTaskError, GhostError};

/// Why a trial could not be set up or run (module documentation).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario or an affordance template file.
    #[error(transparent)]
    File(#[from] FileError),
    #[error(transparent)]
    Robot(#[from] RobotFileError),
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    #[error("IK: {0}")]
    Ik(#[from] IkError),
    #[error("whole-body controller: {0}")]
    Wbc(#[from] WbcError),
    #[error(transparent)]
    MissingFrame(#[from] MissingFrame),
    #[error(transparent)]
    Tasks(#[from] DoorTaskError),
    #[error(transparent)]
    Perception(#[from] PerceptionError),
    #[error(transparent)]
    Autonomy(#[from] AutonomyError),
    #[error("{}: no start pose `{name}` (it has: {})", path.display(), available.join(", "))]
    UnknownStart {
        path: PathBuf,
        name: String,
        available: Vec<String>,
    },
    #[error("{}: the scenario has no door", path.display())]
    NoDoor { path: PathBuf },
    #[error("{}: success.door_open_angle_rad is not set", path.display())]
    NoSuccessAngle { path: PathBuf },
    #[error("template `{template}`: {source}")]
    Bind {
        template: String,
        #[source]
        source: BindError,
    },
    #[error("time limit {0} s: expected a finite positive number of seconds")]
    TimeLimit(f64),
    #[error("duration {0} s: expected a finite positive number of seconds")]
    Duration(f64),
}

impl From<UrdfError> for RunError {
    fn from(e: UrdfError) -> Self {
        RunError::Robot(RobotFileError::Urdf(e))
    }
}

impl From<GhostError> for RunError {
    fn from(e: GhostError) -> Self {
        RunError::Tasks(DoorTaskError::Ghost(e))
    }
}
