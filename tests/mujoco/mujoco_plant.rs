//! The MuJoCo plant (cargo feature `mujoco`) held to the rapier plant's acceptance numbers:
//! the plant-level stand and contact read-out (tests/world/sim_stand.rs), the control chain's
//! stand, reaches, push and punch (tests/control/sim_wbc.rs) and the scripted door openings
//! (tests/trials/sim_door_opening.rs), each through the same functions and thresholds as
//! on rapier, from tests/support. Then what is MuJoCo's own: the scene it compiles, grasps
//! that hold their pose, and bit-identical runs.
//!
//! Part of `cargo test` (the `mujoco` feature is on by default; the build fetches the library).

use std::f64::consts::FRAC_PI_2;

use nalgebra::{DVector, UnitQuaternion, Vector3};
use teleassist::control::{JointHold, JointHoldGains};
use teleassist::robot::{Force, Model};
use teleassist::scenario::{PoseSpec, WorldObject, load_scenario};
use teleassist::sim::{
    DoorGeometry, DoorId, GraspOutcome, GripperCommand, MujocoPlant, ObjectBody, Plant,
    PlantBackend, PlantConfig, Side, WorldObjectId,
};

use crate::support::{counting_alloc, door_checks, nadia_urdf, root, stand_checks, wbc_checks};

const MUJOCO: PlantBackend = PlantBackend::Mujoco;

#[test]
fn stands_ten_seconds_under_the_joint_hold() {
    stand_checks::assert_stands(&stand_checks::run_stand(10.0, MUJOCO));
}

#[test]
fn contact_friction_balances_a_steady_push() {
    stand_checks::contact_friction_balances_a_steady_push(MUJOCO);
}

#[test]
fn the_control_chain_stands_ten_seconds() {
    wbc_checks::stands_ten_seconds(MUJOCO);
}

#[test]
fn the_right_palm_reaches_its_goal() {
    wbc_checks::reaches_with_the_right_palm(MUJOCO);
}

#[test]
fn both_palms_reach_their_goals() {
    wbc_checks::reaches_with_both_palms(MUJOCO);
}

#[test]
fn a_40_newton_push_keeps_the_com_inside_without_slip() {
    wbc_checks::withstands_a_push(MUJOCO);
}

#[test]
fn the_punch_keeps_balance_and_reaches_the_chest_orientation() {
    wbc_checks::punches(MUJOCO);
}

fn assert_door_run(index: usize) {
    let (scenario, start) = door_checks::DOOR_RUNS[index];
    let f = door_checks::open_on(scenario, start, MUJOCO);
    door_checks::assert_opened(&f, &format!("{scenario} `{start}` on MuJoCo"));
}

#[test]
fn the_feasibility_door_opens_from_the_left_start() {
    assert_door_run(0);
}

#[test]
fn the_feasibility_door_opens_from_the_centre_start() {
    assert_door_run(1);
}

#[test]
fn the_feasibility_door_opens_from_the_right_start() {
    assert_door_run(2);
}

#[test]
fn the_pull_door_opens_from_the_centre_start() {
    assert_door_run(3);
}

#[test]
fn the_left_hinged_door_opens_from_the_centre_start() {
    assert_door_run(4);
}

#[test]
fn the_high_handle_door_opens_from_the_centre_start() {
    assert_door_run(5);
}

#[test]
fn the_heavy_stiff_door_opens_from_the_centre_start() {
    assert_door_run(6);
}

/// nadia standing at the feasibility door's centre start, the door in the scene.
fn door_plant() -> (Model, MujocoPlant, DoorId) {
    let (model, text) = nadia_urdf();
    let scenario =
        load_scenario(&root().join("scenarios/door-feasibility.toml")).expect("scenario");
    let start = &scenario.robot.start_poses[1];
    let q =
        teleassist::robot::standing_configuration(&model, start.position_m, start.approach_yaw_rad);
    let (plant, ids) = MujocoPlant::new(
        model.clone(),
        &text,
        PlantConfig {
            backend: MUJOCO,
            ..PlantConfig::default()
        },
        &q,
        &scenario.objects,
    )
    .expect("the MuJoCo plant builds");
    let door = match ids.as_slice() {
        [WorldObjectId::Door(d)] => *d,
        other => panic!("expected one door, got {other:?}"),
    };
    (model, plant, door)
}

