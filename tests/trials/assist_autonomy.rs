//! The autonomy loop (DESIGN §5.5): the interface driven by operator inputs and the robot's own
//! knowledge, kinematically (no plant) and end to end on the plant.

use std::path::PathBuf;

use nalgebra::{DVector, Vector3};
use teleassist::assist::{
    AssistState, Autonomy, AutonomySettings, CommandSource, OperatorInput, RobotView,
    is_allowed_transition, load_templates_in,
};
use teleassist::operator::{DemonstrationSpec, HumanReach};
use teleassist::pose::Pose;
use teleassist::robot::fingers_in_palm;
use teleassist::robot::{Data, Model, forward_kinematics, update_frame_placement};
use teleassist::runtime::{TrialSettings, TrialSetup};
use teleassist::scenario::{WorldObject, load_scenario};
use teleassist::sim::{DoorConfig, DoorGeometry, Side};
use teleassist::studies::assist_sweep::{AssistedRunOptions, assisted_run};
use teleassist::training::{
    DoorTask, affordance_dir, door_gaze_point, door_kinematics, door_task_goal, learn_door_tasks,
    palm_frame, standing_and_looking,
};

use crate::support::counting_alloc::allocations_during;
use crate::support::{nadia, root};

fn feasibility() -> PathBuf {
    root().join("scenarios/door-feasibility.toml")
}

/// Everything the kinematic tests need: the robot at the centre start, the autonomy for the
/// feasibility door, the true door pose and the palm's rest pose.
struct Bench {
    model: Model,
    autonomy: Autonomy,
    q0: DVector<f64>,
    t_world_door: Pose,
    rest: Pose,
    lever_goal: Pose,
    leaf_goal: Pose,
}

fn bench() -> Bench {
    bench_with("centre", AutonomySettings::default())
}

fn bench_with(start_name: &str, settings: AutonomySettings) -> Bench {
    let path = feasibility();
    let scenario = load_scenario(&path).expect("feasibility scenario");
    let door = scenario
        .objects
        .iter()
        .find_map(|o| match o {
            WorldObject::Door(d) => Some(d.clone()),
            _ => None,
        })
        .expect("a door");
    let model = nadia();
    let geometry = DoorGeometry::new(&door, &DoorConfig::default()).unwrap();
    let kinematics = door_kinematics(&door, &geometry);
    let template = load_templates_in(&affordance_dir())
        .unwrap()
        .into_iter()
        .find(|t| t.opening == door.opening)
        .unwrap();
    let starts = &scenario.robot.start_poses;
    let library = learn_door_tasks(
        &model,
        &kinematics,
        &geometry.door_pose,
        &geometry.marker_in_leaf,
        &template,
        starts,
        Side::Left,
        &DemonstrationSpec::default(),
    )
    .unwrap();
    let palm = palm_frame(&model, Side::Left).unwrap();
    let fingers = fingers_in_palm(&model, palm);
    let gaze = door_gaze_point(&geometry.door_pose, &kinematics, &geometry.marker_in_leaf);
    let centre = starts.iter().find(|s| s.name == start_name).unwrap();
    let q0 = standing_and_looking(&model, centre, &gaze).unwrap();
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q0);
    let rest = update_frame_placement(&model, &mut data, palm).to_isometry();
    let lever_goal = geometry.door_pose
        * door_task_goal(DoorTask::OpenLever, &kinematics, &template, &fingers).unwrap();
    let leaf_goal = geometry.door_pose
        * door_task_goal(DoorTask::PushLeaf, &kinematics, &template, &fingers).unwrap();
    let autonomy = Autonomy::new(
        &model,
        library.tasks,
        kinematics,
        Side::Left,
        palm,
        fingers,
        settings,
        &q0,
    )
    .unwrap();
    Bench {
        model,
        autonomy,
        q0,
        t_world_door: geometry.door_pose,
        rest,
        lever_goal,
        leaf_goal,
    }
}

