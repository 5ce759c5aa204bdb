//! The scripted operator of the assisted door runs: when the panel shows it presses the
//! assist button after a reaction time, starts a demonstration-like reach ([`HumanReach`])
//! toward the task it intends (its goal taken from the scene as a person would see it),
//! accepts the preview after a judging delay and holds the joystick at full tilt.

use rand_chacha::ChaCha8Rng;

use super::demonstrator::{DemonstrationSpec, HumanReach};
use super::{Command, DisplayedScene, Operator};
use crate::assist::{AssistState, OperatorInput};
use crate::pose::Pose;
use crate::random::uniform;

/// How the scripted operator acts.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptedOperatorSpec {
    /// From the panel showing to pressing the button, uniform, s. Default 0.25–0.45 (simple
    /// reaction ≈ 0.25 s, Card, Moran & Newell 1983, plus reading the panel).
    pub press_after_s: (f64, f64),
    /// From the press to starting to move, uniform, s. Default 0.2–0.4.
    pub move_after_s: (f64, f64),
    /// From the preview showing to accepting it, uniform, s. Default 0.5–1.0.
    pub accept_after_s: (f64, f64),
    /// Its reaches vary like the demonstrator's (durations and bulge of this spec).
    pub reach: DemonstrationSpec,
}

impl Default for ScriptedOperatorSpec {
    fn default() -> Self {
        ScriptedOperatorSpec {
            press_after_s: (0.25, 0.45),
            move_after_s: (0.2, 0.4),
            accept_after_s: (0.5, 1.0),
            reach: DemonstrationSpec::default(),
        }
    }
}

/// The scripted operator of one assisted run (module documentation).
#[derive(Debug, Clone)]
pub struct ScriptedOperator {
    reach: HumanReach,
    press_after: f64,
    move_after: f64,
    accept_after: f64,
    panel_seen_at: Option<f64>,
    pressed_at: Option<f64>,
    preview_seen_at: Option<f64>,
    accepted: bool,
}

impl ScriptedOperator {
    /// An operator who reaches for `goal` (world) from where the robot's palm stands when the
    /// run begins.
    pub fn draw(goal: Pose, spec: &ScriptedOperatorSpec, rng: &mut ChaCha8Rng) -> ScriptedOperator {
        let mut draw = |(lo, hi): (f64, f64)| uniform(rng, lo, hi);
        let press_after = draw(spec.press_after_s);
        let move_after = draw(spec.move_after_s);
        let accept_after = draw(spec.accept_after_s);
        ScriptedOperator {
            reach: HumanReach::draw(Pose::identity(), goal, &spec.reach, rng),
            press_after,
            move_after,
            accept_after,
            panel_seen_at: None,
            pressed_at: None,
            preview_seen_at: None,
            accepted: false,
        }
    }

    /// What it does at `t` s, seeing the panel in `state`.
    pub fn input(&mut self, t: f64, state: AssistState) -> OperatorInput {
        let moving_since = self.pressed_at.map(|p| p + self.move_after);
        let hand = match moving_since {
            Some(t0) if t >= t0 => self.reach.pose(t - t0),
            _ => self.reach.start,
        };
        let mut input = OperatorInput::hand_only(hand);
        match state {
            AssistState::Available if self.pressed_at.is_none() => {
                let seen = *self.panel_seen_at.get_or_insert(t);
                if t - seen >= self.press_after {
                    input.assist_pressed = true;
                    self.pressed_at = Some(t);
                }
            }
            AssistState::Previewing if !self.accepted => {
                let seen = *self.preview_seen_at.get_or_insert(t);
                if t - seen >= self.accept_after {
                    input.accept = true;
                    self.accepted = true;
                }
            }
            AssistState::Executing | AssistState::Affordance | AssistState::Done => {
                input.tilt = 1.0;
            }
            _ => {}
        }
        input
    }
}

impl Operator for ScriptedOperator {
    fn begin(&mut self, scene: &DisplayedScene<'_>) {
        self.reach.start = scene.palm;
    }

    fn act(&mut self, scene: &DisplayedScene<'_>) -> Command {
        Command::Controllers(self.input(scene.time_s, scene.panel))
    }
}
