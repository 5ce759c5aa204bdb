//! The demonstrator (DESIGN §7): the person who records the training demonstrations in
//! simulation (paper §IV-A: fewer than 30, "done in different ways", precision not required),
//! and whose reaches the scripted operator of the assisted runs imitates. Its hand moves by
//! minimum-jerk reaches bent by a random bulge ([`HumanReach`]) or by superposed tracked
//! submovements ([`Submovements`]); [`TimedStream`] streams any such motion, a function of
//! time, as an [`Operator`].

use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;

use super::motor::{TRACKER_RATE_HZ, TrackedReach};
use super::{Command, DisplayedScene, Operator};
use crate::control::{FrameTarget, IkTargets, MinimumJerkPose};
use crate::pose::{Pose, pose_from_parts, so3_log};
use crate::random::uniform;

/// How the demonstrator varies its demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct DemonstrationSpec {
    /// Demonstrations per task. Default 20 (paper: fewer than 30 in all), the number of door
    /// reaches each task's ProMP is learned from.
    pub per_task: usize,
    pub seed: u64,
    /// Start positions within this distance of a scenario start pose (uniform square), m.
    /// Default 0.04.
    pub position_jitter_m: f64,
    /// Headings within this of a start pose's, rad. Default 0.1.
    pub yaw_jitter_rad: f64,
    /// Reach durations, uniform, s. Default 1.6–2.4 (a 0.4 m reach at human pace).
    pub duration_s: (f64, f64),
    /// Standard deviation of each component of the mid-reach bulge, m. Default 0.03.
    pub bulge_sd_m: f64,
}

impl Default for DemonstrationSpec {
    fn default() -> Self {
        DemonstrationSpec {
            per_task: 20,
            seed: 1,
            position_jitter_m: 0.04,
            yaw_jitter_rad: 0.1,
            duration_s: (1.6, 2.4),
            bulge_sd_m: 0.03,
        }
    }
}

/// A demonstrator's or scripted operator's reach: minimum jerk from `start` to `goal` in
/// `duration` s, its path bent by `bulge` at mid-reach (`16 τ²(1 − τ)²`, zero at both ends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanReach {
    pub start: Pose,
    pub goal: Pose,
    pub duration: f64,
    pub bulge: Vector3<f64>,
}

impl HumanReach {
    /// A reach with a duration and a bulge drawn from `spec`'s ranges.
    pub fn draw(
        start: Pose,
        goal: Pose,
        spec: &DemonstrationSpec,
        rng: &mut ChaCha8Rng,
    ) -> HumanReach {
        let duration = uniform(rng, spec.duration_s.0, spec.duration_s.1);
        let bulge = Vector3::from_fn(|_, _| spec.bulge_sd_m * crate::random::standard_normal(rng));
        HumanReach {
            start,
            goal,
            duration,
            bulge,
        }
    }

    /// The hand at `t` s from the start (held at the goal afterwards), with its velocities.
    pub fn target(&self, t: f64) -> FrameTarget {
        let segment = MinimumJerkPose {
            start: self.start,
            end: self.goal,
            duration: self.duration,
        };
        let s = segment.sample(t);
        let tau = (t / self.duration).clamp(0.0, 1.0);
        let bump = 16.0 * tau * tau * (1.0 - tau) * (1.0 - tau);
        let dbump = if (0.0..1.0).contains(&tau) {
            32.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / self.duration
        } else {
            0.0
        };
        FrameTarget {
            position: Some(s.pose.translation.vector + self.bulge * bump),
            orientation: Some(s.pose.rotation),
            linear_velocity: s.linear_velocity + self.bulge * dbump,
            angular_velocity: s.angular_velocity,
        }
    }

    /// The hand's pose at `t`.
    pub fn pose(&self, t: f64) -> Pose {
        self.target(t).to_pose()
    }
}

/// A hand moving by superposed submovements (Flash & Henis 1991): each reach's displacement from
/// its own start, added from its start time on, so the hand does not stop between them.
pub struct Submovements {
    pub origin: Pose,
    /// (start time, plan start, tracked reach).
    pub reaches: Vec<(f64, Pose, TrackedReach)>,
}

impl Submovements {
    /// When the last submovement ends, s.
    pub fn end_s(&self) -> f64 {
        self.reaches
            .iter()
            .map(|(t0, _, r)| t0 + r.duration_s())
            .fold(0.0, f64::max)
    }

    /// The hand at `t`.
    pub fn pose(&self, t: f64) -> Pose {
        let mut position = self.origin.translation.vector;
        let mut rotation = self.origin.rotation;
        for (t0, start, reach) in &self.reaches {
            if t < *t0 {
                continue;
            }
            let p = reach.pose_at(t - t0);
            position += p.translation.vector - start.translation.vector;
            rotation = p.rotation * start.rotation.inverse() * rotation;
        }
        pose_from_parts(position, rotation)
    }

    /// The streamed target at `t`, its velocity by a backward difference over one tracker
    /// sample (the tracker gives poses only).
    pub fn target(&self, t: f64) -> FrameTarget {
        let dt = 1.0 / TRACKER_RATE_HZ;
        let now = self.pose(t);
        let before = self.pose(t - dt);
        FrameTarget {
            position: Some(now.translation.vector),
            orientation: Some(now.rotation),
            linear_velocity: (now.translation.vector - before.translation.vector) / dt,
            angular_velocity: so3_log(&(now.rotation * before.rotation.inverse())) / dt,
        }
    }
}

/// A driver that streams targets as a function of the scene's time: a demonstrator's motion
/// planned in advance, run on the ghost robot or the plant.
pub struct TimedStream<F: FnMut(f64) -> IkTargets> {
    targets_at: F,
}

impl<F: FnMut(f64) -> IkTargets> TimedStream<F> {
    /// Streams `targets_at(t)` at every control tick.
    pub fn new(targets_at: F) -> TimedStream<F> {
        TimedStream { targets_at }
    }
}

impl<F: FnMut(f64) -> IkTargets> Operator for TimedStream<F> {
    fn act(&mut self, scene: &DisplayedScene<'_>) -> Command {
        Command::Stream {
            targets: (self.targets_at)(scene.time_s),
            gripper: None,
        }
    }
}