#[test]
fn the_scene_holds_the_robot_and_the_scenario_door() {
    let (model, plant, door) = door_plant();
    let mjcf = plant.mjcf();
    for name in [
        "b0",
        "door0_leaf",
        "door0_handle",
        "door0_hinge",
        "door0_latch",
        "grasp1_door0",
    ] {
        assert!(
            mjcf.contains(&format!("name=\"{name}\"")),
            "no `{name}` in the scene"
        );
    }
    assert_eq!(mjcf.matches("<joint name=\"j").count(), model.n_joints());
    let state = plant.door_state(door).expect("the door exists");
    assert!(state.latched);
    assert_eq!(state.opening_angle_rad, 0.0);
    let geometry = plant.door_geometry(door).expect("geometry");
    let expected = geometry.door_pose * geometry.grasp_in_door();
    assert!((state.grasp_pose.translation.vector - expected.translation.vector).norm() < 1e-12);
    let mut boxes = Vec::new();
    plant.world_boxes_into(&mut boxes);
    assert_eq!(boxes.len(), 4, "leaf, two jambs and the head");
}

/// The latch holds the leaf against a push until the lever is turned past the unlatch angle;
/// the leaf then swings, and stays unlatched when the lever is let go.
#[test]
fn the_latch_holds_until_the_lever_turns() {
    let (model, mut plant, door) = door_plant();
    let q = plant.configuration().clone();
    let hold = |plant: &mut MujocoPlant, steps: usize| {
        for _ in 0..steps {
            plant.step();
        }
        let _ = &model;
    };
    plant.reset(&q, &DVector::zeros(model.nv())).expect("reset");
    let state = plant.door_state(door).expect("door");
    let geometry = plant.door_geometry(door).expect("geometry").clone();
    // Push the leaf open at its latch edge's height, in the opening direction.
    let open_torque = state.leaf_pose.rotation * geometry.hinge_axis * 20.0;
    plant
        .set_object_wrench(
            ObjectBody::DoorLeaf(door),
            Force {
                linear: Vector3::zeros(),
                angular: open_torque,
            },
        )
        .expect("finite");
    hold(&mut plant, 300);
    let latched = plant.door_state(door).expect("door");
    assert!(latched.latched);
    assert!(
        latched.opening_angle_rad.abs() < 2e-3,
        "latched leaf moved {} rad",
        latched.opening_angle_rad
    );
    // Turn the lever with a torque about its axis well above its spring at full range.
    let lever_torque = latched.handle_pose.rotation * geometry.handle_axis * 8.0;
    plant
        .set_object_wrench(
            ObjectBody::DoorHandle(door),
            Force {
                linear: Vector3::zeros(),
                angular: lever_torque,
            },
        )
        .expect("finite");
    hold(&mut plant, 500);
    let open = plant.door_state(door).expect("door");
    assert!(
        !open.latched,
        "the lever at {} rad did not unlatch",
        open.handle_angle_rad
    );
    assert!(
        open.opening_angle_rad > 0.02,
        "leaf at {} rad",
        open.opening_angle_rad
    );
    plant.clear_external_wrenches();
    hold(&mut plant, 300);
    let released = plant.door_state(door).expect("door");
    assert!(
        released.handle_angle_rad < 0.05,
        "lever did not spring back"
    );
    assert!(!released.latched, "an open door latched again");
}