/// Drives the autonomy through motion start and prediction with a straight reach to the
/// lever and the true door pose; returns the tick reached.
fn reach_until_preview(bench: &mut Bench) -> u64 {
    let goal = bench.lever_goal;
    reach_for_until_preview(bench, goal)
}

fn reach_for_until_preview(bench: &mut Bench, goal: Pose) -> u64 {
    let reach = HumanReach {
        start: bench.rest,
        goal,
        duration: 2.0,
        bulge: Vector3::zeros(),
    };
    let dt = AutonomySettings::default().control_dt;
    let object = bench.t_world_door;
    let palm = bench.rest;
    let mut tick = 0;
    let mut input = OperatorInput::hand_only(bench.rest);
    input.assist_pressed = true;
    for _ in 0..2 {
        bench.autonomy.step(
            tick,
            &input,
            &RobotView {
                object: Some(&object),
                palm: &palm,
                ghost_q: &bench.q0,
            },
        );
        tick += 1;
    }
    assert_eq!(bench.autonomy.state(), AssistState::Armed);
    let mut t = 0.0;
    while bench.autonomy.state() != AssistState::Previewing {
        assert!(t < 3.0, "no prediction after {t} s");
        let input = OperatorInput::hand_only(reach.pose(t));
        bench.autonomy.step(
            tick,
            &input,
            &RobotView {
                object: Some(&object),
                palm: &palm,
                ghost_q: &bench.q0,
            },
        );
        tick += 1;
        t += dt;
    }
    tick
}

fn step(
    bench: &mut Bench,
    tick: u64,
    input: &OperatorInput,
) -> teleassist::assist::AutonomyCommand {
    let object = bench.t_world_door;
    let palm = bench.rest;
    bench.autonomy.step(
        tick,
        input,
        &RobotView {
            object: Some(&object),
            palm: &palm,
            ghost_q: &bench.q0,
        },
    )
}

#[test]
fn a_lever_reach_is_recognized_previewed_and_played_by_the_joystick() {
    let mut bench = bench();
    let mut tick = reach_until_preview(&mut bench);
    let recognized = bench.autonomy.recognized().expect("recognized").clone();
    assert_eq!(recognized.task, DoorTask::OpenLever.index());
    let preview = bench.autonomy.preview().expect("preview");
    assert_eq!(
        preview.joint_trajectory.len(),
        bench.autonomy.reference().len()
    );
    assert_eq!(preview.palm_spline.len(), bench.autonomy.reference().len());
    // The reference ends in the template: its last ProMP sample is the template's first
    // waypoint, the lever pre-grasp.
    let length = *bench.autonomy.interface().reference().unwrap();
    let handover = bench.autonomy.reference()[length.promp_samples - 1];
    assert!(
        (handover.translation.vector - bench.lever_goal.translation.vector).norm() < 0.02,
        "ProMP end {:?} vs pre-grasp {:?}",
        handover.translation.vector,
        bench.lever_goal.translation.vector
    );
    // Previewing holds the robot still whatever the hand does.
    let at_goal = OperatorInput::hand_only(bench.lever_goal);
    let hold = step(&mut bench, tick, &at_goal);
    assert_eq!(hold.source, CommandSource::Hold);
    tick += 1;
    let mut accept = OperatorInput::hand_only(bench.lever_goal);
    accept.accept = true;
    step(&mut bench, tick, &accept);
    tick += 1;
    assert_eq!(bench.autonomy.state(), AssistState::Executing);

    // Half tilt for a while, then zero tilt: the reference stands still.
    let mut progress = bench.autonomy.progress();
    let mut tilted = OperatorInput::hand_only(bench.rest);
    tilted.tilt = 0.5;
    for _ in 0..100 {
        step(&mut bench, tick, &tilted);
        tick += 1;
        assert!(bench.autonomy.progress() >= progress);
        progress = bench.autonomy.progress();
    }
    assert!(progress > 0.0);
    let still = OperatorInput::hand_only(bench.rest);
    let first = step(&mut bench, tick, &still);
    for _ in 0..50 {
        tick += 1;
        let again = step(&mut bench, tick, &still);
        assert_eq!(again.palm.position, first.palm.position);
        assert_eq!(again.palm.linear_velocity, Vector3::zeros());
    }
    assert_eq!(bench.autonomy.progress(), progress);

    // Full tilt to the end: the template's gripper commands fire in order, progress reaches 1.
    let mut full = OperatorInput::hand_only(bench.rest);
    full.tilt = 1.0;
    let mut grippers = Vec::new();
    while bench.autonomy.state() != AssistState::Done {
        let command = step(&mut bench, tick, &full);
        grippers.extend(command.gripper);
        tick += 1;
        assert!(tick < 100_000);
    }
    use teleassist::assist::GripperAction::{Close, Open};
    assert_eq!(grippers, vec![Open, Close, Open]);
    assert_eq!(bench.autonomy.progress(), 1.0);
    let states: Vec<AssistState> = bench.autonomy.events().iter().map(|e| e.to).collect();
    assert_eq!(
        states,
        vec![
            AssistState::Available,
            AssistState::Armed,
            AssistState::Generating,
            AssistState::Previewing,
            AssistState::Executing,
            AssistState::Affordance,
            AssistState::Done
        ]
    );
    for e in bench.autonomy.events() {
        assert!(is_allowed_transition(e.from, e.to));
    }
}

