//! Issue 5 acceptance, "the robot can physically do the task": the whole-body controller,
//! given the scripted ground-truth reach–grasp–turn–push sequence (the affordance template
//! placed with the true door, `study::door_opening`), opens the feasibility door from each of
//! its three start poses within 30 s of simulated time, and each of the four other doors from
//! its centre pose, without falling, slipping or leaving the joint limits, through a real grasp
//! and a released latch.
//!
//! Every figure is measured on the plant at every 1 ms tick; each run stops at success.
//! `--nocapture` prints the figures.

use std::path::PathBuf;

use teleassist::study::door_opening::DOOR_TIME_LIMIT_S;
use teleassist::study::{DoorRunFigures, DoorRunOptions, run_door_opening};

/// Issue 5 balance thresholds: no fall (pelvis height change < 5 cm), no foot slip > 2 cm.
const MAX_PELVIS_HEIGHT_CHANGE: f64 = 0.05;
const MAX_FOOT_SLIP: f64 = 0.02;
/// Slack on the joint position limits: rapier solves its limit constraints, it does not
/// project onto them (tests/sim_wbc.rs).
const POSITION_LIMIT_SLACK: f64 = 1e-3;

fn open(scenario: &str, start: &str) -> DoorRunFigures {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(scenario);
    let f = run_door_opening(&path, start, &DoorRunOptions::default())
        .unwrap_or_else(|e| panic!("{scenario} `{start}`: {e}"));
    println!("{scenario} `{start}`:\n{}", f.render());
    f
}

fn assert_opened(f: &DoorRunFigures, what: &str) {
    let grasp = f
        .grasp
        .unwrap_or_else(|| panic!("{what}: the gripper never closed"));
    assert!(grasp.attached(), "{what}: the grasp missed: {grasp:?}");
    let unlatched = f
        .unlatched_at_s
        .unwrap_or_else(|| panic!("{what}: the latch never released"));
    let opened = f.opened_at_s.unwrap_or_else(|| {
        panic!(
            "{what}: not open within {DOOR_TIME_LIMIT_S} s: leaf reached {:.3} rad of {:.3}",
            f.max_opening_rad, f.success_angle_rad
        )
    });
    assert!(opened <= DOOR_TIME_LIMIT_S, "{what}: opened at {opened} s");
    assert!(
        f.grasp_closed_at_s.is_some_and(|t| t < unlatched) && unlatched < opened,
        "{what}: grasp, unlatch and opening out of order"
    );
    let t = &f.trial;
    assert!(!t.fell, "{what}: fell");
    assert!(
        t.pelvis_height_change < MAX_PELVIS_HEIGHT_CHANGE,
        "{what}: pelvis height changed {} m",
        t.pelvis_height_change
    );
    assert!(
        t.foot_slip < MAX_FOOT_SLIP,
        "{what}: foot slip {} m",
        t.foot_slip
    );
    assert!(
        t.max_position_limit_violation <= POSITION_LIMIT_SLACK,
        "{what}: joint limit exceeded by {} rad",
        t.max_position_limit_violation
    );
    assert!(
        t.max_velocity_ratio <= 1.0,
        "{what}: joint velocity at {} of its limit",
        t.max_velocity_ratio
    );
    assert_eq!(
        t.wbc_joint_hold_ticks, 0,
        "{what}: the WBC fell back to the hold"
    );
}

#[test]
fn the_feasibility_door_opens_from_the_left_start() {
    let f = open("scenarios/door-feasibility.toml", "left");
    assert_opened(&f, "feasibility, left");
}

#[test]
fn the_feasibility_door_opens_from_the_centre_start() {
    let f = open("scenarios/door-feasibility.toml", "centre");
    assert_opened(&f, "feasibility, centre");
}

#[test]
fn the_feasibility_door_opens_from_the_right_start() {
    let f = open("scenarios/door-feasibility.toml", "right");
    assert_opened(&f, "feasibility, right");
}

#[test]
fn the_pull_door_opens_from_the_centre_start() {
    let f = open("scenarios/doors/pull.toml", "centre");
    assert_opened(&f, "pull, centre");
}

#[test]
fn the_left_hinged_door_opens_from_the_centre_start() {
    let f = open("scenarios/doors/left-hinge.toml", "centre");
    assert_opened(&f, "left hinge, centre");
}

#[test]
fn the_high_handle_door_opens_from_the_centre_start() {
    let f = open("scenarios/doors/high-handle.toml", "centre");
    assert_opened(&f, "high handle, centre");
}

#[test]
fn the_heavy_stiff_door_opens_from_the_centre_start() {
    let f = open("scenarios/doors/heavy-stiff.toml", "centre");
    assert_opened(&f, "heavy stiff, centre");
}

#[test]
fn the_hand_on_the_handle_side_is_chosen_from_geometry() {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use teleassist::scenario::StartPose;
    use teleassist::sim::Side;
    use teleassist::study::door_opening::hand_for_handle;
    let at = |x: f64, y: f64, yaw: f64| StartPose {
        name: "p".into(),
        position_m: [x, y],
        approach_yaw_rad: yaw,
    };
    let handle =
        Isometry3::from_parts(Translation3::new(2.0, 0.3, 1.0), UnitQuaternion::identity());
    assert_eq!(hand_for_handle(&at(1.6, 0.0, 0.0), &handle), Side::Left);
    assert_eq!(hand_for_handle(&at(1.6, 0.6, 0.0), &handle), Side::Right);
    // Facing back (yaw π) swaps the sides.
    assert_eq!(
        hand_for_handle(&at(2.4, 0.0, std::f64::consts::PI), &handle),
        Side::Right
    );
}

#[test]
fn an_unknown_start_pose_is_an_error_naming_the_file_and_the_choices() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/door-feasibility.toml");
    let message = match run_door_opening(&path, "porch", &DoorRunOptions::default()) {
        Ok(_) => panic!("ran from an unknown start pose"),
        Err(e) => e.to_string(),
    };
    assert!(message.contains("door-feasibility.toml"), "{message}");
    assert!(message.contains("`porch`"), "{message}");
    assert!(message.contains("left, centre, right"), "{message}");
    let options = DoorRunOptions {
        time_limit_s: -1.0,
        ..DoorRunOptions::default()
    };
    assert!(run_door_opening(&path, "centre", &options).is_err());
}
