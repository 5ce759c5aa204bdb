//! The trial loop itself (`runtime::run_trial`): any driver plugs in through `Operator`; a
//! gripper close begins an attempt and an open ends it, judged from ground truth; a trial stops
//! at recognition when asked; bad specs are errors naming what is wrong.

use teleassist::assist::GripperAction;
use teleassist::control::{FrameTarget, IkTargets};
use teleassist::operator::{
    Command, DisplayedScene, Operator, ScriptedOperator, ScriptedOperatorSpec,
};
use teleassist::runtime::{FailureKind, RunError, TrialSettings, TrialSetup, TrialSpec, run_trial};
use teleassist::sim::Side;
use teleassist::training::DoorTask;

use crate::support::feasibility_setup::setup;
use crate::support::root;

/// Holds the hand where it stands, closes the gripper at `close_s` and opens it at `open_s`.
struct CloseAndOpen {
    side: Side,
    close_s: f64,
    open_s: f64,
    hand: Option<FrameTarget>,
    seen: Vec<f64>,
}

impl Operator for CloseAndOpen {
    fn begin(&mut self, scene: &DisplayedScene<'_>) {
        self.hand = Some(FrameTarget::pose(&scene.palm));
    }

    fn act(&mut self, scene: &DisplayedScene<'_>) -> Command {
        self.seen.push(scene.time_s);
        let t = scene.time_s;
        let gripper = if (t - self.close_s).abs() < 1e-9 {
            Some(GripperAction::Close)
        } else if (t - self.open_s).abs() < 1e-9 {
            Some(GripperAction::Open)
        } else {
            None
        };
        Command::Stream {
            targets: self
                .hand
                .map_or_else(IkTargets::default, |h| IkTargets::palm(self.side, h)),
            gripper,
        }
    }
}

#[test]
fn a_close_far_from_the_lever_is_a_missed_grasp_attempt_that_the_open_ends() {
    let door = TrialSetup::door_world(
        &root().join("scenarios/door-feasibility.toml"),
        TrialSettings::default(),
    )
    .expect("door world");
    let (_, centre) = door.start("centre").expect("centre start");
    let mut driver = CloseAndOpen {
        side: door.hand_at(centre),
        close_s: 0.5,
        open_s: 1.0,
        hand: None,
        seen: Vec::new(),
    };
    let outcome = run_trial(&door, &TrialSpec::new("centre", 1.5, 1), &mut driver).expect("runs");
    // The driver acted at every 5 ms control tick, from 0.
    assert_eq!(driver.seen.len(), 300);
    assert!(
        driver
            .seen
            .windows(2)
            .all(|w| (w[1] - w[0] - 0.005).abs() < 1e-12)
    );
    assert_eq!(outcome.attempts.len(), 1, "{:?}", outcome.attempts);
    let attempt = &outcome.attempts[0];
    assert_eq!(attempt.closed_at_s, 0.5);
    assert_eq!(attempt.opened_at_s, Some(1.0));
    assert!(!attempt.grasped);
    assert_eq!(attempt.failure, Some(FailureKind::MissedGrasp));
    assert!(!outcome.completed && !outcome.fell);
    assert_eq!(outcome.time_on_task_s, 1.5);
    // The hand held still: the palm stayed on its command.
    assert!(
        outcome.palm.max_position_error_m < 0.01,
        "{:?}",
        outcome.palm
    );
}

#[test]
fn a_trial_stops_at_recognition_when_asked() {
    let setup = setup();
    let door = setup.door.as_ref().expect("door");
    let fingers = teleassist::robot::fingers_in_palm(
        &setup.model,
        teleassist::training::palm_frame(&setup.model, setup.hand_at(&setup.starts[2]))
            .expect("palm"),
    );
    let goal = door.geometry.door_pose
        * teleassist::training::door_task_goal(
            DoorTask::OpenLever,
            &door.kinematics,
            &door.template,
            &fingers,
        )
        .expect("goal");
    let run = |stop: bool| {
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(7);
        let mut operator = ScriptedOperator::draw(goal, &ScriptedOperatorSpec::default(), &mut rng);
        let spec = TrialSpec {
            stop_at_recognition: stop,
            ..TrialSpec::new("right", 12.0, 7)
        };
        run_trial(setup, &spec, &mut operator).expect("runs")
    };
    let stopped = run(true);
    let assistance = stopped.assistance.as_ref().expect("assistance");
    let recognized = assistance
        .log
        .iter()
        .any(|e| matches!(e, teleassist::assist::LogEntry::Recognized(_)));
    assert!(recognized, "{:?}", assistance.log);
    assert!(stopped.figures.simulated_seconds < 12.0);
    // The same trial not stopped goes on past that point, identically up to it.
    let full = run(false);
    assert!(full.figures.simulated_seconds > stopped.figures.simulated_seconds);
    let full_events = &full.assistance.as_ref().expect("assistance").events;
    assert_eq!(
        &full_events[..assistance.events.len()],
        &assistance.events[..]
    );
}

#[test]
fn an_unknown_start_and_a_bad_time_limit_are_errors() {
    let alone = TrialSetup::robot_alone(
        &teleassist::robot::nadia_urdf_path(),
        TrialSettings::default(),
    )
    .expect("robot");
    let mut driver = CloseAndOpen {
        side: Side::Right,
        close_s: 9.0,
        open_s: 9.0,
        hand: None,
        seen: Vec::new(),
    };
    match run_trial(&alone, &TrialSpec::new("porch", 1.0, 1), &mut driver) {
        Err(RunError::UnknownStart {
            name, available, ..
        }) => {
            assert_eq!(name, "porch");
            assert_eq!(available, ["nominal"]);
        }
        other => panic!(
            "expected an unknown start, got {:?}",
            other.map(|o| o.start_pose)
        ),
    }
    for limit in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = run_trial(&alone, &TrialSpec::new("nominal", limit, 1), &mut driver);
        assert!(matches!(e, Err(RunError::TimeLimit(_))), "limit {limit}");
    }
    assert!(driver.seen.is_empty(), "no trial ran");
}
