//! A hinged door with a sprung lever handle and a latch, from a scenario [`Door`] (DESIGN §6.3).
//!
//! # Frames
//!
//! Everything is first laid out in the **door frame** of the scenario file (origin on the floor
//! at the centre of the closed leaf, X along the leaf normal toward the approach side, Z up,
//! Y = Z × X, the approacher's right; see [`crate::scenario::schema`]):
//!
//! - The **leaf body frame** coincides with the door frame while the leaf is shut; the leaf is a
//!   box `thickness × width × height` (X × Y × Z) standing on the floor, centred on the origin.
//! - The **hinge** is the vertical line at the hinge edge (`y = +w/2` for a right hinge, `−w/2`
//!   for a left one, as seen from the approach side) on the face the leaf swings toward
//!   (`x = −t/2` for a push door, `+t/2` for a pull door). Its axis points along `±Z` so that a
//!   positive rotation **opens** the door: the opening angle is positive in the opening
//!   direction for every hinge side and swing.
//! - The **handle body frame** (the lever) has the door frame's axes at rest and its origin on
//!   the lever's spindle, `handle_standoff_m` in front of the approach face, at the lever height
//!   and `handle_inset_m` from the latch edge. The lever points from the spindle toward the
//!   hinge side (as real levers do, so that a sliding hand does not catch) and turns about the
//!   spindle so that its grip end goes **down**: the handle angle is positive when turned.
//! - The **grip region** is the part of the lever's centre line a hand can close on: from
//!   [`DoorConfig::grip_start_fraction`] of the lever length to its end. The nominal **grasp
//!   frame** sits at its middle with X along the lever (spindle → end) and Z pointing down onto
//!   the lever (an overhand grip); any rotation about X grips the same bar.
//! - The **door frame body** (jambs and head) is static, at the door pose.
//!
//! # Joints
//!
//! - Hinge frame → leaf with viscous damping (`hinge_damping_n_m_s_per_rad`) and Coulomb
//!   friction (`hinge_friction_n_m`: the leaf sticks below that torque and slides against
//!   exactly that torque above it). Limits `[0, max_opening_rad]`: the lower one is the door stop
//!   (a push door cannot be pulled, a pull door cannot be pushed), the upper one the wall.
//! - Lever leaf → handle with a return spring at 0 (`handle_spring_stiffness_n_m_per_rad`,
//!   damped at [`DoorConfig::handle_damping_ratio`]) and limits
//!   `[0, handle_range_rad]`.
//! - Latch: while latched the hinge's upper limit is 0 (the bolt in the strike). The bolt
//!   retracts when the handle angle exceeds `unlatch_angle_rad`; it re-engages only when the
//!   leaf is back shut (latch edge within [`DoorConfig::relatch_gap_m`] of the strike) with the
//!   handle back below the unlatch angle. So an opened door stays unlatched after the handle is
//!   released, and a door whose handle is released before the leaf moved is latched again.
//!   `PlantDoor::latched_after` is that rule, applied by both plants after each step.
//!
//! Everything here is engine-neutral; the rapier plant builds the joints as impulse joints with
//! motors (`sim::rapier::door`), the MuJoCo plant as MJCF hinges with a joint equality for the
//! latch (`sim::mujoco::mjcf`).
//!
//! Contacts: the leaf touches the robot only (not the floor, the frame or the targets); the
//! lever has no collision shape, a hand acts on it only through a grasp (its grip point lies
//! inside the hand's own collision box, so a collidable lever could never be grasped).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::handles::{DoorId, WorldBox, WorldBoxKind};
use crate::robot::Force;
use crate::scenario::schema::{Door, HingeSide, Opening};
use crate::sim::PlantError;