/// The standing robot, settled 0.3 s under the joint hold, with the feasibility door placed
/// beside it so that the lever's nominal grasp frame is at the left palm (the door moved to
/// the robot, as in tests/world/sim_grasp.rs), shifted by `shift`. Returns the plant (at the
/// settled state), the door and the hold.
fn door_at_left_palm(shift: Vector3<f64>) -> (Model, MujocoPlant, DoorId, JointHold) {
    let (model, text) = nadia_urdf();
    let q0 = teleassist::robot::nominal_configuration(&model);
    let config = PlantConfig {
        backend: MUJOCO,
        ..PlantConfig::default()
    };
    let gains =
        JointHoldGains::from_effort_limits(&model, &q0, config.armature, 0.1, 1.0).expect("gains");
    let mut hold =
        JointHold::new(&model, q0.clone(), gains, ["LEFT_SOLE", "RIGHT_SOLE"]).expect("hold");
    let (mut probe, _) =
        MujocoPlant::new(model.clone(), &text, config.clone(), &q0, &[]).expect("the plant builds");
    for _ in 0..300 {
        let tau = hold.torques(&model, probe.configuration(), probe.velocity());
        probe.set_joint_torques(tau).expect("finite");
        probe.step();
    }
    let palm = probe.palm_pose(Side::Left);
    let scenario =
        load_scenario(&root().join("scenarios/door-feasibility.toml")).expect("scenario");
    let Some(WorldObject::Door(mut door)) = scenario.objects.first().cloned() else {
        panic!("the feasibility scenario starts with its door");
    };
    door.handle_height_m = palm.translation.vector.z;
    // Door X (its approach side) toward the robot, −Y beside the left hand: the lever runs
    // along world X, the palm's grasp axis at the nominal pose.
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -FRAC_PI_2);
    let geometry = DoorGeometry::new(&door, &config.door).expect("a valid door");
    let position =
        palm.translation.vector - rotation * geometry.grasp_in_door().translation.vector + shift;
    door.pose = PoseSpec {
        position_m: [position.x, position.y, position.z],
        orientation_xyzw: [rotation.i, rotation.j, rotation.k, rotation.w],
    };
    let (mut plant, ids) = MujocoPlant::new(
        model.clone(),
        &text,
        config,
        &q0,
        &[WorldObject::Door(door)],
    )
    .expect("the plant builds");
    plant
        .reset(probe.configuration(), probe.velocity())
        .expect("the settled state");
    let [WorldObjectId::Door(id)] = ids[..] else {
        panic!("expected one door, got {ids:?}");
    };
    (model, plant, id, hold)
}

fn step_held(model: &Model, plant: &mut MujocoPlant, hold: &mut JointHold, steps: usize) {
    for _ in 0..steps {
        let tau = hold.torques(model, plant.configuration(), plant.velocity());
        plant.set_joint_torques(tau).expect("finite");
        plant.step();
    }
}

/// Turns the lever with `torque` about its spindle for `steps`; returns its angle.
fn load_lever(
    model: &Model,
    plant: &mut MujocoPlant,
    hold: &mut JointHold,
    id: DoorId,
    torque: f64,
    steps: usize,
) -> f64 {
    let axis_in_handle = plant.door_geometry(id).expect("door").handle_axis;
    for _ in 0..steps {
        let s = plant.door_state(id).expect("door");
        plant
            .set_object_wrench(
                ObjectBody::DoorHandle(id),
                Force {
                    linear: Vector3::zeros(),
                    angular: s.handle_pose.rotation * axis_in_handle * torque,
                },
            )
            .expect("a lever");
        step_held(model, plant, hold, 1);
    }
    plant.clear_external_wrenches();
    plant.door_state(id).expect("door").handle_angle_rad
}

/// The grasp acceptance of tests/world/sim_grasp.rs on MuJoCo, with its numbers: closing on the
/// grasp frame attaches (no offset), the held lever resists 1 N·m (free it would turn to
/// τ/k = 0.4 rad), the palm stays on the grip, and opening releases without a kick.
#[test]
fn a_grasp_within_tolerance_attaches_holds_and_releases() {
    let (model, mut plant, id, mut hold) = door_at_left_palm(Vector3::zeros());
    plant.set_gripper(Side::Left, GripperCommand::Closed);
    let attempt = plant.last_grasp_attempt(Side::Left).expect("a close");
    match attempt.outcome {
        GraspOutcome::Attached { door, offset } => {
            assert_eq!(door, id);
            assert!(offset.distance_m < 1e-9, "offset {offset:?}");
        }
        other => panic!("expected an attached grasp, got {other:?}"),
    }
    assert_eq!(plant.held_door(Side::Left), Some(id));
    let scenario =
        load_scenario(&root().join("scenarios/door-feasibility.toml")).expect("scenario");
    let Some(WorldObject::Door(door)) = scenario.objects.first() else {
        panic!("the feasibility scenario starts with its door");
    };
    let k = door.handle_spring_stiffness_n_m_per_rad;
    let held_angle = load_lever(&model, &mut plant, &mut hold, id, 1.0, 500);
    assert!(
        held_angle.abs() < 0.25 / k,
        "the grasped lever turned to {held_angle} rad"
    );
    let s = plant.door_state(id).expect("door");
    let drift =
        (plant.palm_pose(Side::Left).translation.vector - s.grasp_pose.translation.vector).norm();
    assert!(
        drift < 2e-3,
        "palm {drift} m off the grasp frame while held"
    );
    plant.set_gripper(Side::Left, GripperCommand::Open);
    assert_eq!(plant.held_door(Side::Left), None);
    let before = plant.palm_pose(Side::Left).translation.vector;
    step_held(&model, &mut plant, &mut hold, 1);
    let speed = (plant.palm_pose(Side::Left).translation.vector - before).norm() / plant.dt();
    assert!(speed < 0.05, "the release kicked the palm to {speed} m/s");
    let free = load_lever(&model, &mut plant, &mut hold, id, 1.0, 500);
    assert!(free > 0.3, "the released lever is still held ({free} rad)");
}