#[test]
fn a_reach_for_the_leaf_is_recognized_as_push_leaf_and_ends_without_a_template() {
    let mut bench = bench();
    let goal = bench.leaf_goal;
    reach_for_until_preview(&mut bench, goal);
    let recognized = bench.autonomy.recognized().expect("recognized");
    assert_eq!(recognized.task, DoorTask::PushLeaf.index());
    let length = bench.autonomy.interface().reference().unwrap();
    assert_eq!(length.template_samples, 0);
    let end = bench.autonomy.reference().last().unwrap();
    assert!((end.translation.vector - goal.translation.vector).norm() < 0.02);
}

/// While recognition cannot decide, each new sample is reported as ambiguous, the interface
/// stays in `Generating` and keeps collecting, up to the collection limit, where it gives up
/// (and the operator may exit). Ambiguity is forced here by a margin no likelihood gap can
/// clear; the seeded sweep (`teleassist assist-sweep`) counts the runs whose real first
/// prediction was ambiguous.
#[test]
fn an_ambiguous_start_is_reported_and_the_collection_goes_on() {
    use teleassist::assist::LogEntry;
    let mut settings = AutonomySettings::default();
    settings.predict.recognition.ambiguity_margin = f64::MAX;
    let mut bench = bench_with("centre", settings);
    let reach = HumanReach {
        start: bench.rest,
        goal: bench.lever_goal,
        duration: 2.0,
        bulge: Vector3::zeros(),
    };
    let mut input = OperatorInput::hand_only(bench.rest);
    input.assist_pressed = true;
    let mut tick = 0;
    step(&mut bench, tick, &input);
    let dt = AutonomySettings::default().control_dt;
    for k in 0..800 {
        tick += 1;
        step(
            &mut bench,
            tick,
            &OperatorInput::hand_only(reach.pose(k as f64 * dt)),
        );
        assert!(matches!(
            bench.autonomy.state(),
            AssistState::Armed | AssistState::Generating
        ));
    }
    assert_eq!(bench.autonomy.state(), AssistState::Generating);
    let ambiguous: Vec<usize> = bench
        .autonomy
        .log()
        .iter()
        .filter_map(|e| match e {
            LogEntry::Ambiguous {
                observed_samples, ..
            } => Some(*observed_samples),
            _ => None,
        })
        .collect();
    assert!(ambiguous.len() >= 5, "{ambiguous:?}");
    assert!(
        ambiguous.windows(2).all(|w| w[1] == w[0] + 1),
        "{ambiguous:?}"
    );
    assert!(matches!(
        bench.autonomy.log().last(),
        Some(LogEntry::GaveUp { observed_samples, .. }) if observed_samples == ambiguous.last().unwrap()
    ));
    assert!(bench.autonomy.recognized().is_none());
}

