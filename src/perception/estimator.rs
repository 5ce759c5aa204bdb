//! [`FiducialEstimator`]: the camera, noise and filter run at the camera rate, plus the
//! operator's manual override.
//!
//! Each base tick the trial loop calls [`FiducialEstimator::observe`] with the ground-truth
//! pose of the object the marker is on (read from the plant by the trial runner, never by the
//! assistance stack) and the camera's world pose. On frame ticks (every
//! [`FiducialEstimator::tick_divisor`]-th tick, starting at tick 0) it decides visibility,
//! samples a measurement when the marker is visible and filters it; on other ticks it does
//! nothing. The estimate is available only while the latest frame saw the marker, or while an
//! override is set.
//!
//! **Filter reset**: when the marker has been unseen for more than [`FILTER_RESET_AFTER_S`],
//! the next detection restarts the filter from that measurement. Short dropouts (an arm
//! passing through the view for a few frames) keep the smoothed state; after a long one the
//! object may have moved (a door swinging), and smoothing from the stale state would drag the
//! estimate through wrong poses for several time constants.

use rand_chacha::ChaCha8Rng;

use super::camera::{CameraModel, MarkerGeometry, Visibility};
use super::filter::PoseFilter;
use super::noise::NoiseModel;
use super::occluders::Occluders;
use crate::pose::Pose;
use crate::scenario::{Scenario, WorldObject, camera_tick_divisor, pose_of};

/// Unseen time after which the filter restarts from the next detection: 0.5 s, about 15
/// frames at 30 Hz.
pub const FILTER_RESET_AFTER_S: f64 = 0.5;

/// Why an estimator cannot be built from a scenario.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PerceptionError {
    #[error("objects[{index}] is not a door (only doors carry a fiducial marker)")]
    NotADoor { index: usize },
    #[error("objects[{index}] does not exist ({count} object(s))")]
    NoSuchObject { index: usize, count: usize },
    #[error(
        "head_camera.rate_hz = {rate_hz} Hz: its period is not a whole number of {step_us} µs steps"
    )]
    RateNotDivisor { rate_hz: f64, step_us: u32 },
    #[error("{field}: {reason}")]
    InvalidParameter { field: &'static str, reason: String },
}

/// Where the current estimate comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstimateSource {
    /// The filtered camera estimate of the frame at `frame_tick`.
    Camera { frame_tick: u64 },
    /// The operator's manual override.
    Override,
}

/// An object pose estimate in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiducialEstimate {
    /// The marker pose, `T_world_marker`.
    pub t_world_marker: Pose,
    /// The object pose derived through the known marker placement:
    /// `T_world_object = T_world_marker · T_object_marker⁻¹`. For a door this is the leaf's
    /// frame (the scenario's door frame while the leaf is shut).
    pub t_world_object: Pose,
    pub source: EstimateSource,
}

/// Fiducial marker pose estimation from the head camera (module doc).
#[derive(Debug, Clone)]
pub struct FiducialEstimator {
    camera: CameraModel,
    noise: NoiseModel,
    marker: MarkerGeometry,
    t_marker_object: Pose,
    filter: PoseFilter,
    reset_after_ticks: u64,
    last_seen_tick: Option<u64>,
    last_frame_tick: Option<u64>,
    visibility: Option<Visibility>,
    measurement: Option<Pose>,
    override_t_world_marker: Option<Pose>,
}