/// 3 cm beside the bar the gripper closes on nothing, and says how far off it was.
#[test]
fn a_grasp_three_centimetres_off_misses() {
    let (model, mut plant, id, mut hold) = door_at_left_palm(Vector3::new(0.0, 0.03, 0.0));
    plant.set_gripper(Side::Left, GripperCommand::Closed);
    let attempt = plant.last_grasp_attempt(Side::Left).expect("a close");
    let GraspOutcome::Missed {
        nearest: Some((door, offset)),
    } = attempt.outcome
    else {
        panic!("expected a missed grasp, got {attempt:?}");
    };
    assert_eq!(door, id);
    assert!((offset.distance_m - 0.03).abs() < 1e-9, "{offset:?}");
    let free = load_lever(&model, &mut plant, &mut hold, id, 1.0, 500);
    assert!(free > 0.3, "the lever is held ({free} rad)");
}

/// Same inputs, same bits: two plants stepped alike, and a plant reset to its start, agree
/// exactly.
#[test]
fn runs_are_bit_identical_and_reset_repeats_them() {
    let run = |plant: &mut MujocoPlant, model: &Model| {
        let mut tau = DVector::zeros(model.n_joints());
        for tick in 0..400 {
            for (i, t) in tau.iter_mut().enumerate() {
                *t = 5.0 * ((tick as f64) * 0.01 + i as f64).sin();
            }
            plant.set_joint_torques(&tau).expect("finite");
            plant.step();
        }
        (plant.configuration().clone(), plant.velocity().clone())
    };
    let (model, mut a, _) = door_plant();
    let (_, mut b, _) = door_plant();
    let q0 = a.configuration().clone();
    let first = run(&mut a, &model);
    assert_eq!(first, run(&mut b, &model));
    a.reset(&q0, &DVector::zeros(model.nv())).expect("reset");
    assert_eq!(a.tick(), 0);
    assert_eq!(first, run(&mut a, &model));
}

/// Per-tick code allocates nothing (developers' rules): a MuJoCo step with the door and the
/// punch targets in the scene, torques, wrenches and every read-out. (MuJoCo's own work
/// happens in the arena of its mjData, allocated once.)
#[test]
fn a_step_and_the_read_outs_allocate_nothing() {
    let (model, text) = nadia_urdf();
    let q = teleassist::robot::nominal_configuration(&model);
    let mut objects = load_scenario(&root().join("scenarios/door-feasibility.toml"))
        .expect("scenario")
        .objects;
    objects.extend(
        load_scenario(&root().join("scenarios/punch-rms.toml"))
            .expect("scenario")
            .objects
            .into_iter()
            .filter(|o| matches!(o, WorldObject::PunchTarget(_))),
    );
    let config = PlantConfig {
        backend: MUJOCO,
        ..PlantConfig::default()
    };
    let (mut plant, ids) =
        MujocoPlant::new(model.clone(), &text, config, &q, &objects).expect("the plant builds");
    let WorldObjectId::Door(door) = ids[0] else {
        panic!("the first object is the door");
    };
    assert!(ids.len() > 1, "the punch targets are in the scene");
    assert!(plant.mjcf().contains("name=\"target0\""));
    let tau = DVector::from_element(model.n_joints(), 1.0);
    let mut boxes = Vec::with_capacity(16);
    for _ in 0..10 {
        plant.set_joint_torques(&tau).expect("finite");
        plant.step();
    }
    let before = counting_alloc::allocations_so_far();
    let mut checksum = 0.0;
    for _ in 0..10 {
        plant.set_joint_torques(&tau).expect("finite");
        plant.set_external_wrench(0, Force::zero()).expect("a body");
        plant
            .set_object_wrench(ObjectBody::DoorLeaf(door), Force::zero())
            .expect("a door");
        plant.step();
        let s = plant.door_state(door).expect("a door");
        checksum += s.opening_angle_rad + s.marker_pose.translation.x;
        checksum += plant.foot_contact(Side::Left).normal_force;
        checksum += plant.target_touches().len() as f64;
        plant.world_boxes_into(&mut boxes);
        checksum += boxes[0].half_extents.x;
        checksum += plant.palm_pose(Side::Right).translation.z;
        checksum += plant
            .nearest_lever(Side::Right)
            .map_or(0.0, |(_, o)| o.distance_m);
    }
    let allocations = counting_alloc::allocations_so_far() - before;
    assert!(checksum.is_finite());
    assert_eq!(allocations, 0, "{allocations} allocations in 10 ticks");
}

