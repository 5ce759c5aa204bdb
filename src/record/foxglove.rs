//! The messages of a recording: Foxglove's well-known schemas as the SDK's typed (protobuf)
//! messages, built from our poses and colours here, and the two project topics
//! (`teleassist.OperatorInput`, `teleassist.AssistanceState`) as JSON with a JSON Schema of
//! ours.
//!
//! The project topics stay JSON: they are ours, small, read by people and scripts more than by
//! Foxglove's panels (its Raw Messages and Plot panels read JSON by field name). Their numbers
//! are rounded to 1e-6 (µm, µrad) before printing, which keeps them short and the bytes
//! deterministic; the protobuf messages carry the full doubles.

use foxglove::messages as fx;
use serde::Serialize;
use serde_json::{Value, json};

use crate::pose::Pose;

/// Simulated nanoseconds as a Foxglove timestamp; seconds saturate at `u32::MAX`.
pub fn timestamp(ns: u64) -> fx::Timestamp {
    fx::Timestamp::new(
        u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
        (ns % 1_000_000_000) as u32,
    )
}

pub fn vector3(v: &nalgebra::Vector3<f64>) -> fx::Vector3 {
    fx::Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

pub fn point3(v: &nalgebra::Vector3<f64>) -> fx::Point3 {
    fx::Point3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

pub fn quaternion(q: &nalgebra::UnitQuaternion<f64>) -> fx::Quaternion {
    let [x, y, z, w] = crate::pose::quaternion_to_xyzw(q);
    fx::Quaternion { x, y, z, w }
}

pub fn pose(p: &Pose) -> fx::Pose {
    fx::Pose {
        position: Some(vector3(&p.translation.vector)),
        orientation: Some(quaternion(&p.rotation)),
    }
}

pub const fn color(r: f64, g: f64, b: f64, a: f64) -> fx::Color {
    fx::Color { r, g, b, a }
}

/// The transform of `child` in `parent` at `ns`.
pub fn frame_transform(ns: u64, parent: &str, child: &str, p: &Pose) -> fx::FrameTransform {
    fx::FrameTransform {
        timestamp: Some(timestamp(ns)),
        parent_frame_id: parent.to_string(),
        child_frame_id: child.to_string(),
        translation: Some(vector3(&p.translation.vector)),
        rotation: Some(quaternion(&p.rotation)),
    }
}

/// An entity without primitives, locked to its frame, that lives until replaced or deleted.
pub fn scene_entity(ns: u64, frame_id: &str, id: &str) -> fx::SceneEntity {
    fx::SceneEntity {
        timestamp: Some(timestamp(ns)),
        frame_id: frame_id.to_string(),
        id: id.to_string(),
        frame_locked: true,
        ..Default::default()
    }
}

/// A scene update that deletes every entity of its topic.
pub fn delete_all(ns: u64) -> fx::SceneUpdate {
    fx::SceneUpdate {
        deletions: vec![fx::SceneEntityDeletion {
            timestamp: Some(timestamp(ns)),
            r#type: fx::scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities: vec![],
    }
}

/// Simulated seconds as log time, ns.
pub fn log_time_ns(time_s: f64) -> u64 {
    (time_s.max(0.0) * 1e9).round() as u64
}

/// Rounds to 1e-6 (module documentation); `-0.0` prints as `0.0`.
pub fn r6(x: f64) -> f64 {
    let r = (x * 1e6).round() / 1e6;
    if r == 0.0 { 0.0 } else { r }
}

/// A vector of a project topic (JSON).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Vector3Json {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Vector3Json {
    pub fn new(x: f64, y: f64, z: f64) -> Vector3Json {
        Vector3Json {
            x: r6(x),
            y: r6(y),
            z: r6(z),
        }
    }

    pub fn of(v: &nalgebra::Vector3<f64>) -> Vector3Json {
        Vector3Json::new(v.x, v.y, v.z)
    }
}

/// A rotation of a project topic (JSON), `x, y, z, w`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuaternionJson {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl QuaternionJson {
    pub fn of(q: &nalgebra::UnitQuaternion<f64>) -> QuaternionJson {
        let [x, y, z, w] = crate::pose::quaternion_to_xyzw(q);
        QuaternionJson {
            x: r6(x),
            y: r6(y),
            z: r6(z),
            w: r6(w),
        }
    }
}

/// A pose of a project topic (JSON).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseJson {
    pub position: Vector3Json,
    pub orientation: QuaternionJson,
}

impl PoseJson {
    pub fn of(p: &Pose) -> PoseJson {
        PoseJson {
            position: Vector3Json::of(&p.translation.vector),
            orientation: QuaternionJson::of(&p.rotation),
        }
    }
}

/// `teleassist.OperatorInput`: the operator's controller as the assistance received it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OperatorInputJson {
    pub time_s: f64,
    pub hand: PoseJson,
    /// `"open"`, `"close"` or null.
    pub gripper: Option<crate::assist::GripperAction>,
    pub assist_pressed: bool,
    pub accept: bool,
    pub reject: bool,
    pub exit: bool,
    pub tilt: f64,
}

