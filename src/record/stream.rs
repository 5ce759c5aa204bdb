//! [`SceneStream`]: the one place that turns a trial's samples into messages, logged sample by
//! sample on a Foxglove [`Context`] whose sinks take them: the MCAP writer of a recording
//! ([`super::write`]) and the WebSocket server of a live view ([`super::live`]).
//!
//! Topics, log time = simulated time of the history sample:
//!
//! | topic | schema (encoding) | messages |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` (protobuf) | one per sample: robot, yellow ghost (and gray ghost while previewing) bodies, door leaf and handle in `world` |
//! | `/robot` | `foxglove.SceneUpdate` (protobuf) | one at the start: a body entity per link shape, in `robot/<body>` |
//! | `/ghost/yellow` | `foxglove.SceneUpdate` (protobuf) | one at the start: the IK ghost, in `ghost_yellow/<body>` |
//! | `/ghost/gray` | `foxglove.SceneUpdate` (protobuf) | on each show (entities) and hide (delete all) of the preview ghost |
//! | `/door` | `foxglove.SceneUpdate` (protobuf) | one at the start: jambs and head in `world`, leaf in `door/leaf`, lever in `door/handle` |
//! | `/splines` | `foxglove.SceneUpdate` (protobuf) | on each change of the shown preview: its palm spline and reference; delete all when hidden |
//! | `/operator/input` | `teleassist.OperatorInput` (JSON) | one per sample |
//! | `/assistance/state` | `teleassist.AssistanceState` (JSON) | one per sample |
//!
//! The preview ghost replays its joint trajectory in a loop of [`PREVIEW_LOOP_S`] while the
//! interface is in `Previewing`; the splines are shown in `Previewing`, `Executing` and
//! `Affordance`.

use std::sync::{Arc, Mutex};

use foxglove::messages::{
    CubePrimitive, CylinderPrimitive, FrameTransforms, LinePrimitive, SceneEntity, SceneUpdate,
    SpherePrimitive, line_primitive,
};
use foxglove::{Context, Encode, PartialMetadata, RawChannel, Schema};
use nalgebra::DVector;
use serde::Serialize;

use super::foxglove::{
    self as fx, ASSISTANCE_STATE, AssistanceStateJson, FRAME_TRANSFORMS, OPERATOR_INPUT,
    OperatorInputJson, PoseJson, SCENE_UPDATE,
};
use super::scene::{RecordError, SceneModel, Shape, TopicSummary};
use crate::assist::AssistState;
use crate::pose::Pose;
use crate::robot::Data;
use crate::runtime::{SceneTrack, TrialSample};

/// Seconds over which the gray ghost replays its preview once.
pub const PREVIEW_LOOP_S: f64 = 2.0;

/// Topics in channel order, with their schema.
pub const TOPICS: [(&str, &str); 8] = [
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

/// Topics whose last message stands for the scene until the next one (the scene entities): a
/// live viewer that subscribes late is sent the last one ([`Latch`]).
pub const LATCHED: [usize; 5] = [ROBOT, YELLOW, GRAY, DOOR, SPLINES];

const WORLD: &str = "world";
const LEAF_FRAME: &str = "door/leaf";
const HANDLE_FRAME: &str = "door/handle";

const ROBOT_COLOR: [f64; 4] = [0.62, 0.66, 0.72, 1.0];
const YELLOW_COLOR: [f64; 4] = [1.0, 0.84, 0.1, 0.4];
const GRAY_COLOR: [f64; 4] = [0.5, 0.5, 0.5, 0.4];
const LEAF_COLOR: [f64; 4] = [0.55, 0.38, 0.22, 1.0];
const FRAME_COLOR: [f64; 4] = [0.85, 0.85, 0.8, 1.0];
const LEVER_COLOR: [f64; 4] = [0.2, 0.2, 0.2, 1.0];
const SPLINE_COLOR: [f64; 4] = [0.1, 0.8, 1.0, 1.0];
const REFERENCE_COLOR: [f64; 4] = [1.0, 0.2, 0.8, 1.0];

fn color([r, g, b, a]: [f64; 4]) -> Option<foxglove::messages::Color> {
    Some(fx::color(r, g, b, a))
}

/// The last message of each [`LATCHED`] topic and its log time, shared with a live server's
/// subscription callback.
pub type Latch = Mutex<[Option<(Vec<u8>, u64)>; TOPICS.len()]>;

/// Logs a trial's samples, in order, on the channels of a [`Context`] (module docs).
pub struct SceneStream<'a> {
    scene_model: &'a SceneModel<'a>,
    channels: Vec<Arc<RawChannel>>,
    counts: [u64; TOPICS.len()],
    start_ns: Option<u64>,
    end_ns: u64,
    /// Frame names of the robot's, the yellow and the gray ghost's bodies.
    frames: [Vec<String>; 3],
    data: Data,
    q: DVector<f64>,
    /// Encoding buffer, reused.
    buffer: Vec<u8>,
    /// The sample since which the gray ghost is shown.
    gray_since: Option<usize>,
    /// The plan whose splines are shown.
    shown_splines: Option<usize>,
    latch: Option<Arc<Latch>>,
}