/// Punch targets on MuJoCo, as tests/world/sim_punch.rs checks them on rapier: the robot in the
/// air, a 10 cm cube 1 cm in front (+X) of its left hand, the whole robot flying at 3 m/s
/// along +X: one touch by the hand, at the step it crosses the gap, with the hand's normal
/// speed, a hit.
#[test]
fn a_fast_hand_registers_a_hit_with_its_normal_speed() {
    const GAP: f64 = 0.011;
    const EDGE: f64 = 0.1;
    // Half extents of the LEFT_HAND collision box (robots/nadia/nadia.urdf), its centre.
    const HAND_HALF_X: f64 = 0.045;
    const HAND_CENTRE_Z: f64 = -0.092;
    let (model, text) = nadia_urdf();
    let mut q = model.neutral_configuration();
    q[2] = 3.0;
    let hand_frame = model
        .frame_index_of_kind("LEFT_HAND", teleassist::robot::FrameKind::Link)
        .expect("nadia has a LEFT_HAND link");
    let hand_body = model.frames()[hand_frame].body;
    let config = PlantConfig {
        backend: MUJOCO,
        ..PlantConfig::default()
    };
    let (probe, _) =
        MujocoPlant::new(model.clone(), &text, config.clone(), &q, &[]).expect("builds");
    let centre = probe.frame_pose(hand_frame) * nalgebra::Point3::new(0.0, 0.0, HAND_CENTRE_Z);
    let scenario = load_scenario(&root().join("scenarios/punch-rms.toml")).expect("scenario");
    let mut pad = scenario
        .objects
        .iter()
        .find_map(|o| match o {
            WorldObject::PunchTarget(t) => Some(t.clone()),
            WorldObject::Door(_) => None,
        })
        .expect("the punch scenario has a target");
    pad.size_m = [EDGE; 3];
    pad.pose.position_m = [
        centre.x + HAND_HALF_X + GAP + 0.5 * EDGE,
        centre.y,
        centre.z,
    ];
    pad.pose.orientation_xyzw = [0.0, 0.0, 0.0, 1.0];
    let (mut plant, _) = MujocoPlant::new(
        model.clone(),
        &text,
        config,
        &q,
        &[WorldObject::PunchTarget(pad)],
    )
    .expect("builds");
    let speed = 3.0;
    let mut v = DVector::zeros(model.nv());
    v[0] = speed;
    plant.reset(&q, &v).expect("a valid state");
    let steps = ((GAP / speed + 0.01) / plant.dt()).round() as usize;
    for _ in 0..steps {
        plant.step();
    }
    let touches = plant.target_touches();
    assert_eq!(touches.len(), 1, "one entry, one touch: {touches:?}");
    let touch = touches[0];
    assert_eq!(touch.body, hand_body, "the left hand entered");
    assert!(
        (touch.impact_speed_m_per_s - speed).abs() < 1e-6,
        "impact speed {} m/s",
        touch.impact_speed_m_per_s
    );
    assert!((touch.normal - Vector3::x()).norm() < 1e-9);
    assert!(touch.is_hit);
    assert_eq!(touch.tick, (GAP / speed / plant.dt()).ceil() as u64);
}
