//! Serde schema of a scenario file. Units are in the field names; angles are radians.
//!
//! Frames: the world is Z up, X forward (DESIGN §3). A door's frame has its origin on the floor
//! at the centre of the closed leaf (mid-width, mid-thickness), X along the leaf normal pointing
//! to the approach side, Z up and Y = Z × X (the approacher's right). Hinge side and swing
//! direction are as seen from the approach side.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub robot: RobotSpec,
    pub time: TimeSpec,
    pub success: Success,
    pub head_camera: HeadCamera,
    pub fiducial_noise: FiducialNoise,
    /// Absent: an instant link ([`LinkSpec::INSTANT`]).
    #[serde(default, skip_serializing_if = "LinkSpec::is_instant")]
    pub link: LinkSpec,
    /// Absent: the interface as [`AssistanceSpec::default`] has it.
    #[serde(default, skip_serializing_if = "AssistanceSpec::is_default")]
    pub assistance: AssistanceSpec,
    pub objects: Vec<WorldObject>,
}

/// The robot model and where trials start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// URDF file, relative to the scenario file's directory.
    pub urdf: PathBuf,
    /// Named start poses (e.g. left, centre, right of the door); a study runs each.
    pub start_poses: Vec<StartPose>,
}

impl RobotSpec {
    /// The start poses' names, in file order.
    pub fn start_pose_names(&self) -> Vec<&str> {
        self.start_poses.iter().map(|p| p.name.as_str()).collect()
    }
}

/// Where the robot stands at the start of a trial: pelvis ground projection and heading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    pub name: String,
    /// Ground-plane position `[x, y]` in the world frame.
    pub position_m: [f64; 2],
    /// Heading about world Z; the approach angle to the door.
    pub approach_yaw_rad: f64,
}

/// Base tick and trial length (time is an integer tick count, DESIGN §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Base step in microseconds.
    pub step_us: u32,
    /// Trial time limit; must be a whole number of steps.
    pub limit_s: f64,
}

/// When a trial counts as completed. At least one criterion must be given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Success {
    /// Door leaf opening angle past which the door task is done (needs a door object).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub door_open_angle_rad: Option<f64>,
    /// Number of punch targets that must register a hit (needs as many targets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub targets_hit: Option<u32>,
}

/// The head camera that sees the fiducial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadCamera {
    /// `[width, height]` in pixels.
    pub resolution_px: [u32; 2],
    pub horizontal_fov_rad: f64,
    pub vertical_fov_rad: f64,
    /// Frame rate; its period must be a whole number of base steps.
    pub rate_hz: f64,
    /// Farthest distance at which the marker is detected.
    pub max_range_m: f64,
}

/// Fiducial pose-estimate noise. Position σ at distance d and viewing angle θ (angle between
/// the marker normal and the line of sight):
/// `σ_p = position_sigma_at_1m_m · (d / 1 m)^distance_exponent · (1 + viewing_angle_gain_per_rad · θ)`;
/// orientation σ scales the same way from `orientation_sigma_at_1m_rad`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FiducialNoise {
    pub position_sigma_at_1m_m: f64,
    /// Dimensionless exponent ≥ 0 (2: depth error of a pinhole estimate grows with d²).
    pub distance_exponent: f64,
    pub viewing_angle_gain_per_rad: f64,
    pub orientation_sigma_at_1m_rad: f64,
    /// The marker is not detected beyond this viewing angle (< π/2).
    pub max_viewing_angle_rad: f64,
    /// Time constant of the first-order smoothing filter (0: no smoothing).
    pub filter_time_constant_s: f64,
}

/// The link between the operator's station and the robot: what the operator sees of the
/// robot and the door arrives `video_latency_s` late, and its commands reach the robot
/// `command_latency_s` after they are sent, the hand targets by a stream that sends one every
/// `1 / command_rate_hz` s and holds it until the next; the robot's hands are drawn offset
/// from where they are by a registration error the operator cannot see. Every field may be
/// left out; an empty or absent table is [`LinkSpec::INSTANT`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Glass-to-glass delay of the remote view: the video, the robot's state and what the
    /// head camera's perception makes of it.
    #[serde(default)]
    pub video_latency_s: f64,
    /// Delay of a command from the operator's station to the robot's controller.
    #[serde(default)]
    pub command_latency_s: f64,
    /// Rate of the kinematics stream (absent: a target at every control tick).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_rate_hz: Option<f64>,
    /// Per-axis SD of the offset between each hand as the operator's display draws it and the
    /// real one, drawn once per trial (the operator cannot see it; the assistance reads the
    /// robot's state, not the drawing).
    #[serde(default)]
    pub registration_error_sd_m: f64,
}

