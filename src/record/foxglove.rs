//! The Foxglove message schemas the recording uses, as JSON (`foxglove.FrameTransforms`,
//! `foxglove.SceneUpdate`; field names from Foxglove's schema documentation), and the two
//! project topics (`teleassist.OperatorInput`, `teleassist.AssistanceState`).
//!
//! Foxglove recognizes a schema by its name and reads JSON messages by field name; the schema
//! text is a JSON Schema of the fields written here (not every optional field of Foxglove's
//! own), so that generic MCAP tools can show it. Numbers are rounded to 1e-6 (µm, µrad) before
//! printing, which keeps the messages short and the bytes deterministic.

use serde::Serialize;
use serde_json::{Value, json};

use crate::pose::Pose;

/// `sec`/`nsec` (a Foxglove `time` or `duration`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Time {
    pub sec: u32,
    pub nsec: u32,
}

impl Time {
    pub const ZERO: Time = Time { sec: 0, nsec: 0 };

    /// From nanoseconds (log time); seconds saturate at `u32::MAX`.
    pub fn from_ns(ns: u64) -> Time {
        Time {
            sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
            nsec: (ns % 1_000_000_000) as u32,
        }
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

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Vector3 {
    pub fn new(x: f64, y: f64, z: f64) -> Vector3 {
        Vector3 {
            x: r6(x),
            y: r6(y),
            z: r6(z),
        }
    }

    pub fn of(v: &nalgebra::Vector3<f64>) -> Vector3 {
        Vector3::new(v.x, v.y, v.z)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Quaternion {
    pub fn of(q: &nalgebra::UnitQuaternion<f64>) -> Quaternion {
        let [x, y, z, w] = crate::pose::quaternion_to_xyzw(q);
        Quaternion {
            x: r6(x),
            y: r6(y),
            z: r6(z),
            w: r6(w),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseJson {
    pub position: Vector3,
    pub orientation: Quaternion,
}

impl PoseJson {
    pub fn of(p: &Pose) -> PoseJson {
        PoseJson {
            position: Vector3::of(&p.translation.vector),
            orientation: Quaternion::of(&p.rotation),
        }
    }
}

/// RGBA in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

impl Color {
    pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
        Color { r, g, b, a }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransform<'a> {
    pub timestamp: Time,
    pub parent_frame_id: &'a str,
    pub child_frame_id: &'a str,
    pub translation: Vector3,
    pub rotation: Quaternion,
}

impl<'a> FrameTransform<'a> {
    pub fn new(timestamp: Time, parent: &'a str, child: &'a str, pose: &Pose) -> Self {
        FrameTransform {
            timestamp,
            parent_frame_id: parent,
            child_frame_id: child,
            translation: Vector3::of(&pose.translation.vector),
            rotation: Quaternion::of(&pose.rotation),
        }
    }
}

/// `foxglove.FrameTransforms`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransforms<'a> {
    pub transforms: Vec<FrameTransform<'a>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CubePrimitive {
    pub pose: PoseJson,
    pub size: Vector3,
    pub color: Color,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpherePrimitive {
    pub pose: PoseJson,
    pub size: Vector3,
    pub color: Color,
}

/// Axis along Z (as a URDF cylinder's); `size` is the bounding box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CylinderPrimitive {
    pub pose: PoseJson,
    pub size: Vector3,
    pub bottom_scale: f64,
    pub top_scale: f64,
    pub color: Color,
}

/// `type` 0: line strip.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePrimitive {
    #[serde(rename = "type")]
    pub kind: u8,
    pub pose: PoseJson,
    pub thickness: f64,
    pub scale_invariant: bool,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: [Color; 0],
    pub indices: [u32; 0],
}

pub const LINE_STRIP: u8 = 0;

/// A `foxglove.SceneEntity` with the primitive kinds the recording draws (the others empty).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    pub id: String,
    /// Zero: until replaced or deleted.
    pub lifetime: Time,
    pub frame_locked: bool,
    pub metadata: [(); 0],
    pub arrows: [(); 0],
    pub cubes: Vec<CubePrimitive>,
    pub spheres: Vec<SpherePrimitive>,
    pub cylinders: Vec<CylinderPrimitive>,
    pub lines: Vec<LinePrimitive>,
    pub triangles: [(); 0],
    pub texts: [(); 0],
    pub models: [(); 0],
}

impl SceneEntity {
    /// An empty entity in `frame_id`, following the frame.
    pub fn new(timestamp: Time, frame_id: String, id: String) -> SceneEntity {
        SceneEntity {
            timestamp,
            frame_id,
            id,
            lifetime: Time::ZERO,
            frame_locked: true,
            metadata: [],
            arrows: [],
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: [],
            texts: [],
            models: [],
        }
    }
}

/// `type` 1: every entity of the topic.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntityDeletion {
    pub timestamp: Time,
    #[serde(rename = "type")]
    pub kind: u8,
    pub id: String,
}

pub const DELETE_ALL: u8 = 1;

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneUpdate {
    pub deletions: Vec<SceneEntityDeletion>,
    pub entities: Vec<SceneEntity>,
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

fn time(title: &str) -> Value {
    object(
        title,
        json!({
            "sec": { "type": "integer", "minimum": 0 },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
        }),
    )
}

fn vector3() -> Value {
    object(
        "foxglove.Vector3",
        json!({ "x": number(), "y": number(), "z": number() }),
    )
}

fn point3() -> Value {
    object(
        "foxglove.Point3",
        json!({ "x": number(), "y": number(), "z": number() }),
    )
}

fn quaternion() -> Value {
    object(
        "foxglove.Quaternion",
        json!({ "x": number(), "y": number(), "z": number(), "w": number() }),
    )
}

fn pose() -> Value {
    object(
        "foxglove.Pose",
        json!({ "position": vector3(), "orientation": quaternion() }),
    )
}

fn color() -> Value {
    object(
        "foxglove.Color",
        json!({ "r": number(), "g": number(), "b": number(), "a": number() }),
    )
}

fn array(items: Value) -> Value {
    json!({ "type": "array", "items": items })
}

/// Arrays the recording leaves empty: any item.
fn unused_array() -> Value {
    json!({ "type": "array" })
}

fn frame_transforms_schema() -> Value {
    let transform = object(
        "foxglove.FrameTransform",
        json!({
            "timestamp": time("time"),
            "parent_frame_id": string(),
            "child_frame_id": string(),
            "translation": vector3(),
            "rotation": quaternion(),
        }),
    );
    let mut schema = object(FRAME_TRANSFORMS, json!({ "transforms": array(transform) }));
    schema["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
    schema
}

fn scene_update_schema() -> Value {
    let sized = |title: &str| {
        object(
            title,
            json!({ "pose": pose(), "size": vector3(), "color": color() }),
        )
    };
    let cylinder = object(
        "foxglove.CylinderPrimitive",
        json!({
            "pose": pose(),
            "size": vector3(),
            "bottom_scale": number(),
            "top_scale": number(),
            "color": color(),
        }),
    );
    let line = object(
        "foxglove.LinePrimitive",
        json!({
            "type": { "type": "integer", "enum": [0, 1, 2] },
            "pose": pose(),
            "thickness": number(),
            "scale_invariant": boolean(),
            "points": array(point3()),
            "color": color(),
            "colors": array(color()),
            "indices": array(json!({ "type": "integer", "minimum": 0 })),
        }),
    );
    let entity = object(
        "foxglove.SceneEntity",
        json!({
            "timestamp": time("time"),
            "frame_id": string(),
            "id": string(),
            "lifetime": time("duration"),
            "frame_locked": boolean(),
            "metadata": unused_array(),
            "arrows": unused_array(),
            "cubes": array(sized("foxglove.CubePrimitive")),
            "spheres": array(sized("foxglove.SpherePrimitive")),
            "cylinders": array(cylinder),
            "lines": array(line),
            "triangles": unused_array(),
            "texts": unused_array(),
            "models": unused_array(),
        }),
    );
    let deletion = object(
        "foxglove.SceneEntityDeletion",
        json!({
            "timestamp": time("time"),
            "type": { "type": "integer", "enum": [0, 1] },
            "id": string(),
        }),
    );
    let mut schema = object(
        SCENE_UPDATE,
        json!({ "deletions": array(deletion), "entities": array(entity) }),
    );
    schema["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
    schema
}

fn operator_input_schema() -> Value {
    let mut schema = object(
        OPERATOR_INPUT,
        json!({
            "time_s": number(),
            "hand": pose(),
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
            "palm_target": pose(),
            "ghost_palm": pose(),
        }),
    );
    schema["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
    schema
}

/// The JSON Schema text of schema `name` (one of the constants above).
pub fn schema_text(name: &str) -> Option<String> {
    let schema = match name {
        FRAME_TRANSFORMS => frame_transforms_schema(),
        SCENE_UPDATE => scene_update_schema(),
        OPERATOR_INPUT => operator_input_schema(),
        ASSISTANCE_STATE => assistance_state_schema(),
        _ => return None,
    };
    // serde_json's maps are sorted (no preserve_order feature): the text is deterministic.
    Some(schema.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_keeps_micrometres_and_drops_negative_zero() {
        assert_eq!(r6(0.123_456_789), 0.123_457);
        assert_eq!(r6(-1e-9).to_string(), "0");
        assert_eq!(
            Time::from_ns(1_020_000_000),
            Time {
                sec: 1,
                nsec: 20_000_000
            }
        );
    }

    #[test]
    fn every_schema_is_an_object_schema_titled_by_its_name() {
        for name in [
            FRAME_TRANSFORMS,
            SCENE_UPDATE,
            OPERATOR_INPUT,
            ASSISTANCE_STATE,
        ] {
            let text = schema_text(name).expect("known schema");
            let v: Value = serde_json::from_str(&text).expect("JSON");
            assert_eq!(v["title"], name);
            assert_eq!(v["type"], "object");
        }
        assert!(schema_text("foxglove.Nope").is_none());
    }

    #[test]
    fn an_entity_serializes_with_foxglove_field_names() {
        let e = SceneEntity::new(Time::ZERO, "world".into(), "a".into());
        let v = serde_json::to_value(SceneUpdate {
            deletions: vec![],
            entities: vec![e],
        })
        .expect("JSON");
        let keys: Vec<&str> = v["entities"][0]
            .as_object()
            .expect("object")
            .keys()
            .map(String::as_str)
            .collect();
        for k in [
            "timestamp",
            "frame_id",
            "id",
            "lifetime",
            "frame_locked",
            "metadata",
            "cubes",
            "spheres",
            "cylinders",
            "lines",
        ] {
            assert!(keys.contains(&k), "{k} missing from {keys:?}");
        }
    }
}
