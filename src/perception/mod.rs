//! Fiducial pose estimation from the robot's head camera (DESIGN §5.2).
//!
//! The paper localizes the door with an ArUco-style marker seen by the head camera; the
//! operator can drag the virtual object onto the point cloud when the estimate is off. This
//! module models that sensor from ground truth, so that the assistance stack sees the world
//! only through a realistic, imperfect estimate:
//!
//! - [`camera`]: the head camera's field of view, range and frame rate, and the visibility
//!   test (field of view, range, viewing angle, occlusion), with the reason when not visible.
//! - [`occluders`]: the parry shapes (door leaf and frame, robot links, …) that can hide the
//!   marker; the caller moves them every camera tick.
//! - [`noise`]: the scenario's error model, σ growing with distance and viewing angle.
//! - [`filter`]: the first-order smoothing filter on SE(3).
//! - [`estimator`]: [`FiducialEstimator`], which runs all of the above at the camera rate, keeps
//!   the filtered estimate and the operator's manual override, and reports the marker pose
//!   `T_world_marker` and the object pose derived through the known `T_object_marker`.
//!
//! Frames: world Z up, X forward (DESIGN §3). The camera frame has X along the optical axis,
//! Y to the image's left and Z to its top (the REP-103 body convention of the head link, not
//! the optical Z-forward one). The marker frame has X along the normal out of the printed face
//! and the square face in its Y–Z plane, so a marker with identity orientation in a door's
//! frame faces the approach side.
//!
//! Per camera tick nothing is allocated: every buffer is sized at construction.

pub mod camera;
pub mod estimator;
pub mod filter;
pub mod noise;
pub mod occluders;

pub use camera::{CameraModel, HiddenReason, MarkerGeometry, Visibility};
pub use estimator::{EstimateSource, FiducialEstimate, FiducialEstimator, PerceptionError};
pub use filter::PoseFilter;
pub use noise::NoiseModel;
pub use occluders::{OccluderHandle, Occluders, door_leaf_box};
