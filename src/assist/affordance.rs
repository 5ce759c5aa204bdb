//! Affordance templates (paper §II-F; DESIGN §5.3): object-centric sequences of end-effector
//! waypoints, stored as TOML files in `scenarios/affordances/` and placed in the world through
//! the estimated object pose at run time.
//!
//! # Frames of a waypoint
//!
//! A waypoint is a pose offset in one of two frames of the object:
//!
//! - `frame = "grasp"`: the object's nominal grasp frame on the lever (X along the lever from
//!   its spindle to its end, Z pointing down onto the bar; see [`DoorKinematics`]), **carried
//!   by the door's joints**: first the lever turned by `handle_turn_fraction` of its range,
//!   then the leaf opened by `leaf_opening_rad`. "Grasp, turn the handle, push the leaf along
//!   its arc" is then three waypoints with offset identity and growing joint values, and the
//!   same template fits every door of its kind whatever its width or handle height.
//! - `frame = "object"`: the door frame itself (origin on the floor at the closed leaf's centre,
//!   X toward the approach side; see [`crate::scenario::schema`]).
//!
//! The world pose is `T_world_object · T_object_frame(θ_leaf, θ_handle) · T_frame_waypoint`,
//! with `T_world_object` the perception estimate (or the operator's override), never ground
//! truth.
//!
//! # File format
//!
//! ```toml
//! name = "push-lever-door"
//! opening = "push"            # the door swing it is for: push | pull
//!
//! [[waypoints]]
//! name = "pre-grasp"
//! frame = "grasp"             # grasp | object
//! position_m = [0.0, 0.0, -0.10]
//! orientation_xyzw = [0.0, 0.0, 0.0, 1.0]
//! duration_s = 1.0            # time to reach this waypoint from the previous one
//! gripper = "open"            # optional: open | close, once the waypoint is reached
//! handle_turn_fraction = 0.0  # optional, in [0, 1] of the handle range
//! leaf_opening_rad = 0.0      # optional, ≥ 0
//! ```

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::files::write_atomically;
use crate::pose::{Pose, quaternion_from_xyzw, quaternion_to_xyzw};
use crate::scenario::Opening;
use crate::scenario::load::{FileError, Validator, toml_problem};
use crate::scenario::{Problem, ranges};

/// What the gripper does once a waypoint is reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperAction {
    Open,
    Close,
}

/// The frame a waypoint's offset is expressed in (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WaypointFrame {
    Grasp,
    Object,
}

/// One waypoint as written in a file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointFile {
    name: String,
    frame: WaypointFrame,
    position_m: [f64; 3],
    orientation_xyzw: [f64; 4],
    duration_s: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gripper: Option<GripperAction>,
    #[serde(default, skip_serializing_if = "is_zero")]
    handle_turn_fraction: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    leaf_opening_rad: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// A template file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TemplateFile {
    name: String,
    opening: Opening,
    waypoints: Vec<WaypointFile>,
}

/// A validated waypoint.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    pub name: String,
    pub frame: WaypointFrame,
    /// `T_frame_waypoint`.
    pub offset: Pose,
    /// Time to reach it from the previous waypoint (the first: from the blend's end), s.
    pub duration_s: f64,
    pub gripper: Option<GripperAction>,
    /// Lever turn carrying a `grasp` waypoint, fraction of the handle range.
    pub handle_turn_fraction: f64,
    /// Leaf opening carrying a `grasp` waypoint, rad.
    pub leaf_opening_rad: f64,
}

/// A validated affordance template.
#[derive(Debug, Clone, PartialEq)]
pub struct AffordanceTemplate {
    pub name: String,
    /// The door swing the template is written for.
    pub opening: Opening,
    pub waypoints: Vec<Waypoint>,
}

/// A template file that cannot be used.
pub type TemplateError = FileError;

/// Reads and validates a template file.
pub fn load_template(path: &Path) -> Result<AffordanceTemplate, TemplateError> {
    load_template_with_warnings(path).map(|(template, _)| template)
}

