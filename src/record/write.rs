//! One trial → one MCAP file (module docs of [`crate::record`]).
//!
//! Topics, all JSON, log time = simulated time of the history sample:
//!
//! | topic | schema | messages |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | one per sample: robot, yellow ghost (and gray ghost while previewing) bodies, door leaf and handle in `world` |
//! | `/robot` | `foxglove.SceneUpdate` | one at the start: a body entity per link shape, in `robot/<body>` |
//! | `/ghost/yellow` | `foxglove.SceneUpdate` | one at the start: the IK ghost, in `ghost_yellow/<body>` |
//! | `/ghost/gray` | `foxglove.SceneUpdate` | on each show (entities) and hide (delete all) of the preview ghost |
//! | `/door` | `foxglove.SceneUpdate` | one at the start: jambs and head in `world`, leaf in `door/leaf`, lever in `door/handle` |
//! | `/splines` | `foxglove.SceneUpdate` | on each change of the shown preview: its palm spline and reference; delete all when hidden |
//! | `/operator/input` | `teleassist.OperatorInput` | one per sample |
//! | `/assistance/state` | `teleassist.AssistanceState` | one per sample |
//!
//! The preview ghost replays its joint trajectory in a loop of [`PREVIEW_LOOP_S`] while the
//! interface is in `Previewing`; the splines are shown in `Previewing`, `Executing` and
//! `Affordance`. Chunks are uncompressed (the `mcap` dependency is built without zstd/lz4).

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::foxglove::{
    self as fx, ASSISTANCE_STATE, AssistanceStateJson, Color, CubePrimitive, CylinderPrimitive,
    DELETE_ALL, FRAME_TRANSFORMS, FrameTransform, FrameTransforms, LINE_STRIP, LinePrimitive,
    OPERATOR_INPUT, OperatorInputJson, PoseJson, SCENE_UPDATE, SceneEntity, SceneEntityDeletion,
    SceneUpdate, SpherePrimitive, Time,
};
use crate::assist::AssistState;
use crate::operator::Method;
use crate::pose::Pose;
use crate::robot::{FrameKind, Model};
use crate::runtime::{TrialOutcome, TrialSetup};
use crate::sim::DoorGeometry;

/// Seconds over which the gray ghost replays its preview once.
pub const PREVIEW_LOOP_S: f64 = 2.0;

/// The MCAP `library` field.
const LIBRARY: &str = concat!("teleassist ", env!("CARGO_PKG_VERSION"));

/// Topics in channel order, with their schema.
const TOPICS: [(&str, &str); 8] = [
    ("/tf", FRAME_TRANSFORMS),
    ("/robot", SCENE_UPDATE),
    ("/ghost/yellow", SCENE_UPDATE),
    ("/ghost/gray", SCENE_UPDATE),
    ("/door", SCENE_UPDATE),
    ("/splines", SCENE_UPDATE),
    ("/operator/input", OPERATOR_INPUT),
    ("/assistance/state", ASSISTANCE_STATE),
];
const TF: usize = 0;
const ROBOT: usize = 1;
const YELLOW: usize = 2;
const GRAY: usize = 3;
const DOOR: usize = 4;
const SPLINES: usize = 5;
const INPUT: usize = 6;
const STATE: usize = 7;

const WORLD: &str = "world";
const LEAF_FRAME: &str = "door/leaf";
const HANDLE_FRAME: &str = "door/handle";

const ROBOT_COLOR: Color = Color::rgba(0.62, 0.66, 0.72, 1.0);
const YELLOW_COLOR: Color = Color::rgba(1.0, 0.84, 0.1, 0.4);
const GRAY_COLOR: Color = Color::rgba(0.5, 0.5, 0.5, 0.4);
const LEAF_COLOR: Color = Color::rgba(0.55, 0.38, 0.22, 1.0);
const FRAME_COLOR: Color = Color::rgba(0.85, 0.85, 0.8, 1.0);
const LEVER_COLOR: Color = Color::rgba(0.2, 0.2, 0.2, 1.0);
const SPLINE_COLOR: Color = Color::rgba(0.1, 0.8, 1.0, 1.0);
const REFERENCE_COLOR: Color = Color::rgba(1.0, 0.2, 0.8, 1.0);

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
    #[error("MCAP encoding failed: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("JSON encoding failed: {0}")]
    Json(#[from] serde_json::Error),
}

/// One topic of a written file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicSummary {
    pub topic: String,
    pub schema: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub messages: u64,
}

/// What was written (also the expectation file of `scripts/validate_mcap.py`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordSummary {
    pub bytes: u64,
    pub messages: u64,
    /// Log time of the first and last message, ns.
    pub start_ns: u64,
    pub end_ns: u64,
    pub topics: Vec<TopicSummary>,
}

