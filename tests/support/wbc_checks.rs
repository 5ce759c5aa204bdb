//! The acceptance of the control chain, as functions of the plant backend, with their
//! thresholds: tests/control/sim_wbc.rs runs them on rapier, tests/mujoco/mujoco_plant.rs on
//! MuJoCo, so both plants are held to the same numbers.

use teleassist::operator::Script;
use teleassist::robot::nadia_urdf_path;
use teleassist::runtime::TrialFigures;
use teleassist::sim::PlantBackend;
use teleassist::studies::scripted::{ScriptOptions, run_script};

/// Slack on the joint position limits: rapier solves its limit constraints, it does not
/// project onto them (tests/world/sim_stand.rs).
pub const POSITION_LIMIT_SLACK: f64 = 1e-3;
/// Slack on the torque ratio for the interior-point tolerance of the torque rows.
pub const TORQUE_RATIO_SLACK: f64 = 1e-6;
/// The acceptance thresholds: stand (CoM drift, pelvis height change), feet (slip, lift),
/// reaches (palm position and orientation error from 2 s on), punch (chest orientation error
/// at the end).
pub const STAND_COM_DRIFT: f64 = 5e-3;
pub const STAND_PELVIS_HEIGHT: f64 = 1e-2;
pub const MAX_SLIP: f64 = 2e-3;
pub const MAX_LIFT: f64 = 1e-3;
pub const PALM_POSITION: f64 = 5e-3;
pub const PALM_ORIENTATION: f64 = 0.05;
pub const CHEST_ORIENTATION: f64 = 0.05;

/// Runs a script on nadia with default settings on `backend`, printing its figures.
pub fn run_on(script: Script, backend: PlantBackend) -> TrialFigures {
    let mut options = ScriptOptions::default();
    options.plant.backend = backend;
    let figures =
        run_script(script, &nadia_urdf_path(), &options).expect("the scripted run starts");
    println!("{backend}: {}", figures.render());
    figures
}

/// Limits at every tick, no QP failure, no fall.
pub fn assert_limits_and_solves(f: &TrialFigures) {
    assert!(
        f.max_position_limit_violation <= POSITION_LIMIT_SLACK,
        "joint position limit exceeded by {} rad",
        f.max_position_limit_violation
    );
    assert!(
        f.max_velocity_ratio <= 1.0,
        "joint velocity at {} of its limit",
        f.max_velocity_ratio
    );
    assert!(
        f.max_effort_ratio <= 1.0 + TORQUE_RATIO_SLACK,
        "torque at {} of its limit",
        f.max_effort_ratio
    );
    assert_eq!(f.wbc_failures, 0, "WBC QP failures");
    assert_eq!(f.ik_failures, 0, "IK QP failures");
    assert!(!f.fell);
}

pub fn assert_feet_planted(f: &TrialFigures) {
    assert!(f.foot_slip <= MAX_SLIP, "foot slip {} m", f.foot_slip);
    assert!(f.foot_lift < MAX_LIFT, "foot lift {} m", f.foot_lift);
}

pub fn assert_balanced(f: &TrialFigures) {
    assert!(
        f.min_com_margin > 0.0,
        "CoM left the support polygon by {} m",
        -f.min_com_margin
    );
    assert_feet_planted(f);
}

pub fn assert_palms_settled(f: &TrialFigures) {
    let position = f.palm_position_error_max.expect("palms are tracked");
    let orientation = f.palm_orientation_error_max.expect("palms are tracked");
    assert!(
        position < PALM_POSITION,
        "palm position error {position} m from 2 s on"
    );
    assert!(
        orientation < PALM_ORIENTATION,
        "palm orientation error {orientation} rad from 2 s on"
    );
}

/// Stands 10 s without drift, slip or lift.
pub fn stands_ten_seconds(backend: PlantBackend) {
    let f = run_on(Script::Stand, backend);
    assert_eq!(f.simulated_seconds, 10.0);
    assert_limits_and_solves(&f);
    assert!(f.com_drift < STAND_COM_DRIFT, "CoM drift {} m", f.com_drift);
    assert!(
        f.pelvis_height_change < STAND_PELVIS_HEIGHT,
        "pelvis height change {} m",
        f.pelvis_height_change
    );
    assert_feet_planted(&f);
}

/// The right palm reaches its goal; balance holds.
pub fn reaches_with_the_right_palm(backend: PlantBackend) {
    let f = run_on(Script::Reach, backend);
    assert_limits_and_solves(&f);
    assert_palms_settled(&f);
    assert_balanced(&f);
}

/// Both palms reach their goals; balance holds.
pub fn reaches_with_both_palms(backend: PlantBackend) {
    let f = run_on(Script::ReachBoth, backend);
    assert_limits_and_solves(&f);
    assert_palms_settled(&f);
    assert_balanced(&f);
}

/// A 40 N push on the palm keeps the CoM inside, without slip.
pub fn withstands_a_push(backend: PlantBackend) {
    let f = run_on(Script::Push, backend);
    assert_limits_and_solves(&f);
    assert_balanced(&f);
}

/// The punch keeps balance and reaches the chest orientation.
pub fn punches(backend: PlantBackend) {
    let f = run_on(Script::Punch, backend);
    assert_limits_and_solves(&f);
    let chest = f.chest_orientation_error_end.expect("the chest is tracked");
    assert!(
        chest < CHEST_ORIENTATION,
        "chest orientation error {chest} rad at the end"
    );
}
