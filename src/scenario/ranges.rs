//! The physical range of every quantity of a scenario file. Outside its `meaningful` range a
//! simulation of the quantity means nothing (a 1e300 kg leaf, a 50 m lever): an error. Outside
//! its `plausible` range no real door, camera or target of the kind has it: a warning that
//! `teleassist validate` lists, the file still usable (a study of an unusual door is allowed;
//! it should be a decision, not a typo). The README's scenario section lists the same table
//! (a test keeps the two equal).

use std::f64::consts::{FRAC_PI_2, PI};

/// A quantity's unit, ranges and where the plausible range comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuantityRange {
    /// The field's path in the file, `[]` standing for any index.
    pub field: &'static str,
    pub unit: &'static str,
    /// What real ones span; outside it is a warning.
    pub plausible: [f64; 2],
    /// What the simulation can mean; outside it is an error.
    pub meaningful: [f64; 2],
    /// The source of `plausible` (and the reason for `meaningful`).
    pub source: &'static str,
}

macro_rules! ranges {
    ($list:ident; $( $name:ident: $field:literal, $unit:literal, [$p0:expr, $p1:expr], [$m0:expr, $m1:expr], $source:literal; )+) => {
        $(
            pub const $name: QuantityRange = QuantityRange {
                field: $field,
                unit: $unit,
                plausible: [$p0, $p1],
                meaningful: [$m0, $m1],
                source: $source,
            };
        )+
        /// Every range of the file kind, in file order.
        pub const $list: &[QuantityRange] = &[$( $name ),+];
    };
}