/// A link shape in its body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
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
    model: &'a Model,
    /// Per body: its URDF name and its shapes.
    bodies: Vec<(String, Vec<Shape>)>,
    door: DoorGeometry,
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

    /// One entity per body with shapes, in `<prefix>/<body>`.
    fn robot_entities(&self, prefix: &str, color: Color, ts: Time) -> Vec<SceneEntity> {
        self.bodies
            .iter()
            .filter(|(_, shapes)| !shapes.is_empty())
            .map(|(name, shapes)| {
                let mut e = SceneEntity::new(ts, format!("{prefix}/{name}"), name.clone());
                for shape in shapes {
                    match *shape {
                        Shape::Cube { pose, size } => e.cubes.push(CubePrimitive {
                            pose: PoseJson::of(&pose),
                            size: fx::Vector3::of(&size),
                            color,
                        }),
                        Shape::Sphere { pose, radius } => e.spheres.push(SpherePrimitive {
                            pose: PoseJson::of(&pose),
                            size: fx::Vector3::new(2.0 * radius, 2.0 * radius, 2.0 * radius),
                            color,
                        }),
                        Shape::Cylinder {
                            pose,
                            radius,
                            length,
                        } => e.cylinders.push(CylinderPrimitive {
                            pose: PoseJson::of(&pose),
                            size: fx::Vector3::new(2.0 * radius, 2.0 * radius, length),
                            bottom_scale: 1.0,
                            top_scale: 1.0,
                            color,
                        }),
                    }
                }
                e
            })
            .collect()
    }

    fn door_entities(&self, ts: Time) -> Vec<SceneEntity> {
        let d = &self.door;
        let mut frame = SceneEntity::new(ts, WORLD.into(), "frame".into());
        frame.frame_locked = false;
        for (pose, half) in &d.frame_boxes {
            frame.cubes.push(CubePrimitive {
                pose: PoseJson::of(&(d.door_pose * pose)),
                size: fx::Vector3::of(&(2.0 * half)),
                color: FRAME_COLOR,
            });
        }
        let mut leaf = SceneEntity::new(ts, LEAF_FRAME.into(), "leaf".into());
        leaf.cubes.push(CubePrimitive {
            pose: PoseJson::of(&Pose::translation(0.0, 0.0, d.leaf_half_extents.z)),
            size: fx::Vector3::of(&(2.0 * d.leaf_half_extents)),
            color: LEAF_COLOR,
        });
        let mut lever = SceneEntity::new(ts, HANDLE_FRAME.into(), "lever".into());
        lever.lines.push(LinePrimitive {
            kind: LINE_STRIP,
            pose: PoseJson::of(&Pose::identity()),
            thickness: 0.02,
            scale_invariant: false,
            points: vec![
                fx::Vector3::new(0.0, 0.0, 0.0),
                fx::Vector3::of(&d.grip_start.coords),
                fx::Vector3::of(&d.grip_end.coords),
            ],
            color: LEVER_COLOR,
            colors: [],
            indices: [],
        });
        vec![frame, leaf, lever]
    }
}

/// A deterministic file name for operator `operator` of population `population` in a trial:
/// `<population>-<operator, 3 digits>-<start pose>-<dc|dc-aa>.mcap` (characters other than
/// ASCII letters, digits and `-` become `_`).
pub fn trial_file_name(
    population: &str,
    operator: u64,
    method: Method,
    outcome: &TrialOutcome,
) -> String {
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    let method = match method {
        Method::Direct => "dc",
        Method::Assisted => "dc-aa",
    };
    format!(
        "{}-{operator:03}-{}-{method}.mcap",
        clean(population),
        clean(&outcome.start_pose)
    )
}

/// Writes the trial (driven by `method`) as MCAP to `path` (temporary file, then rename).
pub fn write_trial_mcap(
    path: &Path,
    setup: &TrialSetup,
    outcome: &TrialOutcome,
    method: Method,
) -> Result<RecordSummary, RecordError> {
    let (bytes, summary) = trial_mcap_bytes(&SceneModel::of(setup)?, outcome, method)?;
    crate::files::write_atomically(path, &bytes).map_err(|e| RecordError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(summary)
}

/// Counts and bounds of the messages written so far.
struct Channels {
    ids: [u16; TOPICS.len()],
    counts: [u64; TOPICS.len()],
    start_ns: Option<u64>,
    end_ns: u64,
}

impl Channels {
    fn write<W: std::io::Write + std::io::Seek, T: Serialize>(
        &mut self,
        writer: &mut mcap::Writer<W>,
        topic: usize,
        log_time: u64,
        message: &T,
        buffer: &mut Vec<u8>,
    ) -> Result<(), RecordError> {
        buffer.clear();
        serde_json::to_writer(&mut *buffer, message)?;
        writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: self.ids[topic],
                sequence: self.counts[topic] as u32,
                log_time,
                publish_time: log_time,
            },
            buffer,
        )?;
        self.counts[topic] += 1;
        self.start_ns.get_or_insert(log_time);
        self.end_ns = log_time;
        Ok(())
    }
}

