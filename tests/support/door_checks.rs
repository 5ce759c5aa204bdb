//! The acceptance of the scripted door opening, as functions of the plant backend, with
//! their thresholds: tests/trials/sim_door_opening.rs runs them on rapier,
//! tests/mujoco/mujoco_plant.rs on MuJoCo.

use teleassist::sim::PlantBackend;
use teleassist::studies::door_opening::DOOR_TIME_LIMIT_S;
use teleassist::studies::door_opening::{DoorRunFigures, DoorRunOptions, run_door_opening};

/// Balance while opening: no fall (pelvis height change < 5 cm), no foot slip > 2 cm.
pub const MAX_PELVIS_HEIGHT_CHANGE: f64 = 0.05;
pub const MAX_FOOT_SLIP: f64 = 0.02;
/// Slack on the joint position limits: rapier solves its limit constraints, it does not
/// project onto them (tests/control/sim_wbc.rs).
pub const POSITION_LIMIT_SLACK: f64 = 1e-3;

/// Opens the first door of `scenario` from `start` on `backend`, printing the figures.
pub fn open_on(scenario: &str, start: &str, backend: PlantBackend) -> DoorRunFigures {
    let path = super::root().join(scenario);
    let mut options = DoorRunOptions::default();
    options.settings.plant.backend = backend;
    let f = run_door_opening(&path, start, &options)
        .unwrap_or_else(|e| panic!("{scenario} `{start}` on {backend}: {e}"));
    println!("{scenario} `{start}` on {backend}:\n{}", f.render());
    f
}

/// The door runs: the feasibility door from each start, the other doors from the centre
/// (scenario, start).
pub const DOOR_RUNS: [(&str, &str); 7] = [
    ("scenarios/door-feasibility.toml", "left"),
    ("scenarios/door-feasibility.toml", "centre"),
    ("scenarios/door-feasibility.toml", "right"),
    ("scenarios/doors/pull.toml", "centre"),
    ("scenarios/doors/left-hinge.toml", "centre"),
    ("scenarios/doors/high-handle.toml", "centre"),
    ("scenarios/doors/heavy-stiff.toml", "centre"),
];

pub fn assert_opened(f: &DoorRunFigures, what: &str) {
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