impl FiducialEstimator {
    /// The estimator for the marker of door `objects[object_index]` of a validated scenario.
    pub fn for_door(scenario: &Scenario, object_index: usize) -> Result<Self, PerceptionError> {
        let door = match scenario.objects.get(object_index) {
            Some(WorldObject::Door(door)) => door,
            Some(_) => {
                return Err(PerceptionError::NotADoor {
                    index: object_index,
                });
            }
            None => {
                return Err(PerceptionError::NoSuchObject {
                    index: object_index,
                    count: scenario.objects.len(),
                });
            }
        };
        let t_door_marker =
            pose_of(&door.marker.pose).ok_or_else(|| PerceptionError::InvalidParameter {
                field: "marker.pose.orientation_xyzw",
                reason: "not a unit quaternion".to_string(),
            })?;
        let camera = &scenario.head_camera;
        let noise = &scenario.fiducial_noise;
        let step_us = scenario.time.step_us;
        let divisor = camera_tick_divisor(camera.rate_hz, step_us).ok_or(
            PerceptionError::RateNotDivisor {
                rate_hz: camera.rate_hz,
                step_us,
            },
        )?;
        let step_s = f64::from(step_us) * 1e-6;
        for (field, value) in [
            ("head_camera.max_range_m", camera.max_range_m),
            ("marker.size_m", door.marker.size_m),
            (
                "fiducial_noise.max_viewing_angle_rad",
                noise.max_viewing_angle_rad,
            ),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(PerceptionError::InvalidParameter {
                    field,
                    reason: format!("{value} is not a positive finite number"),
                });
            }
        }
        if !(noise.filter_time_constant_s.is_finite() && noise.filter_time_constant_s >= 0.0) {
            return Err(PerceptionError::InvalidParameter {
                field: "fiducial_noise.filter_time_constant_s",
                reason: format!(
                    "{} is not a non-negative finite number",
                    noise.filter_time_constant_s
                ),
            });
        }
        let camera_model = CameraModel::new(
            camera.horizontal_fov_rad,
            camera.vertical_fov_rad,
            camera.max_range_m,
            noise.max_viewing_angle_rad,
            divisor,
            step_s,
        );
        Ok(Self::new(
            camera_model,
            NoiseModel::from(noise),
            MarkerGeometry::new(t_door_marker, door.marker.size_m),
            noise.filter_time_constant_s,
            step_s,
        ))
    }

    /// From parts; `step_s` is the base tick.
    pub fn new(
        camera: CameraModel,
        noise: NoiseModel,
        marker: MarkerGeometry,
        filter_time_constant_s: f64,
        step_s: f64,
    ) -> Self {
        let filter = PoseFilter::new(filter_time_constant_s, camera.period_s());
        let reset_after_ticks = (FILTER_RESET_AFTER_S / step_s).ceil() as u64;
        Self {
            t_marker_object: marker.t_object_marker.inverse(),
            camera,
            noise,
            marker,
            filter,
            reset_after_ticks,
            last_seen_tick: None,
            last_frame_tick: None,
            visibility: None,
            measurement: None,
            override_t_world_marker: None,
        }
    }

    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    pub fn noise(&self) -> &NoiseModel {
        &self.noise
    }

    pub fn marker(&self) -> &MarkerGeometry {
        &self.marker
    }

    pub fn filter(&self) -> &PoseFilter {
        &self.filter
    }

    /// Base ticks per camera frame.
    pub fn tick_divisor(&self) -> u64 {
        self.camera.tick_divisor()
    }

    /// Runs one base tick. On a frame tick, returns the frame's visibility (and, if visible,
    /// samples and filters a measurement drawing six normals from `rng`); otherwise returns
    /// `None` and changes nothing. `t_world_object` is the ground-truth pose of the object the
    /// marker is on. Allocation-free.
    pub fn observe(
        &mut self,
        tick: u64,
        t_world_camera: &Pose,
        t_world_object: &Pose,
        occluders: &Occluders,
        rng: &mut ChaCha8Rng,
    ) -> Option<Visibility> {
        if !self.camera.is_frame_tick(tick) {
            return None;
        }
        let t_world_marker = t_world_object * self.marker.t_object_marker;
        let visibility =
            self.camera
                .visibility(t_world_camera, &t_world_marker, &self.marker, occluders);
        self.last_frame_tick = Some(tick);
        self.visibility = Some(visibility);
        match visibility {
            Visibility::Visible {
                distance_m,
                viewing_angle_rad,
            } => {
                if self
                    .last_seen_tick
                    .is_some_and(|seen| tick.saturating_sub(seen) > self.reset_after_ticks)
                {
                    self.filter.reset();
                }
                let z = self
                    .noise
                    .measure(&t_world_marker, distance_m, viewing_angle_rad, rng);
                self.filter.filter(&z);
                self.measurement = Some(z);
                self.last_seen_tick = Some(tick);
            }
            Visibility::NotVisible(_) => self.measurement = None,
        }
        Some(visibility)
    }

    /// The visibility of the latest frame (`None` before the first).
    pub fn visibility(&self) -> Option<Visibility> {
        self.visibility
    }

    /// The latest frame's raw (unfiltered) marker measurement, when it saw the marker.
    pub fn measurement(&self) -> Option<&Pose> {
        self.measurement.as_ref()
    }

    /// The current estimate: the override if set, else the filtered camera estimate when the
    /// latest frame saw the marker, else `None`.
    pub fn estimate(&self) -> Option<FiducialEstimate> {
        if let Some(t_world_marker) = self.override_t_world_marker {
            return Some(self.estimate_from(t_world_marker, EstimateSource::Override));
        }
        let frame_tick = self.last_frame_tick?;
        self.measurement?;
        let t_world_marker = *self.filter.state()?;
        Some(self.estimate_from(t_world_marker, EstimateSource::Camera { frame_tick }))
    }

    /// The filtered camera estimate from the last frame that saw the marker, however old, with
    /// that frame's tick; ignores the override. For displaying a stale "last seen" pose.
    pub fn last_camera_estimate(&self) -> Option<FiducialEstimate> {
        let frame_tick = self.last_seen_tick?;
        let t_world_marker = *self.filter.state()?;
        Some(self.estimate_from(t_world_marker, EstimateSource::Camera { frame_tick }))
    }

    fn estimate_from(&self, t_world_marker: Pose, source: EstimateSource) -> FiducialEstimate {
        FiducialEstimate {
            t_world_marker,
            t_world_object: t_world_marker * self.t_marker_object,
            source,
        }
    }

    /// The operator drags the virtual object onto the point cloud: `t_world_object` replaces
    /// the camera estimate until [`Self::clear_override`]. The camera keeps running and
    /// filtering underneath.
    pub fn set_override(&mut self, t_world_object: &Pose) {
        self.override_t_world_marker = Some(t_world_object * self.marker.t_object_marker);
    }

    pub fn clear_override(&mut self) {
        self.override_t_world_marker = None;
    }

    pub fn is_overridden(&self) -> bool {
        self.override_t_world_marker.is_some()
    }
}
