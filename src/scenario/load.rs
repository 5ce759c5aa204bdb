//! Parsing and validation of scenario files.
//!
//! A file that TOML or the schema rejects yields that error with its line. A file that parses
//! is then checked completely: every semantic problem is reported, each with its field path.

use std::f64::consts::FRAC_PI_2;
use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Translation3};

use super::ranges::{self, QuantityRange};
use super::schema::{Door, PoseSpec, Scenario, WorldObject};
use crate::pose::{Pose, quaternion_from_xyzw};

/// One thing wrong with a scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Field path such as `objects[1].door.unlatch_angle_rad`, or the TOML table for syntax and
    /// type errors.
    pub field: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// What was found and what was expected.
    pub expected: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: {}: {}", self.field, self.expected),
            None => write!(f, "{}: {}", self.field, self.expected),
        }
    }
}

/// A user-written file (scenario, affordance template, operator profile) that cannot be used:
/// unreadable, invalid with every problem found, or not writable.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {} problem(s):{}", path.display(), problems.len(), list(problems))]
    Invalid {
        path: PathBuf,
        problems: Vec<Problem>,
    },
    #[error("{}: cannot write: {message}", path.display())]
    Write { path: PathBuf, message: String },
}

/// A scenario file that cannot be used.
pub type ScenarioError = FileError;

fn list(problems: &[Problem]) -> String {
    problems.iter().map(|p| format!("\n  {p}")).collect()
}

impl FileError {
    /// The problems found (empty for read and write errors).
    pub fn problems(&self) -> &[Problem] {
        match self {
            FileError::Invalid { problems, .. } => problems,
            FileError::Read { .. } | FileError::Write { .. } => &[],
        }
    }
}

/// Reads and validates a scenario file; the URDF path is resolved relative to its directory.
pub fn load_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_scenario(&text, path)
}

/// Parses and validates scenario text; `path` names the file in errors and anchors the URDF.
pub fn parse_scenario(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    parse_scenario_with_warnings(text, path).map(|(scenario, _)| scenario)
}

/// [`load_scenario`], with the quantities outside their plausible range ([`ranges`]) as
/// warnings: the file is usable, but no real door or camera is like it.
pub fn load_scenario_with_warnings(path: &Path) -> Result<(Scenario, Vec<Problem>), ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_scenario_with_warnings(&text, path)
}

/// [`parse_scenario`], with the warnings of [`load_scenario_with_warnings`].
pub fn parse_scenario_with_warnings(
    text: &str,
    path: &Path,
) -> Result<(Scenario, Vec<Problem>), ScenarioError> {
    let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Invalid {
        path: path.to_path_buf(),
        problems: vec![toml_problem(text, &e)],
    })?;
    let v = validate(&scenario, path.parent().unwrap_or(Path::new("")));
    if v.problems.is_empty() {
        Ok((scenario, v.warnings))
    } else {
        Err(ScenarioError::Invalid {
            path: path.to_path_buf(),
            problems: v.problems,
        })
    }
}

/// The URDF path of a scenario loaded from `scenario_path`.
pub fn urdf_path(scenario: &Scenario, scenario_path: &Path) -> PathBuf {
    scenario_path
        .parent()
        .unwrap_or(Path::new(""))
        .join(&scenario.robot.urdf)
}

/// Base ticks per camera frame: `1 / (rate_hz · step)` when that is a whole number ≥ 1 (to a
/// relative 1e-9), else `None` (also for a non-positive rate or a zero step).
pub fn camera_tick_divisor(rate_hz: f64, step_us: u32) -> Option<u64> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) || step_us == 0 {
        return None;
    }
    let ticks = 1e6 / (rate_hz * f64::from(step_us));
    let whole = ticks.round();
    (whole >= 1.0 && (ticks - whole).abs() <= 1e-9 * ticks && whole < u64::MAX as f64)
        .then_some(whole as u64)
}

/// A validated file pose as an isometry.
pub fn pose_of(spec: &PoseSpec) -> Option<Pose> {
    let rotation = quaternion_from_xyzw(spec.orientation_xyzw).ok()?;
    let [x, y, z] = spec.position_m;
    Some(Pose::from_parts(Translation3::new(x, y, z), rotation))
}

