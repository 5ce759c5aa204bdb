//! The head camera: field of view, range, frame rate, and when the marker is detected.
//!
//! A marker is detected when all of the following hold, tested in this order (the first that
//! fails is the reported reason, cheapest tests first, ray casts last):
//!
//! 1. **In view**: all four corners project inside the image. For a pinhole camera with the
//!    optical axis along camera X, a point `p` is inside when `p.x > 0`,
//!    `|p.y| ≤ p.x · tan(h_fov/2)` and `|p.z| ≤ p.x · tan(v_fov/2)`. All four, because a
//!    square-fiducial detector needs every corner to fit its homography.
//! 2. **In range**: the distance `d` from the camera centre to the marker centre is at most
//!    `max_range_m`.
//! 3. **Not too oblique**: the viewing angle `θ`, between the marker normal (marker X) and the
//!    line of sight from the marker centre to the camera, is below `max_viewing_angle_rad`.
//!    A marker seen from behind has `θ > π/2` and fails here.
//! 4. **Not occluded**: the segment from the camera centre to each of the four corners meets
//!    no occluder. Each segment stops [`OCCLUSION_STOP_SHORT_M`] before its corner, so the
//!    surface the marker is printed on does not hide the marker.

use nalgebra::{Point3, Vector3};

use super::occluders::{OccluderHandle, Occluders};
use crate::pose::Pose;

/// How far before a marker corner the occlusion ray stops: 1 mm, well below any occluder's
/// thickness and above the float error of a corner lying on the leaf surface.
pub const OCCLUSION_STOP_SHORT_M: f64 = 1e-3;

/// Why the marker was not detected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HiddenReason {
    /// A corner lies outside the horizontal or vertical field of view (or behind the camera).
    OutOfView,
    /// The marker centre is farther than the camera's range.
    TooFar,
    /// The viewing angle reaches the noise model's `max_viewing_angle_rad`.
    TooOblique,
    /// A ray to a corner is blocked; `by` is the first blocker in insertion order.
    Occluded { by: OccluderHandle },
}

/// The outcome of one camera frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Visibility {
    /// Detected, seen from `distance_m` at `viewing_angle_rad`.
    Visible {
        distance_m: f64,
        viewing_angle_rad: f64,
    },
    NotVisible(HiddenReason),
}

impl Visibility {
    pub fn is_visible(&self) -> bool {
        matches!(self, Visibility::Visible { .. })
    }
}

/// A square marker rigidly attached to an object: `T_object_marker` and its corners.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerGeometry {
    /// Marker frame in the object frame (for a door, the scenario's `marker.pose`).
    pub t_object_marker: Pose,
    /// The four corners in the marker frame: `(0, ±s/2, ±s/2)`.
    pub corners_in_marker: [Point3<f64>; 4],
}

impl MarkerGeometry {
    pub fn new(t_object_marker: Pose, size_m: f64) -> Self {
        let h = 0.5 * size_m;
        Self {
            t_object_marker,
            corners_in_marker: [
                Point3::new(0.0, h, h),
                Point3::new(0.0, -h, h),
                Point3::new(0.0, -h, -h),
                Point3::new(0.0, h, -h),
            ],
        }
    }
}

/// The head camera's geometry and timing.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraModel {
    tan_half_horizontal: f64,
    tan_half_vertical: f64,
    max_range_m: f64,
    max_viewing_angle_rad: f64,
    /// Base ticks per camera frame.
    tick_divisor: u64,
    /// Camera period, seconds.
    period_s: f64,
}

impl CameraModel {
    /// From validated parameters; `tick_divisor` base ticks of `step_s` make one frame.
    pub fn new(
        horizontal_fov_rad: f64,
        vertical_fov_rad: f64,
        max_range_m: f64,
        max_viewing_angle_rad: f64,
        tick_divisor: u64,
        step_s: f64,
    ) -> Self {
        Self {
            tan_half_horizontal: (0.5 * horizontal_fov_rad).tan(),
            tan_half_vertical: (0.5 * vertical_fov_rad).tan(),
            max_range_m,
            max_viewing_angle_rad,
            tick_divisor,
            period_s: tick_divisor as f64 * step_s,
        }
    }

    /// Base ticks per camera frame.
    pub fn tick_divisor(&self) -> u64 {
        self.tick_divisor
    }

    /// Seconds between frames.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Frames are taken at ticks 0, n, 2n, … for the divisor n.
    pub fn is_frame_tick(&self, tick: u64) -> bool {
        tick.is_multiple_of(self.tick_divisor)
    }

    fn in_view(&self, p: &Point3<f64>) -> bool {
        p.x > 0.0
            && p.y.abs() <= p.x * self.tan_half_horizontal
            && p.z.abs() <= p.x * self.tan_half_vertical
    }

    /// Whether the marker at `t_world_marker` is detected from `t_world_camera` (module doc).
    pub fn visibility(
        &self,
        t_world_camera: &Pose,
        t_world_marker: &Pose,
        marker: &MarkerGeometry,
        occluders: &Occluders,
    ) -> Visibility {
        let t_camera_marker = t_world_camera.inverse() * t_world_marker;
        if !marker
            .corners_in_marker
            .iter()
            .all(|c| self.in_view(&(t_camera_marker * c)))
        {
            return Visibility::NotVisible(HiddenReason::OutOfView);
        }
        let camera = Point3::from(t_world_camera.translation.vector);
        let centre = Point3::from(t_world_marker.translation.vector);
        let to_camera = camera - centre;
        let distance_m = to_camera.norm();
        if distance_m > self.max_range_m {
            return Visibility::NotVisible(HiddenReason::TooFar);
        }
        let normal = t_world_marker.rotation * Vector3::x();
        // In view implies the centre is in front of the camera, so distance_m > 0.
        let cos_angle = (normal.dot(&to_camera) / distance_m).clamp(-1.0, 1.0);
        let viewing_angle_rad = cos_angle.acos();
        if viewing_angle_rad >= self.max_viewing_angle_rad {
            return Visibility::NotVisible(HiddenReason::TooOblique);
        }
        for corner in &marker.corners_in_marker {
            let corner_world = t_world_marker * corner;
            if let Some(by) =
                occluders.first_blocker(&camera, &corner_world, OCCLUSION_STOP_SHORT_M)
            {
                return Visibility::NotVisible(HiddenReason::Occluded { by });
            }
        }
        Visibility::Visible {
            distance_m,
            viewing_angle_rad,
        }
    }
}