/// Parameters of the simulated door that a scenario file does not give, with their reasons.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorConfig {
    /// Upper hinge limit, rad: a wall or door stop at 100° (1.75 rad).
    pub max_opening_rad: f64,
    /// The latch re-engages when the latch edge is within this distance of shut, m (3 mm: a
    /// latch bolt projects about 12 mm, the strike catches it well before the leaf is flush).
    pub relatch_gap_m: f64,
    /// Lever centre line in front of the approach face, m (60 mm, a common lever projection).
    pub handle_standoff_m: f64,
    /// Lever mass, kg (0.3, a zinc lever). Its centre of mass is put on the spindle: a real
    /// lever's weight is balanced by the preload of its return spring, which the scenario's
    /// stiffness does not include.
    pub handle_mass_kg: f64,
    /// Lever grip radius, m (11 mm, a 22 mm bar): for the lever's inertia.
    pub handle_radius_m: f64,
    /// Damping ratio of the lever on its spring (1, critically damped: a lever returns
    /// without bouncing off its stop).
    pub handle_damping_ratio: f64,
    /// Start of the grip region along the lever, as a fraction of its length (0.3: the part
    /// next to the spindle's rose is too close to the leaf for fingers).
    pub grip_start_fraction: f64,
    /// Jamb and head width (face view), m (0.05).
    pub frame_width_m: f64,
    /// Jamb and head depth along the door normal, m (0.12, a wall-thickness frame).
    pub frame_depth_m: f64,
    /// Gap between the leaf and the jambs and head, m (3 mm).
    pub leaf_clearance_m: f64,
    /// Damping of the Coulomb-friction motor, N·m·s/rad (10⁶): large against the leaf's
    /// `I / dt` (≈ 10⁴), so the leaf sticks rigidly until the torque reaches the friction.
    pub friction_stick_damping: f64,
}

impl Default for DoorConfig {
    fn default() -> Self {
        Self {
            max_opening_rad: 1.75,
            relatch_gap_m: 0.003,
            handle_standoff_m: 0.06,
            handle_mass_kg: 0.3,
            handle_radius_m: 0.011,
            handle_damping_ratio: 1.0,
            grip_start_fraction: 0.3,
            frame_width_m: 0.05,
            frame_depth_m: 0.12,
            leaf_clearance_m: 0.003,
            friction_stick_damping: 1e6,
        }
    }
}

/// The door's geometry in the door frame (see the module documentation); pure data from the
/// scenario and the [`DoorConfig`], the same for every trial.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorGeometry {
    /// `t_world_door`.
    pub door_pose: Isometry3<f64>,
    /// Leaf box half extents `[t/2, w/2, h/2]`; the box centre is at `(0, 0, h/2)` in the
    /// leaf frame.
    pub leaf_half_extents: Vector3<f64>,
    /// A point of the hinge line, door frame.
    pub hinge_point: Point3<f64>,
    /// Hinge axis (`±Z`), door frame: positive rotation opens.
    pub hinge_axis: Vector3<f64>,
    /// Handle (lever) frame at rest in the leaf frame; its origin is on the spindle.
    pub handle_in_leaf: Isometry3<f64>,
    /// Lever turning axis (`±X`) in the handle frame: positive rotation turns the grip end
    /// down.
    pub handle_axis: Vector3<f64>,
    /// Unit vector from the spindle to the grip end, handle frame.
    pub lever_direction: Vector3<f64>,
    /// Grip region end points on the lever centre line, handle frame.
    pub grip_start: Point3<f64>,
    pub grip_end: Point3<f64>,
    /// The nominal grasp frame in the handle frame (module documentation).
    pub grasp_in_handle: Isometry3<f64>,
    /// Marker frame in the leaf frame (`t_door_marker` of the file: the leaf frame is the door
    /// frame while shut).
    pub marker_in_leaf: Isometry3<f64>,
    /// Jambs and head: (centre pose, half extents) in the door frame.
    pub frame_boxes: [(Isometry3<f64>, Vector3<f64>); 3],
    /// Leaf opening angle at which the latch re-engages, rad.
    pub relatch_angle_rad: f64,
}

fn invalid(field: &'static str, value: f64, expected: &'static str) -> PlantError {
    PlantError::InvalidConfig {
        field,
        value: value.to_string(),
        expected,
    }
}