// The meaningful ranges are wide on purpose: they refuse what cannot be simulated (masses and
// lengths many orders of magnitude from the robot's, which the plants' solvers are not
// conditioned for), not what is merely unusual.
ranges! {
    SCENARIO_RANGES;
    TIME_STEP: "time.step_us", "µs", [500.0, 2000.0], [100.0, 10_000.0],
        "DESIGN §6.3: both plants tuned and measured at 1 ms; contacts and joint stops are not stable far from it";
    TIME_LIMIT: "time.limit_s", "s", [5.0, 600.0], [0.001, 86_400.0],
        "paper §IV-C: 120 s trials; a study of trials longer than ten minutes is not the paper's task";
    OPEN_ANGLE: "success.door_open_angle_rad", "rad", [0.17, 1.6], [0.0, PI],
        "10° (clearly unlatched and moving) to 90° (fully open)";
    CAMERA_HFOV: "head_camera.horizontal_fov_rad", "rad", [0.5, 2.5], [0.0, PI],
        "robot head cameras: RealSense D435 87°, ZED 2 110°, fisheye stereo up to about 140°";
    CAMERA_VFOV: "head_camera.vertical_fov_rad", "rad", [0.3, 2.0], [0.0, PI],
        "the same cameras: 58° to 70°, fisheye up to about 110°";
    CAMERA_RATE: "head_camera.rate_hz", "Hz", [5.0, 120.0], [0.01, 10_000.0],
        "robot head cameras stream 15–60 frames a second";
    CAMERA_RANGE: "head_camera.max_range_m", "m", [0.5, 20.0], [0.01, 1000.0],
        "a 15 cm ArUco marker decodes from centimetres to a few metres at 720p";
    FIDUCIAL_POSITION_SIGMA: "fiducial_noise.position_sigma_at_1m_m", "m", [0.0001, 0.05], [0.0, 1.0],
        "DESIGN §5.2: ArUco pose errors of a few mm at 1 m, a few cm at worst";
    FIDUCIAL_DISTANCE_EXPONENT: "fiducial_noise.distance_exponent", "", [0.0, 3.0], [0.0, 10.0],
        "a pinhole estimate's depth error grows with d² (exponent 2)";
    FIDUCIAL_ANGLE_GAIN: "fiducial_noise.viewing_angle_gain_per_rad", "1/rad", [0.0, 5.0], [0.0, 100.0],
        "DESIGN §5.2: the error grows a few-fold toward grazing views";
    FIDUCIAL_ORIENTATION_SIGMA: "fiducial_noise.orientation_sigma_at_1m_rad", "rad", [0.0001, 0.2], [0.0, PI],
        "DESIGN §5.2: 1–3° at 1 m, about 10° at worst";
    FIDUCIAL_MAX_ANGLE: "fiducial_noise.max_viewing_angle_rad", "rad", [0.5, 1.45], [0.0, FRAC_PI_2],
        "square markers stop decoding between about 60° and 80° off their normal";
    FIDUCIAL_FILTER: "fiducial_noise.filter_time_constant_s", "s", [0.0, 1.0], [0.0, 60.0],
        "a smoothing filter slower than a second lags every reach";
    VIDEO_LATENCY: "link.video_latency_s", "s", [0.0, 1.0], [0.0, 60.0],
        "DESIGN §7: telepresence glass-to-glass video latency about 135–150 ms in current VR systems; long-distance links add up to a few hundred ms";
    COMMAND_LATENCY: "link.command_latency_s", "s", [0.0, 1.0], [0.0, 60.0],
        "a command over a local network arrives within milliseconds; long-distance links take up to a few hundred ms";
    COMMAND_RATE: "link.command_rate_hz", "Hz", [5.0, 1000.0], [0.01, 100_000.0],
        "DESIGN §7: IHMC's kinematics stream of the paper's era sends 10 Hz; VR trackers report at 90 Hz";
    REGISTRATION_ERROR: "link.registration_error_sd_m", "m", [0.0, 0.05], [0.0, 1.0],
        "a drawn hand off the real one by millimetres to a few cm (free: no measurement of the paper's system; to be calibrated)";
    DOOR_WIDTH: "objects[].door.width_m", "m", [0.6, 1.3], [0.2, 5.0],
        "leaves of 0.61 m (2'0\", residential) to 1.22 m (4'0\", the IBC single-leaf maximum); ADA 2010 §404.2.3 needs 0.815 m clear";
    DOOR_HEIGHT: "objects[].door.height_m", "m", [1.9, 2.5], [0.5, 6.0],
        "standard leaves 2.03 m (6'8\") and 2.13 m (7'0\"), tall ones 2.44 m (8'0\")";
    DOOR_THICKNESS: "objects[].door.thickness_m", "m", [0.025, 0.07], [0.005, 0.5],
        "interior leaves 35 mm (1 3/8\"), exterior 44 mm (1 3/4\"), fire-rated up to 57 mm (2 1/4\")";
    LEAF_MASS: "objects[].door.leaf_mass_kg", "kg", [10.0, 100.0], [0.5, 1000.0],
        "hollow-core leaves 10–15 kg, solid-core wood 25–40 kg, steel fire doors 50–90 kg";
    HINGE_DAMPING: "objects[].door.hinge_damping_n_m_s_per_rad", "N·m·s/rad", [0.0, 50.0], [0.0, 10_000.0],
        "a free hinge about 0; a door closer's hydraulic check some tens";
    HINGE_FRICTION: "objects[].door.hinge_friction_n_m", "N·m", [0.0, 20.0], [0.0, 1000.0],
        "ADA 2010 §404.2.9: 22.2 N (5 lbf) to open an interior door, about 19 N·m at the latch edge of a 0.91 m leaf";
    LEVER_LENGTH: "objects[].door.lever_length_m", "m", [0.08, 0.2], [0.02, 0.5],
        "lever handles of 4–5 in (0.10–0.13 m), a few longer for accessibility";
    HANDLE_HEIGHT: "objects[].door.handle_height_m", "m", [0.86, 1.22], [0.1, 3.0],
        "ADA 2010 §404.2.7: hardware 34–48 in (0.86–1.22 m) above the floor";
    HANDLE_INSET: "objects[].door.handle_inset_m", "m", [0.05, 0.13], [0.01, 1.0],
        "lockset backsets 60 and 70 mm (2 3/8\", 2 3/4\"), up to 127 mm (5\")";
    HANDLE_SPRING: "objects[].door.handle_spring_stiffness_n_m_per_rad", "N·m/rad", [0.2, 20.0], [0.001, 1000.0],
        "return springs of residential to heavy commercial levers; the force at the grip is checked against ADA 2010 §309.4 on its own";
    HANDLE_RANGE: "objects[].door.handle_range_rad", "rad", [0.35, 1.2], [0.0, FRAC_PI_2],
        "lever travel of 20–70° to its stop";
    UNLATCH_ANGLE: "objects[].door.unlatch_angle_rad", "rad", [0.17, 1.0], [0.0, FRAC_PI_2],
        "latch bolts retract after 10–60° of lever travel";
    UNLATCH_FORCE: "objects[].door (force at the grip to unlatch)", "N", [0.5, 22.2], [0.0, 1000.0],
        "ADA 2010 §309.4: operable parts need at most 22.2 N (5 lbf); spring torque at the unlatch angle over the lever length";
    MARKER_SIZE: "objects[].door.marker.size_m", "m", [0.03, 0.5], [0.001, 5.0],
        "printed fiducials from a few cm to an A3 sheet";
    TARGET_SIZE: "objects[].punch_target.size_m", "m", [0.02, 2.0], [0.001, 20.0],
        "pads and bags a hand can hit";
    HIT_SPEED: "objects[].punch_target.hit_speed_threshold_m_per_s", "m/s", [0.1, 10.0], [0.001, 100.0],
        "a deliberate tap at a few tenths of a m/s to a boxer's punch near 10 m/s";
}