/// [`load_template`], with the quantities outside their plausible range
/// ([`crate::scenario::ranges::TEMPLATE_RANGES`]) as warnings.
pub fn load_template_with_warnings(
    path: &Path,
) -> Result<(AffordanceTemplate, Vec<Problem>), TemplateError> {
    let text = std::fs::read_to_string(path).map_err(|source| FileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_template_with_warnings(&text, path)
}

/// Parses and validates template text; `path` names the file in errors.
pub fn parse_template(text: &str, path: &Path) -> Result<AffordanceTemplate, TemplateError> {
    parse_template_with_warnings(text, path).map(|(template, _)| template)
}

/// [`parse_template`], with the warnings of [`load_template_with_warnings`].
pub fn parse_template_with_warnings(
    text: &str,
    path: &Path,
) -> Result<(AffordanceTemplate, Vec<Problem>), TemplateError> {
    let invalid = |problems| FileError::Invalid {
        path: path.to_path_buf(),
        problems,
    };
    let file: TemplateFile =
        toml::from_str(text).map_err(|e| invalid(vec![toml_problem(text, &e)]))?;
    let mut v = Validator::default();
    if file.name.trim().is_empty() {
        v.fail("name", "a non-empty name");
    }
    if file.waypoints.is_empty() {
        v.fail("waypoints", "at least one waypoint");
    }
    let mut waypoints = Vec::with_capacity(file.waypoints.len());
    for (i, w) in file.waypoints.iter().enumerate() {
        let field = format!("waypoints[{i}]");
        if w.name.trim().is_empty() {
            v.fail(format!("{field}.name"), "a non-empty name");
        }
        if v.finite_all(format!("{field}.position_m"), &w.position_m) {
            let [x, y, z] = w.position_m;
            v.physical_of(
                format!("{field}.position_m"),
                "its distance from the frame",
                (x * x + y * y + z * z).sqrt(),
                &ranges::WAYPOINT_OFFSET,
            );
        }
        let rotation = match quaternion_from_xyzw(w.orientation_xyzw) {
            Ok(q) => q,
            Err(e) => {
                v.fail(
                    format!("{field}.orientation_xyzw"),
                    format!("a unit quaternion [x, y, z, w]: {e}"),
                );
                UnitQuaternion::identity()
            }
        };
        v.positive_physical(
            format!("{field}.duration_s"),
            w.duration_s,
            &ranges::WAYPOINT_DURATION,
        );
        if !(0.0..=1.0).contains(&w.handle_turn_fraction) {
            v.fail(
                format!("{field}.handle_turn_fraction"),
                format!("{} is outside [0, 1]", w.handle_turn_fraction),
            );
        }
        if v.non_negative(format!("{field}.leaf_opening_rad"), w.leaf_opening_rad) {
            if w.leaf_opening_rad >= std::f64::consts::PI {
                v.fail(
                    format!("{field}.leaf_opening_rad"),
                    format!("{} is not below π", w.leaf_opening_rad),
                );
            } else {
                v.physical(
                    format!("{field}.leaf_opening_rad"),
                    w.leaf_opening_rad,
                    &ranges::WAYPOINT_LEAF_OPENING,
                );
            }
        }
        if w.frame == WaypointFrame::Object
            && (w.handle_turn_fraction != 0.0 || w.leaf_opening_rad != 0.0)
        {
            v.fail(
                format!("{field}.frame"),
                "\"grasp\" for a waypoint carried by the handle or the leaf (an object-frame waypoint does not move with them)",
            );
        }
        let [x, y, z] = w.position_m;
        waypoints.push(Waypoint {
            name: w.name.clone(),
            frame: w.frame,
            offset: Isometry3::from_parts(Translation3::new(x, y, z), rotation),
            duration_s: w.duration_s,
            gripper: w.gripper,
            handle_turn_fraction: w.handle_turn_fraction,
            leaf_opening_rad: w.leaf_opening_rad,
        });
    }
    if !v.problems.is_empty() {
        return Err(invalid(v.problems));
    }
    let template = AffordanceTemplate {
        name: file.name,
        opening: file.opening,
        waypoints,
    };
    Ok((template, v.warnings))
}

impl AffordanceTemplate {
    /// The template as file text; [`parse_template`] reads it back to an equal template.
    pub fn to_toml(&self) -> String {
        let file = TemplateFile {
            name: self.name.clone(),
            opening: self.opening,
            waypoints: self
                .waypoints
                .iter()
                .map(|w| WaypointFile {
                    name: w.name.clone(),
                    frame: w.frame,
                    position_m: w.offset.translation.vector.into(),
                    orientation_xyzw: quaternion_to_xyzw(&w.offset.rotation),
                    duration_s: w.duration_s,
                    gripper: w.gripper,
                    handle_turn_fraction: w.handle_turn_fraction,
                    leaf_opening_rad: w.leaf_opening_rad,
                })
                .collect(),
        };
        toml::to_string(&file).expect("a template of plain numbers and strings serializes")
    }

    /// Saves the template (the paper's editing and saving), atomically: a failed write leaves
    /// any existing file untouched.
    pub fn save(&self, path: &Path) -> Result<(), TemplateError> {
        write_atomically(path, self.to_toml().as_bytes()).map_err(|e| FileError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// The waypoints in the world for a door whose frame is estimated at `t_world_object`.
    pub fn to_world(
        &self,
        door: &DoorKinematics,
        t_world_object: &Pose,
    ) -> Result<Vec<WorldWaypoint>, BindError> {
        if door.opening != self.opening {
            return Err(BindError::WrongSwing {
                template: self.opening,
                door: door.opening,
            });
        }
        let opens = self.waypoints.iter().any(|w| w.leaf_opening_rad > 0.0);
        let deepest_turn = self
            .waypoints
            .iter()
            .map(|w| w.handle_turn_fraction * door.handle_range_rad)
            .fold(0.0, f64::max);
        if opens && deepest_turn <= door.unlatch_angle_rad {
            return Err(BindError::NeverUnlatches {
                turn_rad: deepest_turn,
                unlatch_rad: door.unlatch_angle_rad,
            });
        }
        Ok(self
            .waypoints
            .iter()
            .map(|w| {
                let frame = match w.frame {
                    WaypointFrame::Object => Isometry3::identity(),
                    WaypointFrame::Grasp => door.grasp_in_object(
                        w.leaf_opening_rad,
                        w.handle_turn_fraction * door.handle_range_rad,
                    ),
                };
                WorldWaypoint {
                    pose: t_world_object * frame * w.offset,
                    duration_s: w.duration_s,
                    gripper: w.gripper,
                }
            })
            .collect())
    }
}

/// A waypoint placed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldWaypoint {
    /// `T_world_hand` to reach.
    pub pose: Pose,
    pub duration_s: f64,
    pub gripper: Option<GripperAction>,
}

/// The waypoints for a hand whose fingers point along `fingers_in_palm`, gripping the lever
/// with the fingers hanging down rather than up.
///
/// A closed hand grips a bar in any roll about it (the grasp frame's X;
/// the plant's `DoorGeometry`), and the templates' grip orientation is fixed in the grasp
/// frame, whose X points from the spindle toward the hinge: mirrored between left- and
/// right-hinged doors, so one roll suits the left hand on one and the right hand on the
/// other upside down. When the fingers of the grasp waypoint (the first one that closes the
/// gripper, else the first) would point up, every waypoint is rolled by π about its own X:
/// the same bar, the same lever turn, the fingers down.
pub fn fingers_down_grip(
    waypoints: &[WorldWaypoint],
    fingers_in_palm: &Vector3<f64>,
) -> Vec<WorldWaypoint> {
    let grasp = waypoints
        .iter()
        .find(|w| w.gripper == Some(GripperAction::Close))
        .or(waypoints.first());
    let fingers_up = grasp.is_some_and(|w| (w.pose.rotation * fingers_in_palm).z > 0.0);
    let roll = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    waypoints
        .iter()
        .map(|w| {
            let mut w = *w;
            if fingers_up {
                w.pose.rotation *= roll;
            }
            w
        })
        .collect()
}

/// Why a template does not fit a door.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BindError {
    #[error("the template is for {template:?} doors, this door is {door:?}")]
    WrongSwing { template: Opening, door: Opening },
    #[error(
        "the template opens the leaf but turns the handle only {turn_rad} rad, short of this door's unlatch angle {unlatch_rad} rad"
    )]
    NeverUnlatches { turn_rad: f64, unlatch_rad: f64 },
}

