//! The attempts of a trial (DESIGN §8), from ground truth read after the fact. Every close of
//! the gripper begins an attempt; opening it ends it. An attempt that ended with the door still
//! short of the success angle failed, and how: the hand closed on nothing
//! ([`FailureKind::MissedGrasp`]); it held the lever but the latch never released
//! ([`FailureKind::TurnedButLatched`]); it closed on nothing and the hand was then pushed
//! against the latched door anyway ([`FailureKind::Both`]); it held the lever, the latch
//! released, but the door was not pushed open before the hand let go
//! ([`FailureKind::NotPushedOpen`]). An attempt still under way when the trial ends is not
//! counted as failed.

use nalgebra::Vector3;

use crate::pose::Pose;
use crate::sim::{DoorState, GraspAttempt, GraspOutcome};

/// The hand counts as pushed against the door once it has moved this far, in the leaf's
/// opening direction, from where the gripper closed, m.
pub const PUSHED_M: f64 = 0.03;

/// How a failed attempt failed (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FailureKind {
    MissedGrasp,
    TurnedButLatched,
    Both,
    NotPushedOpen,
}

impl FailureKind {
    pub const ALL: [FailureKind; 4] = [
        FailureKind::MissedGrasp,
        FailureKind::TurnedButLatched,
        FailureKind::Both,
        FailureKind::NotPushedOpen,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FailureKind::MissedGrasp => "missed grasp",
            FailureKind::TurnedButLatched => "turned but latched",
            FailureKind::Both => "both",
            FailureKind::NotPushedOpen => "not pushed open",
        }
    }
}

/// One close-to-open of the gripper.
#[derive(Debug, Clone, PartialEq)]
pub struct Attempt {
    pub closed_at_s: f64,
    /// `None`: still closed when the trial ended.
    pub opened_at_s: Option<f64>,
    /// The close attached the hand to the lever.
    pub grasped: bool,
    /// How far the palm was from the lever's grip region when it closed: distance (m) and
    /// angle of the grasp axis to the lever (rad).
    pub grasp_offset: Option<(f64, f64)>,
    /// Largest lever turn during the attempt, rad.
    pub max_lever_rad: f64,
    /// The latch released during the attempt.
    pub unlatched: bool,
    /// The hand was pushed at least [`PUSHED_M`] in the opening direction.
    pub pushed: bool,
    /// The door opened past the success angle during it.
    pub opened_door: bool,
    /// How it failed (`None`: it opened the door or was still under way at the end).
    pub failure: Option<FailureKind>,
    /// What the plant did at the close.
    pub grasp: Option<GraspAttempt>,
}

/// The attempt bookkeeping of the metrics (ground truth).
pub(super) struct AttemptTracker {
    pub(super) attempts: Vec<Attempt>,
    closed_palm: Option<Vector3<f64>>,
    opening_direction: Vector3<f64>,
}

impl AttemptTracker {
    /// No attempt yet; a push counts along `opening_direction` (world, unit).
    pub(super) fn new(opening_direction: Vector3<f64>) -> AttemptTracker {
        AttemptTracker {
            attempts: Vec::new(),
            closed_palm: None,
            opening_direction,
        }
    }

    pub(super) fn close(&mut self, t: f64, grasp: Option<GraspAttempt>, palm: &Pose) {
        let offset = grasp.and_then(|g| match g.outcome {
            GraspOutcome::Attached { offset, .. } => Some(offset),
            GraspOutcome::Missed { nearest } => nearest.map(|(_, o)| o),
        });
        self.attempts.push(Attempt {
            closed_at_s: t,
            opened_at_s: None,
            grasped: grasp.is_some_and(|g| g.attached()),
            grasp_offset: offset.map(|o| (o.distance_m, o.angle_rad)),
            max_lever_rad: 0.0,
            unlatched: false,
            pushed: false,
            opened_door: false,
            failure: None,
            grasp,
        });
        self.closed_palm = Some(palm.translation.vector);
    }

