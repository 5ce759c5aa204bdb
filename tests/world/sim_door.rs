//! Door acceptance: the leaf stays shut when pushed with the handle untouched or
//! turned short of the unlatch angle; it opens past the success threshold when the handle is
//! turned past it and the leaf pushed; the handle springs back when released; a pull door
//! opens by pulling (and not by pushing); hinge side and swing direction follow the file; the
//! latch re-engages only when the leaf is back shut with the handle at rest. Plus the hinge's
//! viscous damping and Coulomb friction against the closed-form swing.
//!
//! The doors are the scenario files' (scenarios/door-feasibility.toml, scenarios/doors/*), the
//! robot stands at the file's centre start pose under the joint hold; forces on the door are
//! external wrenches (a test hand).

use nalgebra::{Point3, Vector3};
use teleassist::control::JointHold;
use teleassist::robot::{Force, Model, standing_configuration};
use teleassist::scenario::{Door, Opening, Scenario};
use teleassist::sim::{
    DoorGeometry, DoorId, DoorState, ObjectBody, Plant, PlantConfig, RapierPlant,
};

use crate::support::{self, world};

struct Bench {
    model: Model,
    plant: RapierPlant,
    hold: JointHold,
    id: DoorId,
    door: Door,
    geometry: DoorGeometry,
    scenario: Scenario,
}

impl Bench {
    fn new(file: &str) -> Bench {
        let scenario = world::scenario(file);
        let door = world::door_of(&scenario);
        let (model, _) = support::nadia_urdf();
        let start = scenario
            .robot
            .start_poses
            .iter()
            .find(|s| s.name == "centre")
            .expect("a centre start pose");
        let q = standing_configuration(&model, start.position_m, start.approach_yaw_rad);
        let (model, mut plant, hold) = world::standing_plant(&q, PlantConfig::default());
        let id = plant.add_door(&door).expect("the door builds");
        let geometry = plant.door_geometry(id).expect("the door exists").clone();
        Bench {
            model,
            plant,
            hold,
            id,
            door,
            geometry,
            scenario,
        }
    }

    fn state(&self) -> DoorState {
        self.plant.door_state(self.id).expect("the door exists")
    }

    /// `newtons` on the leaf at the lever's height and inset, normal to the leaf, toward the
    /// side it swings to (negative: toward the other side).
    fn push_leaf(&mut self, newtons: f64) {
        let s = self.state();
        let spindle = self.geometry.handle_in_leaf.translation.vector;
        let point = s.leaf_pose * Point3::new(0.0, spindle.y, spindle.z);
        let swing = match self.door.opening {
            Opening::Push => -1.0,
            Opening::Pull => 1.0,
        };
        let force = s.leaf_pose.rotation * Vector3::x() * (swing * newtons);
        let wrench = Force {
            linear: force,
            angular: Vector3::zeros(),
        }
        .moment_about(&(s.leaf_pose.translation.vector - point.coords));
        self.plant
            .set_object_wrench(ObjectBody::DoorLeaf(self.id), wrench)
            .expect("a door leaf");
    }

    /// A torque on the lever about its spindle, turning it (positive) or back.
    fn turn_handle(&mut self, torque: f64) {
        let s = self.state();
        let axis = s.handle_pose.rotation * self.geometry.handle_axis;
        self.plant
            .set_object_wrench(
                ObjectBody::DoorHandle(self.id),
                Force {
                    linear: Vector3::zeros(),
                    angular: axis * torque,
                },
            )
            .expect("a door lever");
    }

    /// A pure moment about the hinge axis on the leaf (positive opens).
    fn hinge_torque(&mut self, torque: f64) {
        let axis = self.geometry.door_pose.rotation * self.geometry.hinge_axis;
        self.plant
            .set_object_wrench(
                ObjectBody::DoorLeaf(self.id),
                Force {
                    linear: Vector3::zeros(),
                    angular: axis * torque,
                },
            )
            .expect("a door leaf");
    }

