//! Grasping a door lever (DESIGN §6.3).
//!
//! Closing a gripper ([`crate::sim::Plant::set_gripper`] with
//! [`crate::sim::GripperCommand::Closed`], on the open → closed transition) tries to grasp the
//! nearest door lever. The palm frame (`LEFT_PALM` / `RIGHT_PALM` by default,
//! [`GraspConfig::palm_frames`]) must be within [`GraspConfig::position_tolerance_m`] of the
//! lever's grip region (the segment of its centre line a hand can close on,
//! [`super::door::DoorGeometry`]) and its grasp axis within
//! [`GraspConfig::orientation_tolerance_rad`] of the lever's line. Then the plant attaches the
//! hand's body to the lever at their current relative pose (rapier: a fixed joint; MuJoCo: a
//! weld equality), so the attachment itself moves nothing; otherwise the gripper closes on
//! nothing and the attempt is reported as missed with the distance and angle that were off.
//! Opening the gripper removes the attachment: nothing else changes, so the release gives the
//! hand no velocity kick. This file is the test both plants run: [`grasp_offset`],
//! [`GraspConfig::accepts`] and the search for the nearest lever.
//!
//! Tolerances (our choices, not from the paper): 2 cm, about the slack with which the fingers of
//! a 9 cm wide hand still close around a 22 mm bar that is off the palm centre; 20° between
//! the hand's wrap axis and the bar, a misalignment an operator would see and correct.

use nalgebra::{Isometry3, Point3, Vector3};

use super::door::DoorState;
use super::handles::DoorId;

/// Grasp settings of the plant (the scenario file does not give them).
#[derive(Debug, Clone, PartialEq)]
pub struct GraspConfig {
    /// Largest distance from the palm frame origin to the grip region, m (0.02).
    pub position_tolerance_m: f64,
    /// Largest angle between the palm's grasp axis and the lever's line, rad (0.35, 20°).
    pub orientation_tolerance_rad: f64,
    /// The palm frames of the left and right hand.
    pub palm_frames: [String; 2],
    /// The axis a closed hand wraps around, in the palm frame (X: across the knuckles of the
    /// nadia hand, whose palm Z points out of the palm). Direction-free: either way round
    /// grips the bar.
    pub grasp_axis_in_palm: Vector3<f64>,
}

impl Default for GraspConfig {
    fn default() -> Self {
        Self {
            position_tolerance_m: 0.02,
            orientation_tolerance_rad: 0.35,
            palm_frames: ["LEFT_PALM".into(), "RIGHT_PALM".into()],
            grasp_axis_in_palm: Vector3::x(),
        }
    }
}

/// How far a palm is from a lever's grip region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspOffset {
    /// Distance from the palm frame origin to the grip segment, m.
    pub distance_m: f64,
    /// Angle between the palm's grasp axis and the lever's line, rad, in `[0, π/2]`.
    pub angle_rad: f64,
}

/// What the last close of a gripper did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GraspOutcome {
    /// The hand holds the lever of `door`.
    Attached { door: DoorId, offset: GraspOffset },
    /// The gripper closed on nothing. `nearest` is the closest lever and how far off it was
    /// (`None` when the world has no door).
    Missed {
        nearest: Option<(DoorId, GraspOffset)>,
    },
}

/// One close of a gripper: when and what happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspAttempt {
    /// Tick at which the gripper closed.
    pub tick: u64,
    pub outcome: GraspOutcome,
}

impl GraspAttempt {
    /// Whether the close attached the hand to a lever.
    pub fn attached(&self) -> bool {
        matches!(self.outcome, GraspOutcome::Attached { .. })
    }
}

/// The offset of a palm frame from a grip segment `[start, end]` (world points): distance
/// from the palm origin to the nearest point of the segment, and the angle between the palm's
/// grasp axis (`axis_in_palm`, unit) and the segment's line.
pub fn grasp_offset(
    palm: &Isometry3<f64>,
    axis_in_palm: &Vector3<f64>,
    start: &Point3<f64>,
    end: &Point3<f64>,
) -> GraspOffset {
    let p = Point3::from(palm.translation.vector);
    let segment = end - start;
    let length2 = segment.norm_squared();
    let s = if length2 > 0.0 {
        ((p - start).dot(&segment) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let nearest = start + segment * s;
    let axis = palm.rotation * axis_in_palm;
    let angle_rad = if length2 > 0.0 {
        let cos = (axis.dot(&segment) / (axis.norm() * length2.sqrt())).abs();
        cos.min(1.0).acos()
    } else {
        0.0
    };
    GraspOffset {
        distance_m: (p - nearest).norm(),
        angle_rad,
    }
}

impl GraspConfig {
    /// Whether `offset` is close enough to grasp.
    pub fn accepts(&self, offset: &GraspOffset) -> bool {
        offset.distance_m <= self.position_tolerance_m
            && offset.angle_rad <= self.orientation_tolerance_rad
    }
}

/// The closest lever to `palm` among `doors` (in door order) and its offset; ties go to the
/// lower door index, `None` without doors.
pub(crate) fn nearest_lever(
    palm: &Isometry3<f64>,
    grasp_axis_in_palm: &Vector3<f64>,
    doors: impl Iterator<Item = DoorState>,
) -> Option<(DoorId, GraspOffset)> {
    let mut best: Option<(DoorId, GraspOffset)> = None;
    for (i, state) in doors.enumerate() {
        let offset = grasp_offset(palm, grasp_axis_in_palm, &state.grip_start, &state.grip_end);
        if best.is_none_or(|(_, b)| offset.distance_m < b.distance_m) {
            best = Some((DoorId(i), offset));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn offset_is_distance_to_segment_and_line_angle() {
        let start = Point3::new(0.0, 0.0, 0.0);
        let end = Point3::new(0.1, 0.0, 0.0);
        // Beside the middle, axis along the bar reversed: distance 0.03, angle 0.
        let palm = Isometry3::from_parts(
            Translation3::new(0.05, 0.03, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
        );
        let o = grasp_offset(&palm, &Vector3::x(), &start, &end);
        assert!((o.distance_m - 0.03).abs() < 1e-15);
        assert!(o.angle_rad.abs() < 1e-7);
        // Past the end: distance to the end point; axis turned 0.3 rad.
        let palm = Isometry3::from_parts(
            Translation3::new(0.14, 0.0, 0.03),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3),
        );
        let o = grasp_offset(&palm, &Vector3::x(), &start, &end);
        assert!((o.distance_m - 0.05).abs() < 1e-15);
        assert!((o.angle_rad - 0.3).abs() < 1e-12);
    }
}