impl<'a> SceneStream<'a> {
    /// The channels of the recording on `context`, in [`TOPICS`] order.
    pub fn new(
        context: &Arc<Context>,
        scene_model: &'a SceneModel<'a>,
    ) -> Result<SceneStream<'a>, RecordError> {
        let channels = TOPICS
            .iter()
            .map(|&(topic, schema)| {
                let (schema, encoding) = match schema {
                    FRAME_TRANSFORMS => (
                        FrameTransforms::get_schema(),
                        FrameTransforms::get_message_encoding(),
                    ),
                    SCENE_UPDATE => (
                        SceneUpdate::get_schema(),
                        SceneUpdate::get_message_encoding(),
                    ),
                    own => (
                        fx::schema_text(own)
                            .map(|text| Schema::new(own, "jsonschema", text.into_bytes())),
                        "json".to_string(),
                    ),
                };
                context
                    .channel_builder(topic)
                    .schema(schema)
                    .message_encoding(encoding)
                    .build_raw()
            })
            .collect::<Result<Vec<_>, _>>()?;
        let frames = |prefix: &str| -> Vec<String> {
            scene_model
                .bodies
                .iter()
                .map(|(name, _)| format!("{prefix}/{name}"))
                .collect()
        };
        let model = scene_model.model;
        Ok(SceneStream {
            scene_model,
            channels,
            counts: [0; TOPICS.len()],
            start_ns: None,
            end_ns: 0,
            frames: [
                frames("robot"),
                frames("ghost_yellow"),
                frames("ghost_gray"),
            ],
            data: Data::new(model),
            q: DVector::zeros(model.nq()),
            buffer: Vec::with_capacity(64 * 1024),
            gray_since: None,
            shown_splines: None,
            latch: None,
        })
    }

    /// Keeps the last message of each [`LATCHED`] topic in `latch` from now on.
    pub fn latch_into(&mut self, latch: Arc<Latch>) {
        self.latch = Some(latch);
    }

    /// Messages logged so far, per topic in [`TOPICS`] order.
    pub fn counts(&self) -> [u64; TOPICS.len()] {
        self.counts
    }

    /// What was logged, per topic.
    pub fn topics(&self) -> Vec<TopicSummary> {
        TOPICS
            .iter()
            .zip(self.counts)
            .map(|((topic, schema), messages)| {
                let own = fx::schema_text(schema).is_some();
                TopicSummary {
                    topic: topic.to_string(),
                    schema: schema.to_string(),
                    schema_encoding: if own { "jsonschema" } else { "protobuf" }.into(),
                    message_encoding: if own { "json" } else { "protobuf" }.into(),
                    messages,
                }
            })
            .collect()
    }

    /// Log time of the first and last message, ns.
    pub fn time_range_ns(&self) -> (u64, u64) {
        (self.start_ns.unwrap_or(0), self.end_ns)
    }

    /// Logs the encoded `buffer` on `topic`.
    fn log(&mut self, topic: usize, log_time: u64) {
        if let Some(latch) = &self.latch
            && LATCHED.contains(&topic)
        {
            // Stored before it is logged: a viewer subscribing in between gets it twice
            // rather than never.
            let mut last = latch.lock().unwrap_or_else(|e| e.into_inner());
            last[topic] = Some((self.buffer.clone(), log_time));
        }
        self.channels[topic].log_with_meta(
            &self.buffer,
            PartialMetadata {
                log_time: Some(log_time),
            },
        );
        self.counts[topic] += 1;
        self.start_ns.get_or_insert(log_time);
        self.end_ns = log_time;
    }

    fn log_protobuf<T: Encode>(&mut self, topic: usize, log_time: u64, message: &T) {
        self.buffer.clear();
        // A Vec grows as needed: encoding into it cannot run out of room.
        let _ = message.encode(&mut self.buffer);
        self.log(topic, log_time);
    }

    fn log_json<T: Serialize>(
        &mut self,
        topic: usize,
        log_time: u64,
        message: &T,
    ) -> Result<(), RecordError> {
        self.buffer.clear();
        serde_json::to_writer(&mut self.buffer, message)?;
        self.log(topic, log_time);
        Ok(())
    }

    /// World poses of every body at configuration `q_now`.
    fn body_poses(&mut self, q_now: &[f64]) -> Vec<Pose> {
        self.q.as_mut_slice().copy_from_slice(q_now);
        let model = self.scene_model.model;
        crate::robot::forward_kinematics(model, &mut self.data, &self.q);
        (0..self.frames[0].len())
            .map(|k| self.data.o_m_i[k].to_isometry())
            .collect()
    }

    /// Logs sample `i` of `history` and `scene` (the samples before it logged already).
    pub fn emit(
        &mut self,
        i: usize,
        history: &[TrialSample],
        scene: &SceneTrack,
    ) -> Result<(), RecordError> {
        if scene.len() != history.len() || i >= history.len() {
            return Err(RecordError::SampleMismatch {
                scene: scene.len(),
                history: history.len(),
            });
        }
        if scene.nq() != self.scene_model.model.nq() {
            return Err(RecordError::ConfigurationSize {
                scene: scene.nq(),
                model: self.scene_model.model.nq(),
            });
        }
        let h = &history[i];
        let t = fx::log_time_ns(h.time_s);
        if i == 0 {
            for (topic, prefix, c) in [
                (ROBOT, "robot", ROBOT_COLOR),
                (YELLOW, "ghost_yellow", YELLOW_COLOR),
            ] {
                let update = SceneUpdate {
                    deletions: vec![],
                    entities: self.scene_model.robot_entities(prefix, c, t),
                };
                self.log_protobuf(topic, t, &update);
            }
            let update = SceneUpdate {
                deletions: vec![],
                entities: self.scene_model.door_entities(t),
            };
            self.log_protobuf(DOOR, t, &update);
        }
        let plan = scene.plan_at(i);
        let previewing = h.state == AssistState::Previewing && plan.is_some();
        let splines = plan.filter(|_| {
            matches!(
                h.state,
                AssistState::Previewing | AssistState::Executing | AssistState::Affordance
            )
        });

        let robot_poses = self.body_poses(scene.robot_q(i));
        let yellow_poses = self.body_poses(scene.ghost_q(i));
        let gray_poses = match (previewing, plan) {
            (true, Some(p)) if scene.plan_samples(p) > 0 => {
                let since = *self.gray_since.get_or_insert(i);
                let period_s = if i >= 1 {
                    history[1].time_s - history[0].time_s
                } else {
                    PREVIEW_LOOP_S
                };
                let samples_per_loop = (PREVIEW_LOOP_S / period_s).max(1.0);
                let n = scene.plan_samples(p);
                let phase = ((i - since) as f64 / samples_per_loop).fract();
                let k = ((phase * n as f64) as usize).min(n - 1);
                self.body_poses(scene.plan_q(p, k))
            }
            _ => Vec::new(),
        };
        let mut transforms = Vec::with_capacity(3 * robot_poses.len() + 2);
        for (names, poses) in self
            .frames
            .iter()
            .zip([&robot_poses, &yellow_poses, &gray_poses])
        {
            for (name, pose) in names.iter().zip(poses) {
                transforms.push(fx::frame_transform(t, WORLD, name, pose));
            }
        }
        let (leaf, handle) = scene.door_poses(i);
        transforms.push(fx::frame_transform(t, WORLD, LEAF_FRAME, &leaf));
        transforms.push(fx::frame_transform(t, WORLD, HANDLE_FRAME, &handle));
        self.log_protobuf(TF, t, &FrameTransforms { transforms });

        // The gray ghost: entities when it appears, deleted when it goes.
        let gray_shown = !gray_poses.is_empty();
        if gray_shown && self.gray_since == Some(i) {
            let update = SceneUpdate {
                deletions: vec![],
                entities: self.scene_model.robot_entities("ghost_gray", GRAY_COLOR, t),
            };
            self.log_protobuf(GRAY, t, &update);
        } else if !gray_shown && self.gray_since.is_some() {
            self.gray_since = None;
            self.log_protobuf(GRAY, t, &fx::delete_all(t));
        }

        if splines != self.shown_splines {
            let update = match splines {
                Some(p) => SceneUpdate {
                    deletions: vec![],
                    entities: vec![
                        spline_entity(t, "preview_palm", scene.plan_spline(p), SPLINE_COLOR),
                        spline_entity(t, "reference", scene.plan_reference(p), REFERENCE_COLOR),
                    ],
                },
                None => fx::delete_all(t),
            };
            self.log_protobuf(SPLINES, t, &update);
            self.shown_splines = splines;
        }

        let input = scene.input(i);
        self.log_json(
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
        )?;
        let state = format!("{:?}", h.state);
        self.log_json(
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
        )
    }
}