/// The joints of a lever door as the assistance knows them from the object model (the virtual
/// door of the paper): where the hinge and the lever turn, and where the grasp frame sits.
/// Fields are in the door frame unless stated; the plant lays out the same door from the same
/// scenario entry.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorKinematics {
    pub opening: Opening,
    /// A point of the hinge line.
    pub hinge_point: Point3<f64>,
    /// Hinge axis: a positive rotation opens the leaf.
    pub hinge_axis: Vector3<f64>,
    /// Lever frame at rest in the leaf frame (the leaf frame is the door frame while shut).
    pub handle_in_leaf: Isometry3<f64>,
    /// Lever turning axis in the lever frame: a positive rotation turns the grip end down.
    pub handle_axis: Vector3<f64>,
    /// Nominal grasp frame in the lever frame.
    pub grasp_in_handle: Isometry3<f64>,
    pub handle_range_rad: f64,
    pub unlatch_angle_rad: f64,
}

impl DoorKinematics {
    /// The grasp frame in the door frame with the leaf opened by `leaf_rad` and the lever
    /// turned by `handle_rad`.
    pub fn grasp_in_object(&self, leaf_rad: f64, handle_rad: f64) -> Isometry3<f64> {
        let hinge = UnitQuaternion::from_scaled_axis(self.hinge_axis * leaf_rad);
        let p = self.hinge_point.coords;
        let leaf_in_door = Isometry3::from_parts(Translation3::from(p - hinge * p), hinge);
        let turn = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_scaled_axis(self.handle_axis * handle_rad),
        );
        leaf_in_door * self.handle_in_leaf * turn * self.grasp_in_handle
    }
}

/// Every `*.toml` template in a directory, sorted by file name; the first bad file is the error.
pub fn load_templates_in(dir: &Path) -> Result<Vec<AffordanceTemplate>, TemplateError> {
    let entries = std::fs::read_dir(dir).map_err(|source| FileError::Read {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    paths.iter().map(|p| load_template(p)).collect()
}