/// A TOML syntax or schema error as a problem with its line and enclosing table (shared by the
/// crate's other TOML files: affordance templates).
pub(crate) fn toml_problem(text: &str, error: &toml::de::Error) -> Problem {
    let start = error.span().map(|s| s.start.min(text.len()));
    let line = start.map(|s| text.as_bytes()[..s].iter().filter(|&&b| b == b'\n').count() + 1);
    // Up to the end of the error's line: a missing-field error spans its table from the header.
    let table = start
        .map(|s| text[s..].find('\n').map_or(text.len(), |n| s + n))
        .and_then(|end| enclosing_table(&text[..floor_char_boundary(text, end)]))
        .unwrap_or_else(|| "(top level)".to_string());
    Problem {
        field: table,
        line,
        expected: error.message().trim().to_string(),
    }
}

fn floor_char_boundary(text: &str, mut index: usize) -> usize {
    while !text.is_char_boundary(index) {
        index -= 1;
    }
    index
}

/// The last `[table]` or `[[array]]` header before the error, as a hint to the field path.
fn enclosing_table(before: &str) -> Option<String> {
    before.lines().rev().find_map(|line| {
        let line = line.trim();
        line.starts_with('[')
            .then(|| line.split('#').next().unwrap_or(line).trim().to_string())
    })
}