    pub(super) fn observe(&mut self, door: &DoorState, palm: &Pose, opened: bool) {
        let (Some(a), Some(closed)) = (self.attempts.last_mut(), self.closed_palm) else {
            return;
        };
        if a.opened_at_s.is_some() {
            return;
        }
        a.max_lever_rad = a.max_lever_rad.max(door.handle_angle_rad);
        a.unlatched |= !door.latched;
        a.pushed |= (palm.translation.vector - closed).dot(&self.opening_direction) >= PUSHED_M;
        a.opened_door |= opened;
    }

    pub(super) fn open(&mut self, t: f64) {
        if let Some(a) = self.attempts.last_mut().filter(|a| a.opened_at_s.is_none()) {
            a.opened_at_s = Some(t);
            if !a.opened_door {
                a.failure = Some(match (a.grasped, a.unlatched, a.pushed) {
                    (false, _, true) => FailureKind::Both,
                    (false, _, false) => FailureKind::MissedGrasp,
                    (true, false, _) => FailureKind::TurnedButLatched,
                    (true, true, _) => FailureKind::NotPushedOpen,
                });
            }
        }
        self.closed_palm = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shut(handle: f64, latched: bool, opening: f64) -> DoorState {
        DoorState {
            opening_angle_rad: opening,
            opening_rate_rad_per_s: 0.0,
            handle_angle_rad: handle,
            handle_rate_rad_per_s: 0.0,
            latched,
            leaf_pose: Pose::identity(),
            handle_pose: Pose::identity(),
            grip_start: nalgebra::Point3::origin(),
            grip_end: nalgebra::Point3::origin(),
            grasp_pose: Pose::identity(),
            marker_pose: Pose::identity(),
        }
    }

    fn tracker() -> AttemptTracker {
        AttemptTracker::new(Vector3::x())
    }

    fn grasp(attached: bool) -> Option<GraspAttempt> {
        let offset = crate::sim::GraspOffset {
            distance_m: if attached { 0.005 } else { 0.04 },
            angle_rad: 0.1,
        };
        Some(GraspAttempt {
            tick: 0,
            outcome: if attached {
                GraspOutcome::Attached {
                    door: crate::sim::DoorId(0),
                    offset,
                }
            } else {
                GraspOutcome::Missed {
                    nearest: Some((crate::sim::DoorId(0), offset)),
                }
            },
        })
    }

    /// Runs one attempt: closes (attached or not), sees each door state with the palm moved
    /// by `push` along the opening direction, opens.
    fn attempt(attached: bool, states: &[DoorState], push: f64, opened: bool) -> Attempt {
        let mut t = tracker();
        t.close(1.0, grasp(attached), &Pose::identity());
        for s in states {
            t.observe(s, &Pose::translation(push, 0.0, 0.0), opened);
        }
        t.open(2.0);
        t.attempts.pop().expect("one attempt")
    }

    #[test]
    fn failed_attempts_are_classified_by_what_the_plant_saw() {
        let latched = shut(0.0, true, 0.0);
        let turned_latched = shut(0.45, true, 0.0);
        let unlatched = shut(0.6, false, 0.0);
        let a = attempt(false, &[latched], 0.0, false);
        assert_eq!(a.failure, Some(FailureKind::MissedGrasp));
        assert_eq!(a.grasp_offset, Some((0.04, 0.1)));
        let a = attempt(false, &[latched], PUSHED_M + 0.01, false);
        assert_eq!(a.failure, Some(FailureKind::Both));
        let a = attempt(true, &[turned_latched], PUSHED_M + 0.01, false);
        assert_eq!(a.failure, Some(FailureKind::TurnedButLatched));
        assert!((a.max_lever_rad - 0.45).abs() < 1e-15);
        let a = attempt(true, &[turned_latched, unlatched], 0.0, false);
        assert_eq!(a.failure, Some(FailureKind::NotPushedOpen));
        let a = attempt(true, &[unlatched], PUSHED_M + 0.01, true);
        assert_eq!(a.failure, None);
        assert!(a.opened_door);
    }

    #[test]
    fn an_attempt_under_way_at_the_end_is_not_a_failure() {
        let mut t = tracker();
        t.close(1.0, grasp(false), &Pose::identity());
        t.observe(&shut(0.0, true, 0.0), &Pose::identity(), false);
        assert_eq!(t.attempts[0].failure, None);
        assert_eq!(t.attempts[0].opened_at_s, None);
    }
}