    fn release_leaf(&mut self) {
        self.plant
            .set_object_wrench(ObjectBody::DoorLeaf(self.id), Force::zero())
            .expect("a door leaf");
    }

    fn release_handle(&mut self) {
        self.plant
            .set_object_wrench(ObjectBody::DoorHandle(self.id), Force::zero())
            .expect("a door lever");
    }

    /// Steps `seconds` with the wrenches re-aimed every step by `aim`.
    fn run(&mut self, seconds: f64, mut aim: impl FnMut(&mut Bench)) {
        let steps = (seconds / self.plant.dt()).round() as usize;
        for _ in 0..steps {
            aim(self);
            world::step_held(&self.model, &mut self.plant, &mut self.hold);
        }
    }

    fn success_angle(&self) -> f64 {
        self.scenario
            .success
            .door_open_angle_rad
            .expect("a door success angle")
    }
}

/// The handle torque that holds the lever at `angle` against its spring.
fn spring_torque(door: &Door, angle: f64) -> f64 {
    door.handle_spring_stiffness_n_m_per_rad * angle
}

#[test]
fn latched_leaf_stays_shut_when_pushed_with_handle_untouched_or_short_of_unlatch() {
    let mut b = Bench::new("scenarios/door-feasibility.toml");
    let start = b.state();
    assert!(start.latched && start.opening_angle_rad.abs() < 1e-9);
    // 80 N at the lever: 67 N·m about the hinge, far above the friction.
    b.run(1.0, |b| b.push_leaf(80.0));
    let pushed = b.state();
    assert!(pushed.latched);
    assert!(
        pushed.opening_angle_rad.abs() < 1e-3,
        "untouched handle: leaf at {} rad",
        pushed.opening_angle_rad
    );
    // Lever held at 80 % of the unlatch angle.
    let short = 0.8 * b.door.unlatch_angle_rad;
    let torque = spring_torque(&b.door, short);
    b.run(1.0, |b| {
        b.push_leaf(80.0);
        b.turn_handle(torque);
    });
    let s = b.state();
    eprintln!(
        "latched under 80 N: leaf {:.2e} rad (handle untouched), {:.2e} rad (lever at {:.4} rad, \
         spring equilibrium {short:.4} rad)",
        pushed.opening_angle_rad, s.opening_angle_rad, s.handle_angle_rad
    );
    assert!(s.latched);
    assert!(
        (s.handle_angle_rad - short).abs() < 0.02 * short,
        "lever at {} rad, spring equilibrium {short} rad",
        s.handle_angle_rad
    );
    assert!(
        s.opening_angle_rad.abs() < 1e-3,
        "handle short of unlatch: leaf at {} rad",
        s.opening_angle_rad
    );
}

/// Turns the lever past the unlatch angle and pushes (or pulls, by the file's swing) until the
/// success angle; returns the time it took.
fn open_past_success(b: &mut Bench, newtons: f64) -> f64 {
    let turned = 0.5 * (b.door.unlatch_angle_rad + b.door.handle_range_rad);
    let torque = spring_torque(&b.door, turned);
    b.run(0.5, |b| b.turn_handle(torque));
    assert!(
        !b.state().latched,
        "the lever past unlatch retracts the bolt"
    );
    let target = b.success_angle();
    let mut t = 0.0;
    while b.state().opening_angle_rad < target {
        assert!(t < 5.0, "not open after 5 s: {:?}", b.state());
        b.run(0.01, |b| {
            b.turn_handle(torque);
            b.push_leaf(newtons);
        });
        t += 0.01;
    }
    t
}