/// Collects every semantic problem and every warning of a parsed scenario.
fn validate(s: &Scenario, base_dir: &Path) -> Validator {
    let mut v = Validator::default();

    let urdf = base_dir.join(&s.robot.urdf);
    if !urdf.is_file() {
        v.fail(
            "robot.urdf",
            format!(
                "{} does not exist (paths are relative to the scenario file)",
                urdf.display()
            ),
        );
    }
    if s.robot.start_poses.is_empty() {
        v.fail("robot.start_poses", "at least one start pose");
    }
    for (i, start) in s.robot.start_poses.iter().enumerate() {
        let field = format!("robot.start_poses[{i}]");
        if start.name.trim().is_empty() {
            v.fail(format!("{field}.name"), "a non-empty name");
        }
        if s.robot.start_poses[..i]
            .iter()
            .any(|o| o.name == start.name)
        {
            v.fail(
                format!("{field}.name"),
                format!("{:?} is used twice; names must be unique", start.name),
            );
        }
        v.finite_all(format!("{field}.position_m"), &start.position_m);
        v.finite(format!("{field}.approach_yaw_rad"), start.approach_yaw_rad);
    }

    if s.time.step_us == 0 {
        v.fail("time.step_us", "a positive integer");
    } else {
        v.physical(
            "time.step_us",
            f64::from(s.time.step_us),
            &ranges::TIME_STEP,
        );
    }
    if v.positive("time.limit_s", s.time.limit_s)
        && v.physical("time.limit_s", s.time.limit_s, &ranges::TIME_LIMIT)
        && s.time.step_us > 0
    {
        let steps = s.time.limit_s * 1e6 / f64::from(s.time.step_us);
        if (steps - steps.round()).abs() > 1e-6 * steps.max(1.0) {
            v.fail(
                "time.limit_s",
                format!(
                    "{} s is not a whole number of {} µs steps",
                    s.time.limit_s, s.time.step_us
                ),
            );
        }
    }

    let has_door = s.objects.iter().any(|o| matches!(o, WorldObject::Door(_)));
    let targets = s
        .objects
        .iter()
        .filter(|o| matches!(o, WorldObject::PunchTarget(_)))
        .count();
    match (s.success.door_open_angle_rad, s.success.targets_hit) {
        (None, None) => v.fail("success", "door_open_angle_rad or targets_hit"),
        _ => {
            if let Some(angle) = s.success.door_open_angle_rad {
                let field = "success.door_open_angle_rad";
                if v.in_open_range(field, angle, 0.0, std::f64::consts::PI) {
                    v.physical(field, angle, &ranges::OPEN_ANGLE);
                }
                if !has_door {
                    v.fail("success.door_open_angle_rad", "a door in objects");
                }
            }
            if let Some(hits) = s.success.targets_hit
                && (hits == 0 || hits as usize > targets)
            {
                v.fail(
                    "success.targets_hit",
                    format!("between 1 and the {targets} punch target(s) in objects"),
                );
            }
        }
    }

    let cam = &s.head_camera;
    if cam.resolution_px.contains(&0) {
        v.fail("head_camera.resolution_px", "positive width and height");
    }
    for (field, fov, range) in [
        (
            "head_camera.horizontal_fov_rad",
            cam.horizontal_fov_rad,
            &ranges::CAMERA_HFOV,
        ),
        (
            "head_camera.vertical_fov_rad",
            cam.vertical_fov_rad,
            &ranges::CAMERA_VFOV,
        ),
    ] {
        if v.in_open_range(field, fov, 0.0, std::f64::consts::PI) {
            v.physical(field, fov, range);
        }
    }
    v.positive_physical(
        "head_camera.max_range_m",
        cam.max_range_m,
        &ranges::CAMERA_RANGE,
    );
    if v.positive_physical("head_camera.rate_hz", cam.rate_hz, &ranges::CAMERA_RATE)
        && s.time.step_us > 0
        && camera_tick_divisor(cam.rate_hz, s.time.step_us).is_none()
    {
        let base = 1e6 / f64::from(s.time.step_us);
        v.fail("head_camera.rate_hz", format!("{} Hz does not divide the base rate {base} Hz (period must be a whole number of steps)", cam.rate_hz));
    }

    let n = &s.fiducial_noise;
    v.positive_physical(
        "fiducial_noise.position_sigma_at_1m_m",
        n.position_sigma_at_1m_m,
        &ranges::FIDUCIAL_POSITION_SIGMA,
    );
    v.non_negative_physical(
        "fiducial_noise.distance_exponent",
        n.distance_exponent,
        &ranges::FIDUCIAL_DISTANCE_EXPONENT,
    );
    v.non_negative_physical(
        "fiducial_noise.viewing_angle_gain_per_rad",
        n.viewing_angle_gain_per_rad,
        &ranges::FIDUCIAL_ANGLE_GAIN,
    );
    v.positive_physical(
        "fiducial_noise.orientation_sigma_at_1m_rad",
        n.orientation_sigma_at_1m_rad,
        &ranges::FIDUCIAL_ORIENTATION_SIGMA,
    );
    let field = "fiducial_noise.max_viewing_angle_rad";
    if v.in_open_range(field, n.max_viewing_angle_rad, 0.0, FRAC_PI_2) {
        v.physical(field, n.max_viewing_angle_rad, &ranges::FIDUCIAL_MAX_ANGLE);
    }
    v.non_negative_physical(
        "fiducial_noise.filter_time_constant_s",
        n.filter_time_constant_s,
        &ranges::FIDUCIAL_FILTER,
    );

    let link = &s.link;
    v.non_negative_physical(
        "link.video_latency_s",
        link.video_latency_s,
        &ranges::VIDEO_LATENCY,
    );
    v.non_negative_physical(
        "link.command_latency_s",
        link.command_latency_s,
        &ranges::COMMAND_LATENCY,
    );
    if let Some(rate) = link.command_rate_hz {
        v.positive_physical("link.command_rate_hz", rate, &ranges::COMMAND_RATE);
    }
    v.non_negative_physical(
        "link.registration_error_sd_m",
        link.registration_error_sd_m,
        &ranges::REGISTRATION_ERROR,
    );

    if s.objects.is_empty() {
        v.fail("objects", "at least one door or punch target");
    }
    let mut target_names: Vec<&str> = Vec::new();
    for (i, object) in s.objects.iter().enumerate() {
        match object {
            WorldObject::Door(door) => {
                let field = format!("objects[{i}].door");
                validate_door(&mut v, &field, door);
                if let Some(t_world_door) = pose_of(&door.pose) {
                    for (k, start) in s.robot.start_poses.iter().enumerate() {
                        check_start_clear_of_door(
                            &mut v,
                            k,
                            &start.position_m,
                            &t_world_door,
                            door,
                            &field,
                        );
                    }
                }
            }
            WorldObject::PunchTarget(target) => {
                let field = format!("objects[{i}].punch_target");
                if target.name.trim().is_empty() {
                    v.fail(format!("{field}.name"), "a non-empty name");
                } else if target_names.contains(&target.name.as_str()) {
                    v.fail(
                        format!("{field}.name"),
                        format!("{:?} is used twice; names must be unique", target.name),
                    );
                }
                target_names.push(&target.name);
                v.pose(format!("{field}.pose"), &target.pose);
                for (axis, size) in ["x", "y", "z"].iter().zip(target.size_m) {
                    v.positive_physical(
                        format!("{field}.size_m.{axis}"),
                        size,
                        &ranges::TARGET_SIZE,
                    );
                }
                v.positive_physical(
                    format!("{field}.hit_speed_threshold_m_per_s"),
                    target.hit_speed_threshold_m_per_s,
                    &ranges::HIT_SPEED,
                );
            }
        }
    }
    v
}