/// `teleassist.AssistanceState`: the interface state and what the assistance commanded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AssistanceStateJson<'a> {
    pub time_s: f64,
    pub state: &'a str,
    pub gripper_closed: bool,
    /// The gray ghost and splines are shown.
    pub preview_shown: bool,
    pub palm_target: PoseJson,
    /// The yellow ghost's palm (the IK solution).
    pub ghost_palm: PoseJson,
}

pub const FRAME_TRANSFORMS: &str = "foxglove.FrameTransforms";
pub const SCENE_UPDATE: &str = "foxglove.SceneUpdate";
pub const OPERATOR_INPUT: &str = "teleassist.OperatorInput";
pub const ASSISTANCE_STATE: &str = "teleassist.AssistanceState";

fn number() -> Value {
    json!({ "type": "number" })
}

fn boolean() -> Value {
    json!({ "type": "boolean" })
}

fn string() -> Value {
    json!({ "type": "string" })
}

fn object(title: &str, properties: Value) -> Value {
    let required: Vec<String> = properties
        .as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default();
    json!({
        "title": title,
        "type": "object",
        "properties": properties,
        "required": required,
    })
}

fn vector3_schema() -> Value {
    object(
        "Vector3",
        json!({ "x": number(), "y": number(), "z": number() }),
    )
}

fn quaternion_schema() -> Value {
    object(
        "Quaternion",
        json!({ "x": number(), "y": number(), "z": number(), "w": number() }),
    )
}

fn pose_schema() -> Value {
    object(
        "foxglove.Pose",
        json!({ "position": vector3_schema(), "orientation": quaternion_schema() }),
    )
}

fn operator_input_schema() -> Value {
    let mut schema = object(
        OPERATOR_INPUT,
        json!({
            "time_s": number(),
            "hand": pose_schema(),
            "gripper": { "enum": ["open", "close", null] },
            "assist_pressed": boolean(),
            "accept": boolean(),
            "reject": boolean(),
            "exit": boolean(),
            "tilt": { "type": "number", "minimum": 0, "maximum": 1 },
        }),
    );
    schema["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
    schema
}

fn assistance_state_schema() -> Value {
    let mut schema = object(
        ASSISTANCE_STATE,
        json!({
            "time_s": number(),
            "state": string(),
            "gripper_closed": boolean(),
            "preview_shown": boolean(),
            "palm_target": pose_schema(),
            "ghost_palm": pose_schema(),
        }),
    );
    schema["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
    schema
}

/// The JSON Schema text of a project topic's schema `name` ([`OPERATOR_INPUT`],
/// [`ASSISTANCE_STATE`]).
pub fn schema_text(name: &str) -> Option<String> {
    let schema = match name {
        OPERATOR_INPUT => operator_input_schema(),
        ASSISTANCE_STATE => assistance_state_schema(),
        _ => return None,
    };
    // serde_json's maps are sorted (no preserve_order feature): the text is deterministic.
    Some(schema.to_string())
}

#[cfg(test)]
mod tests {
    use foxglove::Encode;

    use super::*;

    #[test]
    fn rounding_keeps_micrometres_and_drops_negative_zero() {
        assert_eq!(r6(0.123_456_789), 0.123_457);
        assert_eq!(r6(-1e-9).to_string(), "0");
        let t = timestamp(1_020_000_000);
        assert_eq!((t.sec(), t.nsec()), (1, 20_000_000));
    }

    #[test]
    fn project_schemas_are_object_schemas_titled_by_their_names() {
        for name in [OPERATOR_INPUT, ASSISTANCE_STATE] {
            let text = schema_text(name).expect("known schema");
            let v: Value = serde_json::from_str(&text).expect("JSON");
            assert_eq!(v["title"], name);
            assert_eq!(v["type"], "object");
        }
        assert!(schema_text(SCENE_UPDATE).is_none(), "the SDK's schema");
    }

    #[test]
    fn the_sdk_names_its_schemas_as_foxglove_does() {
        let tf = fx::FrameTransforms::get_schema().expect("schema");
        assert_eq!(tf.name, FRAME_TRANSFORMS);
        assert_eq!(tf.encoding, "protobuf");
        let scene = fx::SceneUpdate::get_schema().expect("schema");
        assert_eq!(scene.name, SCENE_UPDATE);
        assert_eq!(fx::SceneUpdate::get_message_encoding(), "protobuf");
    }
}