#[test]
fn turned_handle_and_push_open_the_door_past_the_success_angle_and_the_handle_springs_back() {
    let mut b = Bench::new("scenarios/door-feasibility.toml");
    let t = open_past_success(&mut b, 40.0);
    let s = b.state();
    eprintln!(
        "feasibility door: open past {} rad {t:.2} s after the push began",
        b.success_angle()
    );
    assert!(!s.latched && s.opening_angle_rad >= b.success_angle());
    // Released: the lever returns to rest; the open leaf stays unlatched.
    b.release_leaf();
    b.release_handle();
    b.run(0.3, |_| {});
    let s = b.state();
    assert!(
        s.handle_angle_rad.abs() < 0.01,
        "released lever at {} rad after 0.3 s",
        s.handle_angle_rad
    );
    assert!(!s.latched && s.opening_angle_rad > b.success_angle());
}

#[test]
fn pull_door_opens_by_pulling_and_not_by_pushing() {
    let mut b = Bench::new("scenarios/doors/pull.toml");
    let turned = 0.5 * (b.door.unlatch_angle_rad + b.door.handle_range_rad);
    let torque = spring_torque(&b.door, turned);
    // Pushing (away from the approach side) with the bolt retracted: the door stop holds.
    b.run(0.5, |b| {
        b.turn_handle(torque);
        b.push_leaf(-40.0);
    });
    let s = b.state();
    assert!(!s.latched);
    assert!(
        s.opening_angle_rad.abs() < 1e-3,
        "a pull door pushed moved to {} rad",
        s.opening_angle_rad
    );
    b.release_leaf();
    open_past_success(&mut b, 40.0);
    let s = b.state();
    // The leaf came toward the approach side (+X of the door frame).
    let leaf_centre = b.geometry.door_pose.inverse() * (s.leaf_pose * Point3::origin());
    assert!(
        leaf_centre.x > 0.05,
        "pull door leaf centre at x = {}",
        leaf_centre.x
    );
}

#[test]
fn hinge_side_and_swing_direction_follow_every_scenario_door() {
    for file in [
        "scenarios/door-feasibility.toml",
        "scenarios/doors/pull.toml",
        "scenarios/doors/left-hinge.toml",
        "scenarios/doors/high-handle.toml",
        "scenarios/doors/heavy-stiff.toml",
    ] {
        let mut b = Bench::new(file);
        open_past_success(&mut b, 60.0);
        let s = b.state();
        let g = &b.geometry;
        let in_door = g.door_pose.inverse() * s.leaf_pose;
        let w = b.door.width_m;
        let hinge_y = match b.door.hinge_side {
            teleassist::scenario::HingeSide::Right => 0.5 * w,
            teleassist::scenario::HingeSide::Left => -0.5 * w,
        };
        // Leaf-frame points of the hinge edge and the latch edge at mid-thickness.
        let hinge_edge = in_door * Point3::new(0.0, hinge_y, 1.0);
        let latch_edge = in_door * Point3::new(0.0, -hinge_y, 1.0);
        assert!(
            (hinge_edge.y - hinge_y).abs() < 0.03 && hinge_edge.x.abs() < 0.03,
            "{file}: the hinge edge moved to {hinge_edge:?}"
        );
        let swing = match b.door.opening {
            Opening::Push => -1.0,
            Opening::Pull => 1.0,
        };
        // The latch edge swung to the file's side by the read-out angle.
        let expected = w * s.opening_angle_rad.sin();
        assert!(
            swing * latch_edge.x > 0.0 && (swing * latch_edge.x - expected).abs() < 0.05,
            "{file}: latch edge at x = {} (expected {} toward the swing side)",
            latch_edge.x,
            swing * expected
        );
        // The pose read-out agrees with the angle: the leaf is the shut leaf turned about the
        // hinge by the opening angle.
        let modelled = g.leaf_in_door(s.opening_angle_rad);
        let error = (modelled.translation.vector - in_door.translation.vector).norm();
        assert!(error < 1e-3, "{file}: leaf pose off the hinge by {error} m");
        eprintln!(
            "{file}: hinge edge ({:.4}, {:.4}), latch edge ({:.4}, {:.4}) at {:.3} rad",
            hinge_edge.x, hinge_edge.y, latch_edge.x, latch_edge.y, s.opening_angle_rad
        );
    }
}

