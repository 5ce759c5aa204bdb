//! The robot can physically do the task: the whole-body controller,
//! given the scripted ground-truth reach–grasp–turn–push sequence (the affordance template
//! placed with the true door, `studies::door_opening`), opens the feasibility door from each of
//! its three start poses within 30 s of simulated time, and each of the four other doors from
//! its centre pose, without falling, slipping or leaving the joint limits, through a real grasp
//! and a released latch.
//!
//! Every figure is measured on the plant at every 1 ms tick; each run stops at success.
//! `--nocapture` prints the figures.

use teleassist::sim::PlantBackend;
use teleassist::studies::door_opening::{DoorRunOptions, run_door_opening};

use crate::support::door_checks::*;
use crate::support::root;

fn open(scenario: &str, start: &str) -> teleassist::studies::door_opening::DoorRunFigures {
    open_on(scenario, start, PlantBackend::Rapier)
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
    use teleassist::training::hand_for_handle;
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
    let path = root().join("scenarios/door-feasibility.toml");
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