impl DoorGeometry {
    /// Lays the door out; rejects values the physics cannot use (the scenario loader reports
    /// them with their file and field first; this guards hand-built doors).
    pub fn new(door: &Door, config: &DoorConfig) -> Result<DoorGeometry, PlantError> {
        let positive = |field, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(value)
            } else {
                Err(invalid(field, value, "a finite value > 0"))
            }
        };
        let non_negative = |field, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(value)
            } else {
                Err(invalid(field, value, "a finite value ≥ 0"))
            }
        };
        let w = positive("door.width_m", door.width_m)?;
        let h = positive("door.height_m", door.height_m)?;
        let t = positive("door.thickness_m", door.thickness_m)?;
        positive("door.leaf_mass_kg", door.leaf_mass_kg)?;
        non_negative(
            "door.hinge_damping_n_m_s_per_rad",
            door.hinge_damping_n_m_s_per_rad,
        )?;
        non_negative("door.hinge_friction_n_m", door.hinge_friction_n_m)?;
        let lever = positive("door.lever_length_m", door.lever_length_m)?;
        let handle_height = positive("door.handle_height_m", door.handle_height_m)?;
        let inset = positive("door.handle_inset_m", door.handle_inset_m)?;
        positive(
            "door.handle_spring_stiffness_n_m_per_rad",
            door.handle_spring_stiffness_n_m_per_rad,
        )?;
        let range = positive("door.handle_range_rad", door.handle_range_rad)?;
        let unlatch = positive("door.unlatch_angle_rad", door.unlatch_angle_rad)?;
        if unlatch >= range {
            return Err(invalid(
                "door.unlatch_angle_rad",
                unlatch,
                "below handle_range_rad",
            ));
        }
        if inset + lever >= w {
            return Err(invalid(
                "door.handle_inset_m",
                inset,
                "handle_inset_m + lever_length_m within the leaf width",
            ));
        }
        let max_open = positive("door_config.max_opening_rad", config.max_opening_rad)?;
        if max_open >= std::f64::consts::PI {
            return Err(invalid(
                "door_config.max_opening_rad",
                max_open,
                "below π (rapier reads angles off a relative rotation)",
            ));
        }
        positive("door_config.relatch_gap_m", config.relatch_gap_m)?;
        positive("door_config.handle_standoff_m", config.handle_standoff_m)?;
        positive("door_config.handle_mass_kg", config.handle_mass_kg)?;
        positive("door_config.handle_radius_m", config.handle_radius_m)?;
        positive(
            "door_config.handle_damping_ratio",
            config.handle_damping_ratio,
        )?;
        positive("door_config.frame_width_m", config.frame_width_m)?;
        positive("door_config.frame_depth_m", config.frame_depth_m)?;
        non_negative("door_config.leaf_clearance_m", config.leaf_clearance_m)?;
        positive(
            "door_config.friction_stick_damping",
            config.friction_stick_damping,
        )?;
        let fraction = config.grip_start_fraction;
        if !(fraction.is_finite() && (0.0..1.0).contains(&fraction)) {
            return Err(invalid(
                "door_config.grip_start_fraction",
                fraction,
                "a fraction in [0, 1)",
            ));
        }
        let bad_pose = |field, spec: &crate::scenario::PoseSpec| PlantError::InvalidConfig {
            field,
            value: format!("{spec:?}"),
            expected: "a finite position and a unit [x, y, z, w] quaternion",
        };
        let door_pose = crate::scenario::pose_of(&door.pose)
            .filter(|p| p.translation.vector.iter().all(|x| x.is_finite()))
            .ok_or_else(|| bad_pose("door.pose", &door.pose))?;
        let marker_in_leaf = crate::scenario::pose_of(&door.marker.pose)
            .filter(|p| p.translation.vector.iter().all(|x| x.is_finite()))
            .ok_or_else(|| bad_pose("door.marker.pose", &door.marker.pose))?;

        // +1 when the hinge is on the +Y (right) side.
        let hinge_sign = match door.hinge_side {
            HingeSide::Right => 1.0,
            HingeSide::Left => -1.0,
        };
        // The face the leaf swings toward: −X for push, +X for pull.
        let swing_sign = match door.opening {
            Opening::Push => -1.0,
            Opening::Pull => 1.0,
        };
        let hinge_point = Point3::new(swing_sign * 0.5 * t, hinge_sign * 0.5 * w, 0.0);
        // A rotation +θ about +Z moves the latch edge (at −hinge_sign · w from the hinge)
        // toward +X when hinge_sign > 0: the axis is +Z for (right, pull) and (left, push).
        let hinge_axis = Vector3::z() * (hinge_sign * swing_sign);

        let latch_edge_y = -hinge_sign * 0.5 * w;
        let spindle = Point3::new(
            0.5 * t + config.handle_standoff_m,
            latch_edge_y + hinge_sign * inset,
            handle_height,
        );
        let handle_in_leaf = Isometry3::from_parts(
            Translation3::from(spindle.coords),
            UnitQuaternion::identity(),
        );
        let lever_direction = Vector3::y() * hinge_sign;
        // Rotation +θ about +X moves a point at +Y up; the grip end must go down.
        let handle_axis = Vector3::x() * (-hinge_sign);
        let grip_start = Point3::from(lever_direction * (fraction * lever));
        let grip_end = Point3::from(lever_direction * lever);
        let grasp_rotation = {
            let x = lever_direction;
            let z = -Vector3::z();
            let y = z.cross(&x);
            UnitQuaternion::from_matrix(&nalgebra::Matrix3::from_columns(&[x, y, z]))
        };
        let grasp_in_handle = Isometry3::from_parts(
            Translation3::from(nalgebra::center(&grip_start, &grip_end).coords),
            grasp_rotation,
        );

        let fw = config.frame_width_m;
        let gap = config.leaf_clearance_m;
        let top = h + gap + fw;
        let jamb_half = Vector3::new(0.5 * config.frame_depth_m, 0.5 * fw, 0.5 * top);
        let jamb_y = 0.5 * w + gap + 0.5 * fw;
        let head_half = Vector3::new(0.5 * config.frame_depth_m, 0.5 * w + gap + fw, 0.5 * fw);
        let frame_boxes = [
            (Isometry3::translation(0.0, jamb_y, 0.5 * top), jamb_half),
            (Isometry3::translation(0.0, -jamb_y, 0.5 * top), jamb_half),
            (
                Isometry3::translation(0.0, 0.0, h + gap + 0.5 * fw),
                head_half,
            ),
        ];
        // The latch edge is `w` from the hinge line (and t across): chord ≈ angle · radius.
        let latch_radius = (w * w + t * t).sqrt();
        Ok(DoorGeometry {
            door_pose,
            leaf_half_extents: Vector3::new(0.5 * t, 0.5 * w, 0.5 * h),
            hinge_point,
            hinge_axis,
            handle_in_leaf,
            handle_axis,
            lever_direction,
            grip_start,
            grip_end,
            grasp_in_handle,
            marker_in_leaf,
            frame_boxes,
            relatch_angle_rad: config.relatch_gap_m / latch_radius,
        })
    }

    /// The nominal grasp frame in the door frame with the door shut and the lever at rest.
    pub fn grasp_in_door(&self) -> Isometry3<f64> {
        self.handle_in_leaf * self.grasp_in_handle
    }

    /// The [`DoorState`] of a leaf and lever at these world poses, from the joint read-out
    /// `[opening angle, its rate, lever angle, its rate]` (rad, rad/s) and the latch.
    pub(crate) fn state_at(
        &self,
        leaf: Isometry3<f64>,
        handle: Isometry3<f64>,
        [opening, opening_rate, turn, turn_rate]: [f64; 4],
        latched: bool,
    ) -> DoorState {
        DoorState {
            opening_angle_rad: opening,
            opening_rate_rad_per_s: opening_rate,
            handle_angle_rad: turn,
            handle_rate_rad_per_s: turn_rate,
            latched,
            leaf_pose: leaf,
            handle_pose: handle,
            grip_start: handle * self.grip_start,
            grip_end: handle * self.grip_end,
            grasp_pose: handle * self.grasp_in_handle,
            marker_pose: leaf * self.marker_in_leaf,
        }
    }

    /// The leaf frame in the door frame at opening angle `angle` (rotation about the hinge).
    pub fn leaf_in_door(&self, angle: f64) -> Isometry3<f64> {
        let rotation = UnitQuaternion::from_scaled_axis(self.hinge_axis * angle);
        let p = self.hinge_point.coords;
        Isometry3::from_parts(Translation3::from(p - rotation * p), rotation)
    }

    /// Appends the leaf box, with the leaf frame at `leaf` (world), and the frame boxes.
    pub(crate) fn boxes_into(&self, leaf: &Isometry3<f64>, id: DoorId, out: &mut Vec<WorldBox>) {
        let half = self.leaf_half_extents;
        out.push(WorldBox {
            pose: leaf * Isometry3::translation(0.0, 0.0, half.z),
            half_extents: half,
            kind: WorldBoxKind::DoorLeaf(id),
        });
        for (centre, half) in &self.frame_boxes {
            out.push(WorldBox {
                pose: self.door_pose * centre,
                half_extents: *half,
                kind: WorldBoxKind::DoorFrame(id),
            });
        }
    }
}