#[test]
fn an_opened_door_stays_unlatched_until_shut_with_the_lever_at_rest() {
    let mut b = Bench::new("scenarios/door-feasibility.toml");
    let turned = 0.5 * (b.door.unlatch_angle_rad + b.door.handle_range_rad);
    let torque = spring_torque(&b.door, turned);
    // Unlatch and open a few degrees, then let go of both.
    b.run(0.4, |b| b.turn_handle(torque));
    b.run(0.3, |b| {
        b.turn_handle(torque);
        b.push_leaf(20.0);
    });
    b.release_handle();
    b.release_leaf();
    b.run(0.3, |_| {});
    let s = b.state();
    assert!(s.opening_angle_rad > 0.05 && s.handle_angle_rad.abs() < 0.01);
    assert!(!s.latched, "open with the lever released: still unlatched");
    // Swung back shut with the lever at rest: the bolt catches.
    b.run(1.5, |b| b.push_leaf(-20.0));
    let s = b.state();
    assert!(s.latched, "shut again: latched ({s:?})");
    b.release_leaf();
    b.run(0.5, |b| b.push_leaf(80.0));
    assert!(
        b.state().opening_angle_rad.abs() < 1e-3,
        "relatched door opened"
    );
    // A lever released before the leaf moved re-latches too.
    b.release_leaf();
    b.run(0.4, |b| b.turn_handle(torque));
    assert!(!b.state().latched);
    b.release_handle();
    b.release_leaf();
    b.run(0.3, |_| {});
    let s = b.state();
    assert!(s.latched, "lever released with the leaf shut: {s:?}");
}

/// Moment of inertia of the leaf and lever about the hinge line: the leaf box
/// `m (w² + t²) / 3` (the hinge on one edge of its `w × t` section) plus the lever, a point
/// mass on its spindle with the bar's inertia `m L² / 3` about the vertical.
fn hinge_inertia(b: &Bench) -> f64 {
    let d = &b.door;
    let c = &b.plant.config().door;
    let spindle = Point3::from(b.geometry.handle_in_leaf.translation.vector);
    let arm = (spindle - b.geometry.hinge_point).xy().norm();
    d.leaf_mass_kg * (d.width_m.powi(2) + d.thickness_m.powi(2)) / 3.0
        + c.handle_mass_kg * (arm * arm + d.lever_length_m.powi(2) / 3.0)
}

#[test]
fn hinge_damping_and_friction_follow_the_closed_form_swing() {
    let mut b = Bench::new("scenarios/doors/heavy-stiff.toml");
    let turned = 0.5 * (b.door.unlatch_angle_rad + b.door.handle_range_rad);
    let torque = spring_torque(&b.door, turned);
    let friction = b.door.hinge_friction_n_m;
    let damping = b.door.hinge_damping_n_m_s_per_rad;
    // Unlatch and swing the leaf just open, then let it come to rest.
    b.run(0.4, |b| b.turn_handle(torque));
    b.run(0.2, |b| {
        b.turn_handle(torque);
        b.hinge_torque(friction + 10.0);
    });
    b.release_handle();
    b.release_leaf();
    b.run(1.5, |_| {});
    let rest = b.state();
    assert!(!rest.latched && rest.opening_rate_rad_per_s.abs() < 1e-3);
    // Below the friction torque the leaf sticks.
    b.run(1.0, |b| b.hinge_torque(0.8 * friction));
    let stuck = b.state();
    assert!(
        (stuck.opening_angle_rad - rest.opening_angle_rad).abs() < 1e-4,
        "a torque below the friction moved the leaf by {} rad",
        stuck.opening_angle_rad - rest.opening_angle_rad
    );
    // Above it: I ω' = τ − F − D ω, ω(t) = (τ − F)/D · (1 − e^(−t D / I)).
    let tau = 10.0;
    let inertia = hinge_inertia(&b);
    let terminal = (tau - friction) / damping;
    let mut worst = 0.0_f64;
    for k in 1..=4 {
        b.run(0.5, |b| b.hinge_torque(tau));
        let t = 0.5 * k as f64;
        let expected = terminal * (1.0 - (-t * damping / inertia).exp());
        let rate = b.state().opening_rate_rad_per_s;
        let error = (rate - expected).abs() / expected;
        eprintln!("t = {t} s: ω = {rate:.5} rad/s, closed form {expected:.5} rad/s");
        worst = worst.max(error);
    }
    assert!(
        worst < 0.01,
        "swing rate off the closed form by {:.2} %",
        100.0 * worst
    );
}