/// Per-tick code allocates nothing: direct control, and joystick execution through the
/// template with its gripper commands (the prediction itself allocates, once per motion).
#[test]
fn direct_control_and_execution_ticks_allocate_nothing() {
    let mut bench = bench();
    let still = OperatorInput::hand_only(bench.rest);
    let mut tick = 0;
    step(&mut bench, tick, &still);
    let direct = allocations_during(|| {
        for _ in 0..200 {
            tick += 1;
            step(&mut bench, tick, &still);
        }
    });
    assert_eq!(
        direct, 0,
        "{direct} allocations in 200 direct-control ticks"
    );
    let mut bench = self::bench();
    let mut tick = reach_until_preview(&mut bench);
    let mut accept = OperatorInput::hand_only(bench.rest);
    accept.accept = true;
    step(&mut bench, tick, &accept);
    let mut full = OperatorInput::hand_only(bench.rest);
    full.tilt = 1.0;
    let executing = allocations_during(|| {
        while bench.autonomy.state() != AssistState::Done {
            tick += 1;
            step(&mut bench, tick, &full);
        }
    });
    assert_eq!(executing, 0, "{executing} allocations while executing");
}

#[test]
fn exit_returns_to_direct_control_and_reject_waits_for_a_new_motion() {
    let mut bench = bench();
    let mut tick = reach_until_preview(&mut bench);
    let mut reject = OperatorInput::hand_only(bench.lever_goal);
    reject.reject = true;
    step(&mut bench, tick, &reject);
    tick += 1;
    assert_eq!(bench.autonomy.state(), AssistState::Generating);
    assert!(bench.autonomy.observed().is_empty());
    // The hand resting where it was does not start a new collection.
    for _ in 0..50 {
        let at_goal = OperatorInput::hand_only(bench.lever_goal);
        step(&mut bench, tick, &at_goal);
        tick += 1;
    }
    assert!(bench.autonomy.observed().is_empty());
    let mut exit = OperatorInput::hand_only(bench.rest);
    exit.exit = true;
    let command = step(&mut bench, tick, &exit);
    assert_eq!(bench.autonomy.state(), AssistState::Available);
    assert_eq!(command.source, CommandSource::Operator);
    assert_eq!(
        command.palm.position,
        Some(bench.rest.translation.vector),
        "direct control follows the hand"
    );
    assert!(
        bench
            .autonomy
            .events()
            .iter()
            .any(|e| e.to == AssistState::Disengaged)
    );
    let _ = &bench.model;
}

/// End to end on the plant: perception, the scripted operator, the autonomy, the control chain,
/// from each start pose of the feasibility scenario (seed 1; the 100-seed statistics are
/// `teleassist assist-sweep`'s, checked by .ci/run).
#[test]
fn the_assisted_robot_opens_the_feasibility_door_from_every_start() {
    let setup = TrialSetup::door_assistance(&feasibility(), TrialSettings::default()).unwrap();
    let options = AssistedRunOptions::default();
    for start in ["left", "centre", "right"] {
        let figures = assisted_run(&setup, &options, start, DoorTask::OpenLever, 1, false).unwrap();
        println!("{}", figures.render());
        assert!(
            figures.opened(),
            "{start}: not opened:\n{}",
            figures.render()
        );
        assert_eq!(figures.recognized, Some(DoorTask::OpenLever), "{start}");
        assert!(!figures.trial.fell, "{start}");
        assert!(figures.object_position_error_m.unwrap() < 0.05, "{start}");
        let states: Vec<AssistState> = figures.events.iter().map(|e| e.to).collect();
        assert_eq!(
            &states[..6],
            &[
                AssistState::Available,
                AssistState::Armed,
                AssistState::Generating,
                AssistState::Previewing,
                AssistState::Executing,
                AssistState::Affordance
            ],
            "{start}"
        );
        for e in &figures.events {
            assert!(is_allowed_transition(e.from, e.to));
        }
    }
}
