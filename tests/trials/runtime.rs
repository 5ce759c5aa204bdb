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

/// The history's balance trace measures the wrench the world exerts on the robot besides its
/// feet from the momentum balance alone: standing, it is nothing and the feet carry the weight;
/// under the push script's known 40 N on the right palm it is that force, with its moment about
/// the CoM, on both plants.
#[test]
fn the_balance_trace_measures_a_known_push_on_the_palm() {
    use teleassist::operator::Script;
    use teleassist::robot::{GRAVITY, nadia_urdf_path};
    use teleassist::runtime::{PalmPush, Recording};
    use teleassist::sim::PlantBackend;

    for backend in [PlantBackend::default(), PlantBackend::Rapier] {
        let mut settings = TrialSettings::default();
        settings.plant.backend = backend;
        let setup = TrialSetup::robot_alone(&nadia_urdf_path(), settings).expect("setup");
        let push = Script::Push.push().expect("the push script pushes");
        let spec = TrialSpec {
            stop_on_fall: false,
            push: Some(PalmPush {
                side: Side::Right,
                force: push.force,
                from_s: push.from_s,
                until_s: push.until_s,
                known_to_wbc: false,
            }),
            record: Recording {
                history: true,
                ..Recording::default()
            },
            ..TrialSpec::new(&setup.starts[0].name, push.until_s + 0.5, 0)
        };
        let outcome = run_trial(&setup, &spec, &mut Script::Push.driver()).expect("runs");
        let weight = -GRAVITY.z * setup.model.total_mass();
        let mut pushed = 0;
        for sample in &outcome.history {
            let t = sample.time_s;
            let b = &sample.balance;
            // Settled before the push, and well inside it (the force switches at a control
            // tick, so an interval that straddles the switch sees part of it).
            let expected = if (1.0..push.from_s - 0.05).contains(&t) {
                nalgebra::Vector3::zeros()
            } else if (push.from_s + 0.05..push.until_s - 0.05).contains(&t) {
                pushed += 1;
                push.force
            } else {
                continue;
            };
            let error = (b.other_force - expected).norm();
            assert!(
                error < 2.0,
                "{backend} at {t} s: {:?} for {expected:?}",
                b.other_force
            );
            assert!(
                (b.feet_force.z - weight).abs() < 0.03 * weight,
                "{backend} at {t} s: the feet carry {} N of {weight} N",
                b.feet_force.z
            );
            assert!(
                b.cop_margin_m > 0.0 && b.com_margin_m > 0.0 && b.ghost_com_margin_m > 0.0,
                "{backend} at {t}: {b:?}"
            );
            if expected.norm() > 0.0 {
                // The push acts at the palm: its moment about the CoM is (palm − CoM) × F.
                let lever = sample.palm.translation.vector - b.com;
                let moment = lever.cross(&expected);
                let error = (b.other_moment - moment).norm();
                assert!(
                    error < 0.1 * moment.norm() + 0.5,
                    "{backend} at {t} s: moment {:?} for {moment:?}",
                    b.other_moment
                );
            }
        }
        assert!(pushed > 50, "{backend}: {pushed} samples inside the push");
    }
}
