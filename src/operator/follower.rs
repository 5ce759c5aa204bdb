//! The template follower of the scripted door runs: the operated palm follows minimum-jerk
//! segments between an affordance template's world waypoints, from where the palm stands when
//! the run begins to the first waypoint and on, each waypoint's gripper command given on
//! arrival. No perception and no assistance: the waypoints come placed from the ground-truth
//! door, so a run shows whether the robot can physically do what the template asks.

use super::{Command, DisplayedScene, Operator};
use crate::assist::{GripperAction, WorldWaypoint};
use crate::control::{FrameTarget, IkTargets, MinimumJerkPose};
use crate::pose::Pose;
use crate::sim::Side;

/// One segment of the palm's motion: its start time, the move, and the gripper command on
/// arrival.
type Segment = (f64, MinimumJerkPose, Option<GripperAction>);

/// Follows a template's world waypoints with one palm (module documentation).
#[derive(Debug, Clone)]
pub struct TemplateFollower {
    hand: Side,
    waypoints: Vec<WorldWaypoint>,
    segments: Vec<Segment>,
    next_arrival: usize,
}

impl TemplateFollower {
    /// A follower of `waypoints` (world) with `hand`'s palm.
    pub fn new(hand: Side, waypoints: Vec<WorldWaypoint>) -> TemplateFollower {
        TemplateFollower {
            hand,
            waypoints,
            segments: Vec::new(),
            next_arrival: 0,
        }
    }

    /// The segments through the waypoints from `palm_start`.
    fn plan(&mut self, palm_start: Pose) {
        let mut from = palm_start;
        let mut t = 0.0;
        self.segments = self
            .waypoints
            .iter()
            .map(|w| {
                let segment = MinimumJerkPose {
                    start: from,
                    end: w.pose,
                    duration: w.duration_s,
                };
                let start = t;
                t += w.duration_s;
                from = w.pose;
                (start, segment, w.gripper)
            })
            .collect();
    }

    /// The segment active at `t` (the last one after the end).
    fn segment(&self, t: f64) -> Option<&Segment> {
        self.segments
            .iter()
            .find(|(start, m, _)| t < start + m.duration)
            .or(self.segments.last())
    }

    /// The palm's reference at `t` (`None` before the run began or without waypoints).
    pub fn target(&self, t: f64) -> Option<FrameTarget> {
        let (start, m, _) = self.segment(t)?;
        Some(m.sample(t - start).to_target())
    }

    /// The gripper command of the last waypoint reached by `t` since the previous call (the
    /// commands of waypoints reached within one control tick collapse to the last).
    fn due_gripper(&mut self, t: f64) -> Option<GripperAction> {
        let mut due = None;
        while let Some((start, m, gripper)) = self.segments.get(self.next_arrival) {
            if start + m.duration > t + 1e-9 {
                break;
            }
            due = gripper.or(due);
            self.next_arrival += 1;
        }
        due
    }
}

impl Operator for TemplateFollower {
    fn begin(&mut self, scene: &DisplayedScene<'_>) {
        self.plan(scene.palm);
        self.next_arrival = 0;
    }

    fn act(&mut self, scene: &DisplayedScene<'_>) -> Command {
        let t = scene.time_s;
        let targets = self.target(t).map_or_else(IkTargets::default, |target| {
            IkTargets::palm(self.hand, target)
        });
        Command::Stream {
            targets,
            gripper: self.due_gripper(t),
        }
    }
}
