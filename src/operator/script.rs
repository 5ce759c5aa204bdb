//! The scripted runs of the control chain (`teleassist trial --script NAME`): stand still,
//! reach with one palm or both, reach and take a push, punch with a chest turn. Each [`Script`]
//! sets the targets over time from the poses the robot starts in, and states where the robot
//! should settle, which the trial measures ([`SettleGoals`]).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::{Command, DisplayedScene, Operator, SettleGoals};
use crate::control::{FrameTarget, IkTargets, MinimumJerkPose};

/// Time from which the palm errors are measured, s (the reaches end at 1.5 s).
pub const SETTLED_FROM: f64 = 2.0;

/// Duration of the reaches, s.
const REACH_DURATION: f64 = 1.5;
/// Reach goal of each palm: 0.35 m forward of the pelvis on the arm's side at handle height.
const REACH_FORWARD: f64 = 0.35;
const REACH_SIDEWAYS: f64 = 0.25;
const REACH_HEIGHT: f64 = 1.0;
/// The push: 40 N horizontal (backward, as a door pushing against the hand) on the right palm
/// from 2 s to 4 s, after the reach.
const PUSH_FORCE: f64 = 40.0;
const PUSH_START: f64 = 2.0;
const PUSH_END: f64 = 4.0;
/// The punch: left palm 0.4 m forward in 0.4 s from 0.2 s, the chest yawing 0.15 rad to the
/// right to put the shoulder into it.
const PUNCH_DISTANCE: f64 = 0.4;
const PUNCH_DURATION: f64 = 0.4;
const PUNCH_START: f64 = 0.2;
const PUNCH_CHEST_YAW: f64 = -0.15;

/// The scripted runs of `teleassist trial --script`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Script {
    /// Stand still from the nominal pose.
    Stand,
    /// Right palm to the reach goal along a minimum-jerk reference over 1.5 s.
    Reach,
    /// Both palms to their reach goals at once.
    ReachBoth,
    /// The reach, then 40 N backward on the right palm for 2 s.
    Push,
    /// Left palm 0.4 m forward in 0.4 s with a chest orientation target.
    Punch,
}

impl Script {
    pub const ALL: [Script; 5] = [
        Script::Stand,
        Script::Reach,
        Script::ReachBoth,
        Script::Push,
        Script::Punch,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Script::Stand => "stand",
            Script::Reach => "reach",
            Script::ReachBoth => "reach-both",
            Script::Push => "push",
            Script::Punch => "punch",
        }
    }

    /// Default duration, s: long enough to settle after the motion and be measured.
    pub fn default_duration(self) -> f64 {
        match self {
            Script::Stand => 10.0,
            Script::Reach | Script::ReachBoth => 4.0,
            Script::Push => 5.0,
            Script::Punch => 2.0,
        }
    }
}

impl std::str::FromStr for Script {
    type Err = String;
    fn from_str(s: &str) -> Result<Script, String> {
        Script::ALL
            .into_iter()
            .find(|script| script.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown script `{s}`, expected one of stand, reach, reach-both, push, punch"
                )
            })
    }
}

/// An external push on the right palm during a scripted run, world, N, from `from_s` until
/// `until_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScriptedPush {
    pub force: Vector3<f64>,
    pub from_s: f64,
    pub until_s: f64,
}

impl Script {
    /// The push of [`Script::Push`]: 40 N horizontal, backward (as a door pushing against the
    /// hand), from 2 s to 4 s.
    pub fn push(self) -> Option<ScriptedPush> {
        (self == Script::Push).then(|| ScriptedPush {
            force: Vector3::new(-PUSH_FORCE, 0.0, 0.0),
            from_s: PUSH_START,
            until_s: PUSH_END,
        })
    }

    /// The script's driver (module documentation).
    pub fn driver(self) -> ScriptDriver {
        ScriptDriver {
            script: self,
            plan: None,
        }
    }
}