#[test]
fn door_runs_are_bit_identical() {
    let run = || {
        let mut b = Bench::new("scenarios/door-feasibility.toml");
        open_past_success(&mut b, 40.0);
        let s = b.state();
        (
            s.opening_angle_rad.to_bits(),
            s.handle_angle_rad.to_bits(),
            s.leaf_pose.translation.vector.map(f64::to_bits),
            b.plant.configuration().map(f64::to_bits),
        )
    };
    assert_eq!(run(), run());
}

#[test]
fn marker_and_boxes_are_the_files_at_shut_and_move_with_the_leaf() {
    let mut b = Bench::new("scenarios/door-feasibility.toml");
    let s = b.state();
    let spec = teleassist::scenario::pose_of(&b.door.marker.pose).expect("a valid marker pose");
    let expected = b.geometry.door_pose * spec;
    assert!((s.marker_pose.translation.vector - expected.translation.vector).norm() < 1e-9);
    assert!(s.marker_pose.rotation.angle_to(&expected.rotation) < 1e-9);
    let mut boxes = Vec::new();
    b.plant.world_boxes_into(&mut boxes);
    // Leaf, two jambs and the head.
    assert_eq!(boxes.len(), 4);
    let leaf = boxes[0];
    assert_eq!(leaf.kind, teleassist::sim::WorldBoxKind::DoorLeaf(b.id));
    let centre = b.geometry.door_pose * Point3::new(0.0, 0.0, 0.5 * b.door.height_m);
    assert!((leaf.pose.translation.vector - centre.coords).norm() < 1e-9);
    assert!(
        (leaf.half_extents
            - 0.5 * Vector3::new(b.door.thickness_m, b.door.width_m, b.door.height_m))
        .norm()
            < 1e-12
    );
    open_past_success(&mut b, 40.0);
    let s = b.state();
    let expected = s.leaf_pose * spec;
    assert!((s.marker_pose.translation.vector - expected.translation.vector).norm() < 1e-9);
    b.plant.world_boxes_into(&mut boxes);
    let moved = boxes[0].pose.translation.vector - leaf.pose.translation.vector;
    assert!(moved.norm() > 0.05, "the leaf box stayed put");
    assert_eq!(boxes[1].pose, frame_box_pose(&b, 1));
}

/// The frame boxes do not move.
fn frame_box_pose(b: &Bench, k: usize) -> nalgebra::Isometry3<f64> {
    b.geometry.door_pose * b.geometry.frame_boxes[k - 1].0
}

/// Breaks one field of a door.
type Spoil = fn(&mut Door);

