//! What a recording draws and how it can fail: [`SceneModel`] (the robot's link shapes and the
//! door, the same for every trial of a set-up), [`RecordError`], and [`TopicSummary`] (what was
//! logged on a topic).

use std::path::PathBuf;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::pose::Pose;
use crate::robot::{FrameKind, Model};
use crate::runtime::TrialSetup;
use crate::sim::DoorGeometry;

/// Why a trial could not be recorded.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("the trial kept no scene: run it with `Recording::scene`")]
    NoScene,
    #[error("the trial's world has no door to draw")]
    NoDoor,
    #[error("the trial's scene has {scene} samples but its history {history}")]
    SampleMismatch { scene: usize, history: usize },
    #[error("the trial's configurations have {scene} coordinates, the robot {model}")]
    ConfigurationSize { scene: usize, model: usize },
    #[error("cannot read the robot's visuals from its URDF: {0}")]
    Urdf(String),
    #[error("{}: cannot write the MCAP file: {message}", path.display())]
    Write { path: PathBuf, message: String },
    #[error("the Foxglove SDK failed: {0}")]
    Foxglove(#[from] foxglove::FoxgloveError),
    #[error("JSON encoding failed: {0}")]
    Json(#[from] serde_json::Error),
}

/// What was logged on one topic (of a file or a live view).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicSummary {
    pub topic: String,
    pub schema: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub messages: u64,
}

/// A link shape in its body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Shape {
    Cube {
        pose: Pose,
        size: Vector3<f64>,
    },
    Sphere {
        pose: Pose,
        radius: f64,
    },
    /// Along Z; capsules are drawn as cylinders of their full length.
    Cylinder {
        pose: Pose,
        radius: f64,
        length: f64,
    },
}

/// What the recording draws that does not change between trials of one set-up: the robot's
/// bodies and link shapes (URDF `<visual>` primitives; meshes are skipped) and the door.
#[derive(Debug, Clone)]
pub struct SceneModel<'a> {
    pub(super) model: &'a Model,
    /// Per body: its URDF name and its shapes.
    pub(super) bodies: Vec<(String, Vec<Shape>)>,
    pub(super) door: DoorGeometry,
    /// Visuals the recording cannot draw (meshes), by link.
    pub skipped_meshes: Vec<String>,
}

fn origin_pose(origin: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = origin.xyz.0;
    let [roll, pitch, yaw] = origin.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

impl<'a> SceneModel<'a> {
    /// The scene of `model` with the visuals of `urdf` (the same robot) and `door`.
    pub fn new(
        model: &'a Model,
        urdf: &str,
        door: &DoorGeometry,
    ) -> Result<SceneModel<'a>, RecordError> {
        let robot =
            urdf_rs::read_from_string(urdf).map_err(|e| RecordError::Urdf(e.to_string()))?;
        let mut bodies: Vec<(String, Vec<Shape>)> = std::iter::once(model.root_link())
            .chain(model.joints().iter().map(|j| j.child_link.as_str()))
            .map(|name| (name.to_string(), Vec::new()))
            .collect();
        let mut skipped_meshes = Vec::new();
        for link in &robot.links {
            let Some(frame) = model
                .frame_index_of_kind(&link.name, FrameKind::Link)
                .map(|f| &model.frames()[f])
            else {
                return Err(RecordError::Urdf(format!(
                    "link `{}` is not in the robot model",
                    link.name
                )));
            };
            let in_body = frame.placement.to_isometry();
            for visual in &link.visual {
                let pose = in_body * origin_pose(&visual.origin);
                let shape = match &visual.geometry {
                    urdf_rs::Geometry::Box { size } => Shape::Cube {
                        pose,
                        size: Vector3::from(size.0),
                    },
                    urdf_rs::Geometry::Sphere { radius } => Shape::Sphere {
                        pose,
                        radius: *radius,
                    },
                    urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                        pose,
                        radius: *radius,
                        length: *length,
                    },
                    urdf_rs::Geometry::Capsule { radius, length } => Shape::Cylinder {
                        pose,
                        radius: *radius,
                        length: length + 2.0 * radius,
                    },
                    urdf_rs::Geometry::Mesh { .. } => {
                        skipped_meshes.push(link.name.clone());
                        continue;
                    }
                };
                bodies[frame.body].1.push(shape);
            }
        }
        Ok(SceneModel {
            model,
            bodies,
            door: door.clone(),
            skipped_meshes,
        })
    }

    /// The scene of a set-up's robot and door.
    pub fn of(setup: &'a TrialSetup) -> Result<SceneModel<'a>, RecordError> {
        let door = setup.door.as_ref().ok_or(RecordError::NoDoor)?;
        SceneModel::new(&setup.model, &setup.urdf_text, &door.geometry)
    }
}