fn validate_door(v: &mut Validator, field: &str, d: &Door) {
    v.pose(format!("{field}.pose"), &d.pose);
    let width_ok = v.positive_physical(format!("{field}.width_m"), d.width_m, &ranges::DOOR_WIDTH);
    let height_ok = v.positive_physical(
        format!("{field}.height_m"),
        d.height_m,
        &ranges::DOOR_HEIGHT,
    );
    if v.positive_physical(
        format!("{field}.thickness_m"),
        d.thickness_m,
        &ranges::DOOR_THICKNESS,
    ) && width_ok
        && d.thickness_m >= d.width_m
    {
        v.fail(format!("{field}.thickness_m"), "less than width_m");
    }
    v.positive_physical(
        format!("{field}.leaf_mass_kg"),
        d.leaf_mass_kg,
        &ranges::LEAF_MASS,
    );
    v.non_negative_physical(
        format!("{field}.hinge_damping_n_m_s_per_rad"),
        d.hinge_damping_n_m_s_per_rad,
        &ranges::HINGE_DAMPING,
    );
    v.non_negative_physical(
        format!("{field}.hinge_friction_n_m"),
        d.hinge_friction_n_m,
        &ranges::HINGE_FRICTION,
    );
    let lever_ok = v.positive_physical(
        format!("{field}.lever_length_m"),
        d.lever_length_m,
        &ranges::LEVER_LENGTH,
    );
    if v.positive_physical(
        format!("{field}.handle_height_m"),
        d.handle_height_m,
        &ranges::HANDLE_HEIGHT,
    ) && height_ok
        && d.handle_height_m >= d.height_m
    {
        v.fail(
            format!("{field}.handle_height_m"),
            format!("below the leaf top ({} m)", d.height_m),
        );
    }
    if v.positive_physical(
        format!("{field}.handle_inset_m"),
        d.handle_inset_m,
        &ranges::HANDLE_INSET,
    ) && width_ok
        && lever_ok
        && d.handle_inset_m + d.lever_length_m >= d.width_m
    {
        v.fail(
            format!("{field}.handle_inset_m"),
            format!(
                "handle_inset_m + lever_length_m within the leaf width ({} m)",
                d.width_m
            ),
        );
    }
    let spring_ok = v.positive_physical(
        format!("{field}.handle_spring_stiffness_n_m_per_rad"),
        d.handle_spring_stiffness_n_m_per_rad,
        &ranges::HANDLE_SPRING,
    );
    let range_ok = v.in_open_range(
        format!("{field}.handle_range_rad"),
        d.handle_range_rad,
        0.0,
        FRAC_PI_2,
    ) && v.physical(
        format!("{field}.handle_range_rad"),
        d.handle_range_rad,
        &ranges::HANDLE_RANGE,
    );
    let unlatch_ok = v.positive_physical(
        format!("{field}.unlatch_angle_rad"),
        d.unlatch_angle_rad,
        &ranges::UNLATCH_ANGLE,
    );
    if spring_ok && unlatch_ok && lever_ok {
        // The spring's torque at the unlatch angle, held at the grip end of the lever.
        let force = d.handle_spring_stiffness_n_m_per_rad * d.unlatch_angle_rad / d.lever_length_m;
        v.physical_of(
            format!("{field}.handle_spring_stiffness_n_m_per_rad"),
            "the force at the grip that unlatches the door (stiffness × unlatch_angle_rad / lever_length_m)",
            force,
            &ranges::UNLATCH_FORCE,
        );
    }
    if unlatch_ok && range_ok && d.unlatch_angle_rad >= d.handle_range_rad {
        v.fail(
            format!("{field}.unlatch_angle_rad"),
            format!(
                "{} rad is outside the handle range; expected below handle_range_rad = {} rad",
                d.unlatch_angle_rad, d.handle_range_rad
            ),
        );
    }
    v.pose(format!("{field}.marker.pose"), &d.marker.pose);
    let [x, y, z] = d.marker.pose.position_m;
    if width_ok && height_ok && (y.abs() > 0.5 * d.width_m || !(0.0..=d.height_m).contains(&z)) {
        v.fail(
            format!("{field}.marker.pose.position_m"),
            "on the leaf: |y| ≤ width_m/2 and 0 ≤ z ≤ height_m",
        );
    }
    // Inside the leaf the marker would be hidden by the leaf itself from every viewpoint
    // (perception ray-casts against the leaf); 1 µm of slack for a marker printed flush.
    let thickness_ok = d.thickness_m.is_finite() && d.thickness_m > 0.0;
    if thickness_ok && x.abs() < 0.5 * d.thickness_m - 1e-6 {
        v.fail(
            format!("{field}.marker.pose.position_m"),
            format!(
                "on a face of the leaf: |x| ≥ thickness_m/2 = {} m; x = {x} m is inside it",
                0.5 * d.thickness_m
            ),
        );
    }
    v.positive_physical(
        format!("{field}.marker.size_m"),
        d.marker.size_m,
        &ranges::MARKER_SIZE,
    );
}