// Affordance templates (scenarios/affordances/): the same rule, for the waypoints.
ranges! {
    TEMPLATE_RANGES;
    WAYPOINT_OFFSET: "waypoints[].position_m (distance from its frame)", "m", [0.0, 0.5], [0.0, 5.0],
        "a hand's approach to a handle, a few cm to tens of cm from the grasp; 5 m is out of any arm's reach";
    WAYPOINT_DURATION: "waypoints[].duration_s", "s", [0.1, 10.0], [0.001, 600.0],
        "the committed templates' segments take 0.3–2.5 s; a segment longer than a trial is not one";
    WAYPOINT_LEAF_OPENING: "waypoints[].leaf_opening_rad", "rad", [0.0, 1.6], [0.0, PI],
        "a leaf swings to at most about 90° on its stop";
}

/// A derived value to 4 significant digits, written as [`shown`] writes a file's.
pub(crate) fn shown_rounded(value: f64) -> String {
    // Decimal rounding through the formatter: exact where scaling by a power of ten is not.
    let rounded = format!("{value:.3e}").parse().unwrap_or(value);
    shown(rounded)
}

/// A file's value as written, in exponent form when plain digits would be unreadable.
fn shown(value: f64) -> String {
    let magnitude = value.abs();
    if magnitude >= 1e7 || (magnitude > 0.0 && magnitude < 1e-4) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

impl QuantityRange {
    /// `Ok(None)` inside the plausible range, `Ok(Some(warning))` outside it but meaningful,
    /// `Err(problem)` outside the meaningful range or not finite.
    pub fn check(&self, value: f64) -> Result<Option<String>, String> {
        self.check_shown(value, &shown(value))
    }

    /// [`QuantityRange::check`], the value written `shown` in the messages (a derived value
    /// rounded, where a file's own value is written as given).
    pub fn check_shown(&self, value: f64, shown: &str) -> Result<Option<String>, String> {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        let [m0, m1] = self.meaningful;
        if !value.is_finite() {
            return Err(format!("{shown} is not a finite number"));
        }
        if !(m0..=m1).contains(&value) {
            return Err(format!(
                "{shown}{unit} is outside [{m0}, {m1}]{unit}, the range a simulation of it can mean"
            ));
        }
        let [p0, p1] = self.plausible;
        Ok((!(p0..=p1).contains(&value)).then(|| {
            format!(
                "{shown}{unit} is outside [{p0}, {p1}]{unit}, what real ones span ({})",
                self.source
            )
        }))
    }

    /// The README's table row for this range.
    pub fn markdown_row(&self) -> String {
        let unit = if self.unit.is_empty() {
            "–"
        } else {
            self.unit
        };
        // π and π/2 to 4 decimals; every other bound is written exactly.
        let short = |x: f64| (x * 1e4).round() / 1e4;
        let [p0, p1] = self.plausible.map(short);
        let [m0, m1] = self.meaningful.map(short);
        format!(
            "| `{}` | {unit} | {p0}–{p1} | {m0}–{m1} | {} |",
            self.field, self.source
        )
    }
}
