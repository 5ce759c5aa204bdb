//! Grasp acceptance: closing the gripper with the palm within tolerance of a lever's
//! grip region attaches hand and lever (and the hand then carries the lever's load); 3 cm off
//! (or turned 0.5 rad off the bar) it closes on nothing; opening detaches without a velocity
//! kick; a reset releases.
//!
//! nadia stands at the nominal pose under the joint hold; the feasibility door is placed so
//! that its lever's nominal grasp frame is at the left palm (the door moved to the robot,
//! not the robot to the door), the leaf beside the robot's left side.

use nalgebra::{UnitQuaternion, Vector3};
use teleassist::control::JointHold;
use teleassist::robot::{Force, Model, standing_configuration};
use teleassist::scenario::Door;
use teleassist::sim::{
    DoorGeometry, DoorId, GraspOutcome, GripperCommand, ObjectBody, Plant, PlantConfig,
    RapierPlant, Side,
};

use crate::support::{self, world};

struct Bench {
    model: Model,
    plant: RapierPlant,
    hold: JointHold,
}

impl Bench {
    /// The robot standing, settled for 0.3 s.
    fn new() -> Bench {
        let (model, _) = support::nadia_urdf();
        let q = standing_configuration(&model, [0.0, 0.0], 0.0);
        let (model, plant, hold) = world::standing_plant(&q, PlantConfig::default());
        let mut b = Bench { model, plant, hold };
        b.run(0.3);
        b
    }

    fn run(&mut self, seconds: f64) {
        let steps = (seconds / self.plant.dt()).round() as usize;
        for _ in 0..steps {
            world::step_held(&self.model, &mut self.plant, &mut self.hold);
        }
    }

    /// Adds the feasibility door with its lever's grasp frame at the left palm, then moved
    /// by `shift` (world) and turned by `yaw` about the vertical through the palm.
    fn door_at_left_palm(&mut self, shift: Vector3<f64>, yaw: f64) -> DoorId {
        self.door_at_palm(Side::Left, shift, yaw)
    }

    /// The same beside either hand: the leaf outside that hand, its approach side facing it.
    fn door_at_palm(&mut self, hand: Side, shift: Vector3<f64>, yaw: f64) -> DoorId {
        let mut door: Door = world::door_of(&world::scenario("scenarios/door-feasibility.toml"));
        let palm = self.plant.palm_pose(hand);
        door.handle_height_m = palm.translation.vector.z;
        // Door X (the approach side) toward the robot (−Y beside the left hand, +Y beside the
        // right), so the lever runs along world X, the palm's grasp axis at the nominal pose.
        let facing = match hand {
            Side::Left => -std::f64::consts::FRAC_PI_2,
            Side::Right => std::f64::consts::FRAC_PI_2,
        };
        let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), facing + yaw);
        let geometry = DoorGeometry::new(&door, &self.plant.config().door).expect("a valid door");
        let grasp = geometry.grasp_in_door().translation.vector;
        let position = palm.translation.vector - rotation * grasp + shift;
        door.pose.position_m = [position.x, position.y, position.z];
        door.pose.orientation_xyzw = teleassist::pose::quaternion_to_xyzw(&rotation);
        self.plant.add_door(&door).expect("the door builds")
    }

    /// Palm speed over the next step, m/s.
    fn palm_speed_over_step(&mut self) -> f64 {
        let before = self.plant.palm_pose(Side::Left).translation.vector;
        self.run(self.plant.dt());
        let after = self.plant.palm_pose(Side::Left).translation.vector;
        (after - before).norm() / self.plant.dt()
    }
}

/// Turns door `id`'s lever with `torque` about its spindle for `seconds`; returns its angle.
fn load_lever(b: &mut Bench, id: DoorId, torque: f64, seconds: f64) -> f64 {
    let steps = (seconds / b.plant.dt()).round() as usize;
    let axis_in_handle = b.plant.door_geometry(id).expect("door").handle_axis;
    for _ in 0..steps {
        let s = b.plant.door_state(id).expect("door");
        let axis = s.handle_pose.rotation * axis_in_handle;
        b.plant
            .set_object_wrench(
                ObjectBody::DoorHandle(id),
                Force {
                    linear: Vector3::zeros(),
                    angular: axis * torque,
                },
            )
            .expect("a lever");
        b.run(b.plant.dt());
    }
    b.plant
        .set_object_wrench(ObjectBody::DoorHandle(id), Force::zero())
        .expect("a lever");
    b.plant.door_state(id).expect("door").handle_angle_rad
}

#[test]
fn closing_within_tolerance_attaches_and_the_hand_carries_the_lever() {
    let mut b = Bench::new();
    let id = b.door_at_left_palm(Vector3::zeros(), 0.0);
    b.plant.set_gripper(Side::Left, GripperCommand::Closed);
    let attempt = b.plant.last_grasp_attempt(Side::Left).expect("a close");
    match attempt.outcome {
        GraspOutcome::Attached { door, offset } => {
            assert_eq!(door, id);
            eprintln!(
                "attached: {:.2e} m, {:.2e} rad off",
                offset.distance_m, offset.angle_rad
            );
            assert!(offset.distance_m < 1e-9, "offset {offset:?}");
        }
        other => panic!("expected an attached grasp, got {other:?}"),
    }
    assert_eq!(b.plant.held_door(Side::Left), Some(id));
    assert_eq!(b.plant.held_door(Side::Right), None);
    // 1 N·m on the lever: free, it would turn to τ/k = 0.4 rad; the hand holds it.
    let k = world::door_of(&world::scenario("scenarios/door-feasibility.toml"))
        .handle_spring_stiffness_n_m_per_rad;
    let held_angle = load_lever(&mut b, id, 1.0, 0.5);
    eprintln!(
        "held lever under 1 N·m: {held_angle:.4} rad (free: {:.4})",
        1.0 / k
    );
    assert!(
        held_angle.abs() < 0.25 / k,
        "the grasped lever turned to {held_angle} rad"
    );
    // The grasp keeps the palm on the lever.
    let s = b.plant.door_state(id).expect("door");
    let palm = b.plant.palm_pose(Side::Left);
    let drift = (palm.translation.vector - s.grasp_pose.translation.vector).norm();
    assert!(
        drift < 2e-3,
        "palm {drift} m off the grasp frame while held"
    );
    // The right hand, at a door of its own beside it, grasps its lever and only its lever.
    let right = b.door_at_palm(Side::Right, Vector3::zeros(), 0.0);
    b.plant.set_gripper(Side::Right, GripperCommand::Closed);
    assert_eq!(b.plant.held_door(Side::Right), Some(right));
    assert_eq!(b.plant.held_door(Side::Left), Some(id));
}