/// The lever's mass properties, the same on every backend: a bar from the spindle along the
/// lever with its centre of mass on the spindle ([`DoorConfig::handle_mass_kg`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LeverInertia {
    pub mass: f64,
    /// Principal inertias about the spindle, handle frame axes.
    pub diagonal: Vector3<f64>,
    /// Viscous damping of the return spring at [`DoorConfig::handle_damping_ratio`].
    pub spring_damping: f64,
}

impl LeverInertia {
    pub fn of(door: &Door, config: &DoorConfig, geometry: &DoorGeometry) -> LeverInertia {
        let m = config.handle_mass_kg;
        let l = door.lever_length_m;
        let r = config.handle_radius_m;
        let across = m * l * l / 3.0;
        let along = 0.5 * m * r * r;
        let d = geometry.lever_direction.abs();
        let inertia = |axis: f64| across + (along - across) * axis;
        let k = door.handle_spring_stiffness_n_m_per_rad;
        LeverInertia {
            mass: m,
            diagonal: Vector3::new(inertia(d.x), inertia(d.y), inertia(d.z)),
            // The lever turns about an axis across the bar.
            spring_damping: 2.0 * config.handle_damping_ratio * (k * across).sqrt(),
        }
    }
}

/// What the plant reports about a door after each step. All poses are in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoorState {
    /// Leaf opening angle, rad, positive in the opening direction (0 shut).
    pub opening_angle_rad: f64,
    /// Its rate, rad/s.
    pub opening_rate_rad_per_s: f64,
    /// Lever angle, rad, positive turned (0 at rest).
    pub handle_angle_rad: f64,
    pub handle_rate_rad_per_s: f64,
    /// The latch bolt holds the leaf shut.
    pub latched: bool,
    /// Leaf frame (the door frame while shut).
    pub leaf_pose: Isometry3<f64>,
    /// Lever frame, origin on the spindle.
    pub handle_pose: Isometry3<f64>,
    /// Grip region end points (lever centre line).
    pub grip_start: Point3<f64>,
    pub grip_end: Point3<f64>,
    /// The nominal grasp frame (a palm frame here grasps).
    pub grasp_pose: Isometry3<f64>,
    /// The fiducial marker frame.
    pub marker_pose: Isometry3<f64>,
}

