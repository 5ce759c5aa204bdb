//! Punch targets: a hand entering a target at or above the threshold speed registers
//! a hit with the hand's speed along the face normal; below the threshold it is a touch, not a
//! hit; the pad is a sensor (the fist passes without being slowed); a touch is registered once
//! per entry; a reset forgets them.
//!
//! The robot flies at a known velocity (free fall with a horizontal velocity, joints at rest,
//! so every point of it moves with the base velocity plus g·t, which has no component along
//! the target's X face normal): the exact impact speed is known.

use nalgebra::{DVector, Point3, Vector3};
use teleassist::robot::FrameKind;
use teleassist::scenario::{PunchTarget, WorldObject};
use teleassist::sim::{Plant, PlantConfig, RapierPlant, TargetId};

use crate::support::{self, world};

/// Gap between the hand's front face and the target, m.
const GAP: f64 = 0.011;
/// Target cube edge, m.
const EDGE: f64 = 0.1;
/// Half extents of the LEFT_HAND collision box (robots/nadia/nadia.urdf) and its centre in
/// the link frame.
const HAND_HALF: [f64; 3] = [0.045, 0.02, 0.092];
const HAND_CENTRE_Z: f64 = -0.092;

struct Flight {
    plant: RapierPlant,
    target: TargetId,
    hand_body: usize,
    threshold: f64,
    q: DVector<f64>,
}

/// The robot in the air, a target cube 1 cm in front (+X) of its left hand.
fn flight() -> Flight {
    let (model, text) = support::nadia_urdf();
    let mut q = model.neutral_configuration();
    q[2] = 3.0;
    let mut plant =
        RapierPlant::new(model.clone(), &text, PlantConfig::default(), &q).expect("builds");
    let hand_frame = model
        .frame_index_of_kind("LEFT_HAND", FrameKind::Link)
        .expect("nadia has a LEFT_HAND link");
    let hand_body = model.frames()[hand_frame].body;
    let hand = plant.frame_pose(hand_frame);
    let centre = hand * Point3::new(0.0, 0.0, HAND_CENTRE_Z);
    // The hand frame is world-aligned at the neutral pose (arms hanging).
    assert!(hand.rotation.angle() < 1e-9);
    let scenario = world::scenario("scenarios/punch-rms.toml");
    let mut pad: PunchTarget = scenario
        .objects
        .iter()
        .find_map(|o| match o {
            WorldObject::PunchTarget(t) => Some(t.clone()),
            WorldObject::Door(_) => None,
        })
        .expect("the punch scenario has a target");
    pad.size_m = [EDGE; 3];
    pad.pose.position_m = [
        centre.x + HAND_HALF[0] + GAP + 0.5 * EDGE,
        centre.y,
        centre.z,
    ];
    pad.pose.orientation_xyzw = [0.0, 0.0, 0.0, 1.0];
    let threshold = pad.hit_speed_threshold_m_per_s;
    let target = plant.add_punch_target(&pad).expect("the target builds");
    Flight {
        plant,
        target,
        hand_body,
        threshold,
        q,
    }
}

/// Flies at base velocity `velocity` for `seconds`.
fn fly(f: &mut Flight, velocity: Vector3<f64>, seconds: f64) {
    let mut v = DVector::zeros(f.plant.model().nv());
    v.fixed_rows_mut::<3>(0).copy_from(&velocity);
    f.plant.reset(&f.q, &v).expect("a valid state");
    let steps = (seconds / f.plant.dt()).round() as usize;
    for _ in 0..steps {
        f.plant.step();
    }
}

#[test]
fn a_fast_hand_registers_a_hit_with_its_normal_speed() {
    for velocity in [Vector3::new(3.0, 0.0, 0.0), Vector3::new(2.5, 1.0, 0.0)] {
        let mut f = flight();
        // Long enough to cross the gap and be inside for a while.
        fly(&mut f, velocity, GAP / velocity.x + 0.01);
        let touches = f.plant.target_touches();
        // (Flying sideways, a thigh may enter later through the side face.)
        let by_hand = touches.iter().filter(|t| t.body == f.hand_body).count();
        assert_eq!(by_hand, 1, "one entry, one touch: {touches:?}");
        let touch = touches[0];
        assert_eq!(touch.target, f.target);
        assert_eq!(touch.body, f.hand_body, "the left hand entered first");
        assert!(
            (touch.impact_speed_m_per_s - velocity.x).abs() < 1e-6,
            "impact speed {} m/s, the hand's normal speed is {} m/s",
            touch.impact_speed_m_per_s,
            velocity.x
        );
        assert!((touch.normal - Vector3::x()).norm() < 1e-9);
        assert!(touch.is_hit && velocity.x >= f.threshold);
        // The first step after which the hand is past the gap.
        let expected_tick = (GAP / velocity.x / f.plant.dt()).ceil() as u64;
        assert_eq!(touch.tick, expected_tick, "the touch tick");
        // A sensor: the hand went on at its speed.
        let hand = f.plant.body_pose(f.hand_body).translation.vector.x;
        let flown = velocity.x * f.plant.time();
        let start = f.q[0];
        assert!(
            ((hand - start) - (flown + hand_offset(&f))).abs() < 1e-6,
            "the pad slowed the hand"
        );
    }
}

/// The hand frame's X offset from the base at the neutral pose.
fn hand_offset(f: &Flight) -> f64 {
    let mut plant_q = f.q.clone();
    plant_q[0] = 0.0;
    let model = f.plant.model();
    let mut data = teleassist::robot::Data::new(model);
    teleassist::robot::forward_kinematics(model, &mut data, &plant_q);
    data.o_m_i[f.hand_body].to_isometry().translation.vector.x
}

#[test]
fn a_slow_hand_touches_without_a_hit_and_a_reset_forgets() {
    let mut f = flight();
    let slow = 0.75 * f.threshold;
    fly(&mut f, Vector3::new(slow, 0.0, 0.0), GAP / slow + 0.01);
    let touches = f.plant.target_touches();
    assert_eq!(touches.len(), 1);
    assert!(!touches[0].is_hit, "{} m/s counted as a hit", slow);
    assert!((touches[0].impact_speed_m_per_s - slow).abs() < 1e-6);
    let q = f.q.clone();
    let v = DVector::zeros(f.plant.model().nv());
    f.plant.reset(&q, &v).expect("a valid state");
    assert!(f.plant.target_touches().is_empty());
}