/// The MCAP bytes of a trial (driven by `method`) recorded with
/// [`Recording::scene`](crate::runtime::Recording::scene), and what they hold.
pub fn trial_mcap_bytes(
    scene_model: &SceneModel,
    outcome: &TrialOutcome,
    method: Method,
) -> Result<(Vec<u8>, RecordSummary), RecordError> {
    let scene = outcome.scene.as_ref().ok_or(RecordError::NoScene)?;
    let history = &outcome.history;
    if scene.len() != history.len() {
        return Err(RecordError::SampleMismatch {
            scene: scene.len(),
            history: history.len(),
        });
    }
    let model = scene_model.model;
    if scene.nq() != model.nq() {
        return Err(RecordError::ConfigurationSize {
            scene: scene.nq(),
            model: model.nq(),
        });
    }
    let options = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .library(LIBRARY);
    let mut writer = options.create(Cursor::new(Vec::new()))?;
    let mut schema_ids = BTreeMap::new();
    let mut ids = [0u16; TOPICS.len()];
    for (i, (topic, schema)) in TOPICS.iter().enumerate() {
        let schema_id = match schema_ids.get(schema) {
            Some(&id) => id,
            None => {
                let text = fx::schema_text(schema).unwrap_or_default();
                let id = writer.add_schema(schema, "jsonschema", text.as_bytes())?;
                schema_ids.insert(*schema, id);
                id
            }
        };
        ids[i] = writer.add_channel(schema_id, topic, "json", &BTreeMap::new())?;
    }
    writer.write_metadata(&mcap::records::Metadata {
        name: "trial".into(),
        metadata: BTreeMap::from([
            ("start_pose".into(), outcome.start_pose.clone()),
            ("method".into(), method.name().to_string()),
            ("seed".into(), outcome.seed.to_string()),
            ("completed".into(), outcome.completed.to_string()),
            (
                "time_on_task_s".into(),
                format!("{}", outcome.time_on_task_s),
            ),
            ("time_limit_s".into(), format!("{}", outcome.time_limit_s)),
        ]),
    })?;
    let mut channels = Channels {
        ids,
        counts: [0; TOPICS.len()],
        start_ns: None,
        end_ns: 0,
    };
    let frames = |prefix: &str| -> Vec<String> {
        scene_model
            .bodies
            .iter()
            .map(|(name, _)| format!("{prefix}/{name}"))
            .collect()
    };
    let robot_frames = frames("robot");
    let yellow_frames = frames("ghost_yellow");
    let gray_frames = frames("ghost_gray");
    let mut data = crate::robot::Data::new(model);
    let mut q = DVector::zeros(model.nq());
    let mut buffer = Vec::with_capacity(64 * 1024);
    let mut gray_since: Option<usize> = None;
    let mut shown_splines: Option<usize> = None;
    let samples_per_loop = if history.len() >= 2 {
        (PREVIEW_LOOP_S / (history[1].time_s - history[0].time_s)).max(1.0)
    } else {
        1.0
    };
    for (i, h) in history.iter().enumerate() {
        let t = fx::log_time_ns(h.time_s);
        let ts = Time::from_ns(t);
        if i == 0 {
            for (topic, prefix, color) in [
                (ROBOT, "robot", ROBOT_COLOR),
                (YELLOW, "ghost_yellow", YELLOW_COLOR),
            ] {
                let update = SceneUpdate {
                    deletions: vec![],
                    entities: scene_model.robot_entities(prefix, color, ts),
                };
                channels.write(&mut writer, topic, t, &update, &mut buffer)?;
            }
            let update = SceneUpdate {
                deletions: vec![],
                entities: scene_model.door_entities(ts),
            };
            channels.write(&mut writer, DOOR, t, &update, &mut buffer)?;
        }
        let plan = scene.plan_at(i);
        let previewing = h.state == AssistState::Previewing && plan.is_some();
        let splines = plan.filter(|_| {
            matches!(
                h.state,
                AssistState::Previewing | AssistState::Executing | AssistState::Affordance
            )
        });

        let mut transforms = Vec::with_capacity(3 * robot_frames.len() + 2);
        let mut push_bodies = |q_now: &[f64], names: &[String], data: &mut crate::robot::Data| {
            q.as_mut_slice().copy_from_slice(q_now);
            crate::robot::forward_kinematics(model, data, &q);
            (0..names.len())
                .map(|k| data.o_m_i[k].to_isometry())
                .collect::<Vec<_>>()
        };
        let robot_poses = push_bodies(scene.robot_q(i), &robot_frames, &mut data);
        let yellow_poses = push_bodies(scene.ghost_q(i), &yellow_frames, &mut data);
        let gray_poses = match (previewing, plan) {
            (true, Some(p)) if scene.plan_samples(p) > 0 => {
                let since = *gray_since.get_or_insert(i);
                let n = scene.plan_samples(p);
                let phase = ((i - since) as f64 / samples_per_loop).fract();
                let k = ((phase * n as f64) as usize).min(n - 1);
                push_bodies(scene.plan_q(p, k), &gray_frames, &mut data)
            }
            _ => Vec::new(),
        };
        for (names, poses) in [
            (&robot_frames, &robot_poses),
            (&yellow_frames, &yellow_poses),
            (&gray_frames, &gray_poses),
        ] {
            for (name, pose) in names.iter().zip(poses) {
                transforms.push(FrameTransform::new(ts, WORLD, name, pose));
            }
        }
        let (leaf, handle) = scene.door_poses(i);
        transforms.push(FrameTransform::new(ts, WORLD, LEAF_FRAME, &leaf));
        transforms.push(FrameTransform::new(ts, WORLD, HANDLE_FRAME, &handle));
        channels.write(
            &mut writer,
            TF,
            t,
            &FrameTransforms { transforms },
            &mut buffer,
        )?;

        // The gray ghost: entities when it appears, deleted when it goes.
        let gray_shown = !gray_poses.is_empty();
        if gray_shown && gray_since == Some(i) {
            let update = SceneUpdate {
                deletions: vec![],
                entities: scene_model.robot_entities("ghost_gray", GRAY_COLOR, ts),
            };
            channels.write(&mut writer, GRAY, t, &update, &mut buffer)?;
        } else if !gray_shown && gray_since.is_some() {
            gray_since = None;
            channels.write(&mut writer, GRAY, t, &delete_all(ts), &mut buffer)?;
        }

        if splines != shown_splines {
            let update = match splines {
                Some(p) => SceneUpdate {
                    deletions: vec![],
                    entities: vec![
                        spline_entity(ts, "preview_palm", scene.plan_spline(p), SPLINE_COLOR),
                        spline_entity(ts, "reference", scene.plan_reference(p), REFERENCE_COLOR),
                    ],
                },
                None => delete_all(ts),
            };
            channels.write(&mut writer, SPLINES, t, &update, &mut buffer)?;
            shown_splines = splines;
        }

        let input = scene.input(i);
        channels.write(
            &mut writer,
            INPUT,
            t,
            &OperatorInputJson {
                time_s: h.time_s,
                hand: PoseJson::of(&input.hand),
                gripper: input.gripper,
                assist_pressed: input.assist_pressed,
                accept: input.accept,
                reject: input.reject,
                exit: input.exit,
                tilt: fx::r6(input.tilt),
            },
            &mut buffer,
        )?;
        let state = format!("{:?}", h.state);
        channels.write(
            &mut writer,
            STATE,
            t,
            &AssistanceStateJson {
                time_s: h.time_s,
                state: &state,
                gripper_closed: h.gripper_closed,
                preview_shown: splines.is_some(),
                palm_target: PoseJson::of(&h.palm_target),
                ghost_palm: PoseJson::of(&h.ghost_palm),
            },
            &mut buffer,
        )?;
    }
    writer.finish()?;
    let bytes = writer.into_inner().into_inner();
    let summary = RecordSummary {
        bytes: bytes.len() as u64,
        messages: channels.counts.iter().sum(),
        start_ns: channels.start_ns.unwrap_or(0),
        end_ns: channels.end_ns,
        topics: TOPICS
            .iter()
            .zip(channels.counts)
            .map(|((topic, schema), messages)| TopicSummary {
                topic: topic.to_string(),
                schema: schema.to_string(),
                schema_encoding: "jsonschema".into(),
                message_encoding: "json".into(),
                messages,
            })
            .collect(),
    };
    Ok((bytes, summary))
}

fn delete_all(ts: Time) -> SceneUpdate {
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: ts,
            kind: DELETE_ALL,
            id: String::new(),
        }],
        entities: vec![],
    }
}

/// A palm path as a line strip in `world`.
fn spline_entity(ts: Time, id: &str, path: &[Pose], color: Color) -> SceneEntity {
    let mut e = SceneEntity::new(ts, WORLD.into(), id.into());
    e.frame_locked = false;
    e.lines.push(LinePrimitive {
        kind: LINE_STRIP,
        pose: PoseJson::of(&Pose::identity()),
        thickness: 0.01,
        scale_invariant: false,
        points: path
            .iter()
            .map(|p| fx::Vector3::of(&p.translation.vector))
            .collect(),
        color,
        colors: [],
        indices: [],
    });
    e
}