/// How far the robot's start position (its pelvis ground projection) must stay from the door
/// leaf's footprint and from the region the leaf sweeps: 0.25 m, about the radius of a
/// humanoid's standing footprint (Nadia-class feet 0.25 m long at a 0.2–0.3 m stance), so that
/// neither foot starts inside the door or where it swings.
pub const START_POSE_DOOR_CLEARANCE_M: f64 = 0.25;

/// Ground-plane distance from a start position to the closed leaf's footprint or its swept
/// region, whichever is nearer; 0 inside either.
///
/// In the door frame (x along the leaf normal toward the approach side, y across), the closed
/// leaf's footprint is the rectangle `|x| ≤ t/2, |y| ≤ w/2`. The leaf swings about the hinge at
/// `y_h = ±w/2` to the far side (push: `x < 0`) or the near side (pull: `x > 0`); the region it
/// can sweep is taken as the whole half-disc of radius `w` about the hinge on that side (any
/// opening up to 180°), a conservative superset of the quarter-disc of a 90° opening.
pub fn start_distance_to_door(xy: &[f64; 2], t_world_door: &Pose, d: &Door) -> f64 {
    let p = t_world_door.inverse_transform_point(&Point3::new(xy[0], xy[1], 0.0));
    let leaf = {
        let dx = (p.x.abs() - 0.5 * d.thickness_m).max(0.0);
        let dy = (p.y.abs() - 0.5 * d.width_m).max(0.0);
        dx.hypot(dy)
    };
    let hinge_y = match d.hinge_side {
        super::schema::HingeSide::Left => -0.5 * d.width_m,
        super::schema::HingeSide::Right => 0.5 * d.width_m,
    };
    // Coordinate along the swing side's normal: ≥ 0 on the side the leaf swings into.
    let s = match d.opening {
        super::schema::Opening::Push => -p.x,
        super::schema::Opening::Pull => p.x,
    };
    let from_hinge = (p.y - hinge_y).abs();
    let swing = if s >= 0.0 {
        (s.hypot(from_hinge) - d.width_m).max(0.0)
    } else {
        // Nearest point of the half-disc is on its diameter, the segment x = 0, |y − y_h| ≤ w.
        (-s).hypot((from_hinge - d.width_m).max(0.0))
    };
    leaf.min(swing)
}

/// A start pose inside the closed leaf, in its swing, or closer to either than
/// [`START_POSE_DOOR_CLEARANCE_M`] would put the robot in the door.
fn check_start_clear_of_door(
    v: &mut Validator,
    k: usize,
    xy: &[f64; 2],
    t_world_door: &Pose,
    d: &Door,
    field: &str,
) {
    let usable = |x: f64| x.is_finite() && x > 0.0;
    if !(usable(d.width_m) && usable(d.thickness_m) && xy.iter().all(|c| c.is_finite())) {
        return; // reported elsewhere
    }
    let distance = start_distance_to_door(xy, t_world_door, d);
    if distance < START_POSE_DOOR_CLEARANCE_M {
        let where_ = if distance == 0.0 {
            "it is inside the leaf or its swing".to_string()
        } else {
            format!("it is {distance:.3} m away")
        };
        v.fail(
            format!("robot.start_poses[{k}].position_m"),
            format!(
                "clear of the door of {field} by at least {START_POSE_DOOR_CLEARANCE_M} m \
                 (its closed leaf and the half-disc it swings through); {where_}"
            ),
        );
    }
}