/// Drives a [`Script`]: its targets planned from the robot's start poses.
pub struct ScriptDriver {
    script: Script,
    plan: Option<Plan>,
}

impl Operator for ScriptDriver {
    fn begin(&mut self, scene: &DisplayedScene<'_>) {
        self.plan = Some(Plan::new(
            self.script,
            scene.palms[0],
            scene.palms[1],
            scene.chest.rotation,
        ));
    }

    fn act(&mut self, scene: &DisplayedScene<'_>) -> Command {
        let targets = self
            .plan
            .as_ref()
            .map_or_else(IkTargets::default, |plan| plan.targets(scene.time_s));
        Command::Stream {
            targets,
            gripper: None,
        }
    }

    fn settle_goals(&self) -> Option<SettleGoals> {
        let plan = self.plan.as_ref()?;
        let ([left, right], chest) = plan.tracked();
        Some(SettleGoals {
            from_s: SETTLED_FROM,
            palms: [left.then(|| plan.goal(0)), right.then(|| plan.goal(1))],
            chest: chest.then_some(plan.chest),
        })
    }
}

/// The time-varying targets of a script, from the start poses of the tracked frames.
struct Plan {
    script: Script,
    left: MinimumJerkPose,
    right: MinimumJerkPose,
    chest: UnitQuaternion<f64>,
}

fn reach_goal(start: &Isometry3<f64>, side: f64) -> Isometry3<f64> {
    // Hand pitched forward, palm still facing medially (tests/control/control_ik.rs).
    let pitch_forward =
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    Isometry3::from_parts(
        Translation3::new(REACH_FORWARD, REACH_SIDEWAYS * side, REACH_HEIGHT),
        pitch_forward * start.rotation,
    )
}

impl Plan {
    fn new(
        script: Script,
        left: Isometry3<f64>,
        right: Isometry3<f64>,
        chest: UnitQuaternion<f64>,
    ) -> Plan {
        let hold = |pose: Isometry3<f64>| MinimumJerkPose {
            start: pose,
            end: pose,
            duration: 0.0,
        };
        let reach = |pose: Isometry3<f64>, side: f64| MinimumJerkPose {
            start: pose,
            end: reach_goal(&pose, side),
            duration: REACH_DURATION,
        };
        let (left_move, right_move, chest) = match script {
            Script::Stand => (hold(left), hold(right), chest),
            Script::Reach | Script::Push => (hold(left), reach(right, -1.0), chest),
            Script::ReachBoth => (reach(left, 1.0), reach(right, -1.0), chest),
            Script::Punch => {
                let mut end = left;
                end.translation.vector.x += PUNCH_DISTANCE;
                (
                    MinimumJerkPose {
                        start: left,
                        end,
                        duration: PUNCH_DURATION,
                    },
                    hold(right),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PUNCH_CHEST_YAW) * chest,
                )
            }
        };
        Plan {
            script,
            left: left_move,
            right: right_move,
            chest,
        }
    }

    /// Which palms are tracked (and measured), and whether the chest is.
    fn tracked(&self) -> ([bool; 2], bool) {
        match self.script {
            Script::Stand => ([false, false], false),
            Script::Reach | Script::Push => ([false, true], false),
            Script::ReachBoth => ([true, true], false),
            Script::Punch => ([true, false], true),
        }
    }

    fn goal(&self, side: usize) -> Isometry3<f64> {
        [self.left.end, self.right.end][side]
    }

    /// The targets at `t`.
    fn targets(&self, t: f64) -> IkTargets {
        let sample = |m: &MinimumJerkPose, t: f64| m.sample(t).to_target();
        let ([left, right], chest) = self.tracked();
        let t_move = if self.script == Script::Punch {
            t - PUNCH_START
        } else {
            t
        };
        IkTargets {
            left_palm: left.then(|| sample(&self.left, t_move)),
            right_palm: right.then(|| sample(&self.right, t_move)),
            chest: chest.then(|| FrameTarget::orientation(self.chest)),
            ..IkTargets::default()
        }
    }
}