impl SceneModel<'_> {
    /// One entity per body with shapes, in `<prefix>/<body>`.
    fn robot_entities(&self, prefix: &str, c: [f64; 4], ns: u64) -> Vec<SceneEntity> {
        self.bodies
            .iter()
            .filter(|(_, shapes)| !shapes.is_empty())
            .map(|(name, shapes)| {
                let mut e = fx::scene_entity(ns, &format!("{prefix}/{name}"), name);
                for shape in shapes {
                    match *shape {
                        Shape::Cube { pose, size } => e.cubes.push(CubePrimitive {
                            pose: Some(fx::pose(&pose)),
                            size: Some(fx::vector3(&size)),
                            color: color(c),
                        }),
                        Shape::Sphere { pose, radius } => {
                            let d = 2.0 * radius;
                            e.spheres.push(SpherePrimitive {
                                pose: Some(fx::pose(&pose)),
                                size: Some(fx::vector3(&nalgebra::Vector3::new(d, d, d))),
                                color: color(c),
                            })
                        }
                        Shape::Cylinder {
                            pose,
                            radius,
                            length,
                        } => e.cylinders.push(CylinderPrimitive {
                            pose: Some(fx::pose(&pose)),
                            size: Some(fx::vector3(&nalgebra::Vector3::new(
                                2.0 * radius,
                                2.0 * radius,
                                length,
                            ))),
                            bottom_scale: 1.0,
                            top_scale: 1.0,
                            color: color(c),
                        }),
                    }
                }
                e
            })
            .collect()
    }

    fn door_entities(&self, ns: u64) -> Vec<SceneEntity> {
        let d = &self.door;
        let mut frame = fx::scene_entity(ns, WORLD, "frame");
        frame.frame_locked = false;
        for (pose, half) in &d.frame_boxes {
            frame.cubes.push(CubePrimitive {
                pose: Some(fx::pose(&(d.door_pose * pose))),
                size: Some(fx::vector3(&(2.0 * half))),
                color: color(FRAME_COLOR),
            });
        }
        let mut leaf = fx::scene_entity(ns, LEAF_FRAME, "leaf");
        leaf.cubes.push(CubePrimitive {
            pose: Some(fx::pose(&Pose::translation(
                0.0,
                0.0,
                d.leaf_half_extents.z,
            ))),
            size: Some(fx::vector3(&(2.0 * d.leaf_half_extents))),
            color: color(LEAF_COLOR),
        });
        let mut lever = fx::scene_entity(ns, HANDLE_FRAME, "lever");
        lever.lines.push(line_strip(
            0.02,
            [
                nalgebra::Vector3::zeros(),
                d.grip_start.coords,
                d.grip_end.coords,
            ]
            .iter(),
            LEVER_COLOR,
        ));
        vec![frame, leaf, lever]
    }
}

fn line_strip<'p>(
    thickness: f64,
    points: impl Iterator<Item = &'p nalgebra::Vector3<f64>>,
    c: [f64; 4],
) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(fx::pose(&Pose::identity())),
        thickness,
        scale_invariant: false,
        points: points.map(fx::point3).collect(),
        color: color(c),
        colors: vec![],
        indices: vec![],
    }
}

/// A palm path as a line strip in `world`.
fn spline_entity(ns: u64, id: &str, path: &[Pose], c: [f64; 4]) -> SceneEntity {
    let mut e = fx::scene_entity(ns, WORLD, id);
    e.frame_locked = false;
    e.lines.push(line_strip(
        0.01,
        path.iter().map(|p| &p.translation.vector),
        c,
    ));
    e
}