impl LinkSpec {
    /// The operator sees the present, and every command reaches the robot at the control
    /// tick it is made.
    pub const INSTANT: LinkSpec = LinkSpec {
        video_latency_s: 0.0,
        command_latency_s: 0.0,
        command_rate_hz: None,
        registration_error_sd_m: 0.0,
    };

    pub fn is_instant(&self) -> bool {
        *self == LinkSpec::INSTANT
    }
}

/// How the joystick's tilt sets the play rate of the reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Joystick {
    /// The rate is the tilt: full tilt plays at the recorded speed, half tilt at half.
    #[default]
    Proportional,
    /// Any forward tilt plays at the recorded speed, none holds (IHMC's interface, DESIGN §7).
    PlayPause,
}

impl Joystick {
    /// The play rate, as a fraction of the recorded speed, at `tilt` (NaN counts as 0).
    pub fn rate(self, tilt: f64) -> f64 {
        let tilt = if tilt.is_nan() {
            0.0
        } else {
            tilt.clamp(0.0, 1.0)
        };
        match self {
            Joystick::Proportional => tilt,
            Joystick::PlayPause => {
                if tilt > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// How the assistance's interface behaves where systems differ (DESIGN §7: IHMC's plays the
/// preview in real time before it can be accepted, and its joystick is play/pause). Every field
/// may be left out; the default is the paper's description as we first read it (a
/// proportional joystick, a preview that may be accepted at once).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssistanceSpec {
    /// `proportional` (the default: the play rate is the tilt) or `play_pause` (any forward
    /// tilt plays at the recorded speed).
    #[serde(default)]
    pub joystick: Joystick,
    /// The ghost plays the previewed motion at its recorded speed before the operator can
    /// accept it (default false: it may be accepted at once).
    #[serde(default)]
    pub preview_plays_first: bool,
}

impl AssistanceSpec {
    pub fn is_default(&self) -> bool {
        *self == AssistanceSpec::default()
    }
}

/// A pose in a file: position and `[x, y, z, w]` unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    pub position_m: [f64; 3],
    pub orientation_xyzw: [f64; 4],
}

/// Things in the world, externally tagged: `[[objects]]` then `[objects.door]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum WorldObject {
    Door(Door),
    PunchTarget(PunchTarget),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HingeSide {
    Left,
    Right,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Opening {
    /// The leaf swings away from the approach side.
    Push,
    /// The leaf swings toward the approach side.
    Pull,
}

/// A hinged door with a sprung lever handle and a latch (DESIGN §6.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Door {
    /// Door frame in the world, `t_world_door`.
    pub pose: PoseSpec,
    pub width_m: f64,
    pub height_m: f64,
    pub thickness_m: f64,
    pub hinge_side: HingeSide,
    pub opening: Opening,
    pub leaf_mass_kg: f64,
    /// Viscous hinge damping, N·m·s/rad.
    pub hinge_damping_n_m_s_per_rad: f64,
    /// Coulomb hinge friction torque.
    pub hinge_friction_n_m: f64,
    /// Lever length from its axis to the grip end.
    pub lever_length_m: f64,
    /// Height of the lever axis above the floor.
    pub handle_height_m: f64,
    /// Distance from the latch edge of the leaf to the lever axis.
    pub handle_inset_m: f64,
    /// Return spring of the lever.
    pub handle_spring_stiffness_n_m_per_rad: f64,
    /// Lever travel from rest to its stop.
    pub handle_range_rad: f64,
    /// Lever angle past which the latch releases; inside `(0, handle_range_rad)`.
    pub unlatch_angle_rad: f64,
    pub marker: Marker,
}

/// The fiducial marker on the door leaf.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Marker {
    /// Marker frame in the door frame, `t_door_marker`.
    pub pose: PoseSpec,
    /// Side length of the square marker.
    pub size_m: f64,
}

/// A body that registers hits above a speed threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PunchTarget {
    pub name: String,
    /// Target frame in the world, `t_world_target`.
    pub pose: PoseSpec,
    /// Box extents `[x, y, z]`.
    pub size_m: [f64; 3],
    /// Impact speed of the hand at or above which a hit counts.
    pub hit_speed_threshold_m_per_s: f64,
}
