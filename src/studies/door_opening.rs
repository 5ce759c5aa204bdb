//! Can the robot physically open the doors: the ground-truth scripted door opening
//! (`teleassist trial --scenario F --start NAME`).
//!
//! Nadia stands at one of a scenario's start poses; the affordance template for the door's
//! swing (`scenarios/affordances/{push,pull}-lever-door.toml`) is placed in the world with the
//! door's **ground-truth** pose and joints; the palm of the hand on the handle's side follows
//! it ([`TemplateFollower`]), each gripper command applied on arrival, through [`run_trial`] on
//! the plant (rapier or MuJoCo, [`crate::sim::PlantConfig::backend`]). The run stops when the
//! leaf passes the scenario's success angle, when the robot falls, or at the time limit;
//! [`DoorRunFigures`] holds what happened.

use std::path::Path;

use crate::assist::fingers_down_grip;
use crate::operator::TemplateFollower;
use crate::robot::fingers_in_palm;
use crate::runtime::{RunError, TrialFigures, TrialSettings, TrialSetup, TrialSpec, run_trial};
use crate::sim::{GraspAttempt, Side};
use crate::training::palm_frame;

/// The acceptance limit of a scripted door run: the door open within 30 s of simulated time.
pub const DOOR_TIME_LIMIT_S: f64 = 30.0;

/// How a door run is configured (default: 30 s, every component at its defaults, the
/// repository's templates).
#[derive(Debug, Clone, PartialEq)]
pub struct DoorRunOptions {
    /// Simulated seconds before the run gives up.
    pub time_limit_s: f64,
    /// The chain, the plant and the templates (the one for the door's swing is used).
    pub settings: TrialSettings,
}

impl Default for DoorRunOptions {
    fn default() -> Self {
        DoorRunOptions {
            time_limit_s: DOOR_TIME_LIMIT_S,
            settings: TrialSettings::default(),
        }
    }
}

/// What one door run did (times in simulated s from the start, angles in rad).
#[derive(Debug, Clone, PartialEq)]
pub struct DoorRunFigures {
    pub start_pose: String,
    /// The hand that opened the door.
    pub hand: Side,
    pub template: String,
    pub success_angle_rad: f64,
    /// When the leaf passed the success angle (`None`: not within the limit).
    pub opened_at_s: Option<f64>,
    /// Largest leaf opening reached.
    pub max_opening_rad: f64,
    /// Largest lever angle reached.
    pub max_handle_angle_rad: f64,
    /// When the latch released.
    pub unlatched_at_s: Option<f64>,
    /// The close of the gripper on the lever (`None`: it never closed), and when.
    pub grasp: Option<GraspAttempt>,
    pub grasp_closed_at_s: Option<f64>,
    /// Largest distance and angle of the palm from its commanded target, over the whole run.
    pub palm_position_error_max: f64,
    pub palm_orientation_error_max: f64,
    /// The same while the hand held the lever.
    pub palm_position_error_max_grasped: f64,
    /// Balance, joint-limit and QP figures of the run (palm figures unset: see above).
    pub trial: TrialFigures,
}

impl DoorRunFigures {
    /// Whether the door opened within the limit.
    pub fn opened(&self) -> bool {
        self.opened_at_s.is_some()
    }

    /// The figures as aligned text lines.
    pub fn render(&self) -> String {
        let time = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.3} s"));
        let grasp = match &self.grasp {
            None => "gripper never closed".to_string(),
            Some(a) => match a.outcome {
                crate::sim::GraspOutcome::Attached { offset, .. } => format!(
                    "attached at {} ({:.1} mm, {:.3} rad off the grip line)",
                    time(self.grasp_closed_at_s),
                    offset.distance_m * 1e3,
                    offset.angle_rad
                ),
                crate::sim::GraspOutcome::Missed { nearest } => match nearest {
                    Some((_, offset)) => format!(
                        "MISSED ({:.1} mm, {:.3} rad off the grip line)",
                        offset.distance_m * 1e3,
                        offset.angle_rad
                    ),
                    None => "MISSED (no lever)".to_string(),
                },
            },
        };
        let mut s = String::new();
        s += &format!(
            "door run                    start `{}`, {:?} hand, template `{}`\n",
            self.start_pose, self.hand, self.template
        );
        s += &format!(
            "opened past {:.3} rad        {}\n",
            self.success_angle_rad,
            time(self.opened_at_s)
        );
        s += &format!(
            "max leaf / lever angle      {:.3} rad / {:.3} rad\n",
            self.max_opening_rad, self.max_handle_angle_rad
        );
        s += &format!(
            "unlatched                   {}\n",
            time(self.unlatched_at_s)
        );
        s += &format!("grasp                       {grasp}\n");
        s += &format!(
            "palm error to reference     max {:.3} mm, {:.3} rad (grasped: {:.3} mm)\n",
            self.palm_position_error_max * 1e3,
            self.palm_orientation_error_max,
            self.palm_position_error_max_grasped * 1e3
        );
        s += &self.trial.render();
        s
    }
}

/// Opens the first door of the scenario at `scenario_path` from its start pose `start_name`
/// (see the module documentation).
pub fn run_door_opening(
    scenario_path: &Path,
    start_name: &str,
    options: &DoorRunOptions,
) -> Result<DoorRunFigures, RunError> {
    if !(options.time_limit_s.is_finite() && options.time_limit_s > 0.0) {
        return Err(RunError::TimeLimit(options.time_limit_s));
    }
    let setup = TrialSetup::door_world(scenario_path, options.settings.clone())?;
    let (_, start) = setup.start(start_name)?;
    let door = setup.door.as_ref().ok_or_else(|| RunError::NoDoor {
        path: scenario_path.to_path_buf(),
    })?;
    let template = &door.template;
    let waypoints = template
        .to_world(&door.kinematics, &door.geometry.door_pose)
        .map_err(|source| RunError::Bind {
            template: template.name.clone(),
            source,
        })?;
    let hand = setup.hand_at(start);
    let palm = palm_frame(&setup.model, hand)?;
    let waypoints = fingers_down_grip(&waypoints, &fingers_in_palm(&setup.model, palm));
    let mut follower = TemplateFollower::new(hand, waypoints);
    let spec = TrialSpec::new(start_name, options.time_limit_s, 0);
    let outcome = run_trial(&setup, &spec, &mut follower)?;
    let door_figures = outcome.door.unwrap_or_default();
    let close = outcome.attempts.last();
    Ok(DoorRunFigures {
        start_pose: start.name.clone(),
        hand,
        template: template.name.clone(),
        success_angle_rad: door.success_angle_rad,
        opened_at_s: door_figures.opened_at_s,
        max_opening_rad: door_figures.max_opening_rad,
        max_handle_angle_rad: door_figures.max_handle_angle_rad,
        unlatched_at_s: door_figures.unlatched_at_s,
        grasp: close.and_then(|a| a.grasp),
        grasp_closed_at_s: close.map(|a| a.closed_at_s),
        palm_position_error_max: outcome.palm.max_position_error_m,
        palm_orientation_error_max: outcome.palm.max_orientation_error_rad,
        palm_position_error_max_grasped: outcome.palm.max_position_error_grasped_m,
        trial: outcome.figures,
    })
}