/// Collects problems with their field paths (shared by the crate's other TOML files).
#[derive(Default)]
pub(crate) struct Validator {
    pub(crate) problems: Vec<Problem>,
    /// Usable but implausible values ([`ranges`]).
    pub(crate) warnings: Vec<Problem>,
}

impl Validator {
    /// `value` against its physical range: an error outside the meaningful range, a warning
    /// outside the plausible one; whether it is meaningful.
    pub(crate) fn physical(
        &mut self,
        field: impl Into<String>,
        value: f64,
        range: &QuantityRange,
    ) -> bool {
        self.physical_of(field, "", value, range)
    }

    /// [`Validator::physical`] for a quantity derived from the field (`what` names it).
    pub(crate) fn physical_of(
        &mut self,
        field: impl Into<String>,
        what: &str,
        value: f64,
        range: &QuantityRange,
    ) -> bool {
        let said = |message: String| {
            if what.is_empty() {
                message
            } else {
                format!("{what}: {message}")
            }
        };
        let checked = if what.is_empty() {
            range.check(value)
        } else {
            range.check_shown(value, &ranges::shown_rounded(value))
        };
        match checked {
            Ok(None) => true,
            Ok(Some(warning)) => {
                self.warnings.push(Problem {
                    field: field.into(),
                    line: None,
                    expected: said(warning),
                });
                true
            }
            Err(problem) => {
                self.fail(field, said(problem));
                false
            }
        }
    }

    /// [`Validator::positive`], then [`Validator::physical`] when positive.
    pub(crate) fn positive_physical(
        &mut self,
        field: impl Into<String>,
        value: f64,
        range: &QuantityRange,
    ) -> bool {
        let field = field.into();
        self.positive(field.clone(), value) && self.physical(field, value, range)
    }

    /// [`Validator::non_negative`], then [`Validator::physical`] when non-negative.
    pub(crate) fn non_negative_physical(
        &mut self,
        field: impl Into<String>,
        value: f64,
        range: &QuantityRange,
    ) -> bool {
        let field = field.into();
        self.non_negative(field.clone(), value) && self.physical(field, value, range)
    }

    pub(crate) fn fail(&mut self, field: impl Into<String>, expected: impl Into<String>) {
        self.problems.push(Problem {
            field: field.into(),
            line: None,
            expected: expected.into(),
        });
    }

    pub(crate) fn finite(&mut self, field: impl Into<String>, value: f64) -> bool {
        if value.is_finite() {
            return true;
        }
        self.fail(field, format!("{value} is not a finite number"));
        false
    }

    pub(crate) fn finite_all(&mut self, field: impl Into<String>, values: &[f64]) -> bool {
        if values.iter().all(|x| x.is_finite()) {
            return true;
        }
        self.fail(field, "finite numbers");
        false
    }

    pub(crate) fn positive(&mut self, field: impl Into<String>, value: f64) -> bool {
        if value > 0.0 && value.is_finite() {
            return true;
        }
        self.fail(field, format!("{value} is not a positive finite number"));
        false
    }

    pub(crate) fn non_negative(&mut self, field: impl Into<String>, value: f64) -> bool {
        if value >= 0.0 && value.is_finite() {
            return true;
        }
        self.fail(
            field,
            format!("{value} is not a non-negative finite number"),
        );
        false
    }

    pub(crate) fn in_open_range(
        &mut self,
        field: impl Into<String>,
        value: f64,
        low: f64,
        high: f64,
    ) -> bool {
        if value > low && value < high {
            return true;
        }
        self.fail(field, format!("{value} is outside ({low}, {high})"));
        false
    }

    pub(crate) fn pose(&mut self, field: String, pose: &PoseSpec) {
        self.finite_all(format!("{field}.position_m"), &pose.position_m);
        if let Err(e) = quaternion_from_xyzw(pose.orientation_xyzw) {
            self.fail(
                format!("{field}.orientation_xyzw"),
                format!("a unit quaternion [x, y, z, w]: {e}"),
            );
        }
    }
}