/// A door as a plant holds it apart from the engine's bodies and joints: its geometry, its
/// latch and the wrenches applied to its leaf and lever. Both plants keep one per door, in the
/// order the doors were added, beside their own bodies for it.
#[derive(Debug, Clone)]
pub(crate) struct PlantDoor {
    pub geometry: DoorGeometry,
    pub unlatch_angle_rad: f64,
    /// The latch bolt holds the leaf shut (the state after the last step).
    pub latched: bool,
    /// External wrenches (world axes, moment about the leaf / handle frame origin).
    pub leaf_wrench: Option<Force>,
    pub handle_wrench: Option<Force>,
}

impl PlantDoor {
    /// The door of a scenario, shut and latched, with no wrench.
    pub fn new(door: &Door, config: &DoorConfig) -> Result<PlantDoor, PlantError> {
        Ok(PlantDoor {
            geometry: DoorGeometry::new(door, config)?,
            unlatch_angle_rad: door.unlatch_angle_rad,
            latched: true,
            leaf_wrench: None,
            handle_wrench: None,
        })
    }

    /// The latch after a step that left the leaf at `opening` and the lever at `turn` (rad):
    /// retract past the unlatch angle, re-engage when shut with the lever back (module
    /// documentation).
    pub fn latched_after(&self, opening: f64, turn: f64) -> bool {
        if self.latched {
            turn <= self.unlatch_angle_rad
        } else {
            turn <= self.unlatch_angle_rad && opening <= self.geometry.relatch_angle_rad
        }
    }

    /// The start of a trial: latched, no wrenches (the engine shuts the leaf and rests the
    /// lever).
    pub fn restart(&mut self) {
        self.latched = true;
        self.leaf_wrench = None;
        self.handle_wrench = None;
    }
}