#[test]
fn grasp_runs_are_bit_identical() {
    let run = || {
        let mut b = Bench::new();
        let id = b.door_at_left_palm(Vector3::zeros(), 0.0);
        b.plant.set_gripper(Side::Left, GripperCommand::Closed);
        load_lever(&mut b, id, 1.0, 0.2);
        b.plant.set_gripper(Side::Left, GripperCommand::Open);
        b.run(0.1);
        b.plant.configuration().map(f64::to_bits)
    };
    assert_eq!(run(), run());
}

#[test]
fn closing_three_centimetres_off_or_turned_off_the_bar_grasps_nothing() {
    for (shift, yaw, why) in [
        (Vector3::new(0.0, 0.03, 0.0), 0.0, "3 cm beside the bar"),
        (Vector3::new(0.0, 0.0, 0.03), 0.0, "3 cm above the bar"),
        (Vector3::zeros(), 0.5, "turned 0.5 rad off the bar"),
    ] {
        let mut b = Bench::new();
        let id = b.door_at_left_palm(shift, yaw);
        b.plant.set_gripper(Side::Left, GripperCommand::Closed);
        let attempt = b.plant.last_grasp_attempt(Side::Left).expect("a close");
        let GraspOutcome::Missed {
            nearest: Some((door, offset)),
        } = attempt.outcome
        else {
            panic!("{why}: expected a missed grasp, got {attempt:?}");
        };
        assert_eq!(door, id);
        assert_eq!(b.plant.held_door(Side::Left), None, "{why}");
        if yaw == 0.0 {
            assert!(
                (offset.distance_m - 0.03).abs() < 1e-9,
                "{why}: reported {} m",
                offset.distance_m
            );
        } else {
            assert!(
                (offset.angle_rad - 0.5).abs() < 0.05 && offset.distance_m < 0.02,
                "{why}: reported {offset:?}"
            );
        }
        // The gripper closed on nothing: the lever is free.
        let free = load_lever(&mut b, id, 1.0, 0.5);
        assert!(free > 0.3, "{why}: the lever is held ({free} rad)");
    }
    // Just within tolerance, it attaches.
    let mut b = Bench::new();
    b.door_at_left_palm(Vector3::new(0.0, 0.015, 0.0), 0.0);
    b.plant.set_gripper(Side::Left, GripperCommand::Closed);
    assert!(
        b.plant
            .last_grasp_attempt(Side::Left)
            .expect("a close")
            .attached()
    );
}

#[test]
fn opening_the_gripper_detaches_without_a_velocity_kick() {
    let mut b = Bench::new();
    let id = b.door_at_left_palm(Vector3::zeros(), 0.0);
    b.plant.set_gripper(Side::Left, GripperCommand::Closed);
    b.run(0.3);
    eprintln!(
        "lever angle while held: {:.2e} rad",
        b.plant.door_state(id).expect("door").handle_angle_rad
    );
    let mut held_speed = 0.0_f64;
    for _ in 0..20 {
        held_speed = held_speed.max(b.palm_speed_over_step());
    }
    b.plant.set_gripper(Side::Left, GripperCommand::Open);
    assert_eq!(b.plant.held_door(Side::Left), None);
    // A kick would show in the step of the release; after it the hand only relaxes the small
    // load the grasp carried (the hold's equilibrium is not exactly where the grasp held it).
    let first_step = b.palm_speed_over_step();
    let mut later = 0.0_f64;
    for _ in 0..20 {
        later = later.max(b.palm_speed_over_step());
    }
    eprintln!(
        "palm speed: held {held_speed:.2e} m/s, release step {first_step:.2e} m/s, \
         next 20 ms ≤ {later:.2e} m/s"
    );
    assert!(
        first_step < 1e-3,
        "the palm moved at {first_step} m/s in the release step"
    );
    // The lever, turned a little by the hand's weight while held, springs back to rest.
    b.run(0.3);
    let lever = b.plant.door_state(id).expect("door");
    assert!(
        lever.handle_angle_rad.abs() < 1e-3,
        "released lever at {} rad",
        lever.handle_angle_rad
    );
    // Detached: the lever turns freely again.
    assert!(load_lever(&mut b, id, 1.0, 0.5) > 0.3);
    // Closing again re-attaches; a reset releases.
    b.run(0.5);
    b.plant.set_gripper(Side::Left, GripperCommand::Closed);
    assert!(
        b.plant
            .last_grasp_attempt(Side::Left)
            .expect("a close")
            .attached()
    );
    let q = b.plant.configuration().clone();
    let v = b.plant.velocity().clone();
    b.plant.reset(&q, &v).expect("a valid state");
    assert_eq!(b.plant.held_door(Side::Left), None);
    assert_eq!(b.plant.last_grasp_attempt(Side::Left), None);
}