#[test]
fn doors_the_physics_cannot_use_are_refused_with_their_field() {
    let base = world::door_of(&world::scenario("scenarios/door-feasibility.toml"));
    let (model, text) = support::nadia_urdf();
    let q = standing_configuration(&model, [0.9, 0.0], 0.0);
    let mut plant = RapierPlant::new(model, &text, PlantConfig::default(), &q).expect("builds");
    let cases: [(&str, Spoil); 4] = [
        ("door.width_m", |d| d.width_m = -0.9),
        ("door.unlatch_angle_rad", |d| {
            d.unlatch_angle_rad = d.handle_range_rad
        }),
        ("door.leaf_mass_kg", |d| d.leaf_mass_kg = f64::NAN),
        ("door.pose", |d| {
            d.pose.orientation_xyzw = [0.0, 0.0, 0.0, 0.0]
        }),
    ];
    for (field, spoil) in cases {
        let mut door = base.clone();
        spoil(&mut door);
        match plant.add_door(&door) {
            Err(teleassist::sim::PlantError::InvalidConfig { field: f, .. }) => {
                assert_eq!(f, field)
            }
            other => panic!("{field}: expected InvalidConfig, got {other:?}"),
        }
    }
    assert_eq!(plant.door_count(), 0, "nothing half-built");
}

/// The robot thrown at 1 m/s forward and 4.4 m/s up (joints at rest, base 3 m up: the apex of
/// its flight, 1 m higher, comes at 0.45 s, when the torso meets the leaf) into the
/// feasibility door placed 2.9 m up in front of it, so the leaf covers the robot from its feet
/// to its head during the contact (and the door head is above it); returns the door state and the robot's centre-of-mass
/// forward velocity after 0.7 s.
fn fly_into_door(unlatch: bool) -> (DoorState, f64) {
    let mut door = world::door_of(&world::scenario("scenarios/door-feasibility.toml"));
    door.pose.position_m = [0.6, 0.0, 2.9];
    let (model, text) = support::nadia_urdf();
    let mut q = model.neutral_configuration();
    q[2] = 3.0;
    let mut plant = RapierPlant::new(model.clone(), &text, PlantConfig::default(), &q)
        .expect("the plant builds");
    let id = plant.add_door(&door).expect("the door builds");
    let axis_in_handle = plant.door_geometry(id).expect("door").handle_axis;
    let mut v = nalgebra::DVector::zeros(model.nv());
    v[0] = 1.0;
    v[2] = 4.4;
    plant.reset(&q, &v).expect("a valid state");
    let torque = spring_torque(
        &door,
        0.5 * (door.unlatch_angle_rad + door.handle_range_rad),
    );
    for _ in 0..700 {
        if unlatch {
            let s = plant.door_state(id).expect("door");
            let axis = s.handle_pose.rotation * axis_in_handle;
            plant
                .set_object_wrench(
                    ObjectBody::DoorHandle(id),
                    Force {
                        linear: Vector3::zeros(),
                        angular: axis * torque,
                    },
                )
                .expect("a lever");
        }
        plant.step();
    }
    let mut data = teleassist::robot::Data::new(&model);
    teleassist::robot::center_of_mass_with_velocity(
        &model,
        &mut data,
        plant.configuration(),
        plant.velocity(),
    );
    (plant.door_state(id).expect("door"), data.vcom.x)
}

#[test]
fn the_robot_body_pushes_an_unlatched_leaf_open_and_is_stopped_by_a_latched_one() {
    let (latched, latched_forward) = fly_into_door(false);
    let (open, open_forward) = fly_into_door(true);
    eprintln!(
        "latched: leaf {:.4} rad, CoM forward {latched_forward:.3} m/s; \
         unlatched: leaf {:.3} rad, CoM forward {open_forward:.3} m/s",
        latched.opening_angle_rad, open.opening_angle_rad
    );
    assert!(latched.latched && latched.opening_angle_rad.abs() < 1e-3);
    assert!(
        latched_forward < 0.2,
        "the latched leaf did not stop the robot ({latched_forward} m/s)"
    );
    // Unlatched, the leaf (about 40 kg at the impact point against 86 kg) swings away and
    // the robot keeps going.
    assert!(!open.latched && open.opening_angle_rad > 0.1);
    assert!(
        open_forward > 0.3,
        "the robot stopped at an unlatched leaf ({open_forward} m/s)"
    );
}
