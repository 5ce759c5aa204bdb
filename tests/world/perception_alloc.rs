//! Per camera tick the fiducial estimator allocates nothing (developers' rules): visibility
//! with ray casts against moving occluders, noise sampling, filtering, estimate read-out.
//!
//! The binary's counting allocator (tests/support/counting_alloc.rs) counts this thread's
//! allocations only, so the tests running beside this one do not disturb the count.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use teleassist::perception::{
    FiducialEstimator, HiddenReason, Occluders, Visibility, door_leaf_box,
};
use teleassist::pose::Pose;
use teleassist::scenario::{WorldObject, load_scenario, pose_of};

use crate::support::counting_alloc::allocations_so_far;
use crate::support::root;

#[test]
fn camera_ticks_allocate_nothing() {
    let path = root().join("scenarios/door-feasibility.toml");
    let scenario = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    let WorldObject::Door(door) = &scenario.objects[0] else {
        panic!("objects[0] is a door")
    };
    let t_world_door = pose_of(&door.pose).expect("validated");
    let mut estimator = FiducialEstimator::for_door(&scenario, 0).expect("door");
    let mut occluders = Occluders::new();
    let (leaf_half, t_door_leaf) = door_leaf_box(door);
    let leaf = occluders.insert_box(&leaf_half, &(t_world_door * t_door_leaf));
    let arm = occluders.insert_box(&Vector3::new(0.05, 0.05, 0.3), &Pose::identity());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut checksum = 0.0;
    let mut visible = 0;
    let mut occluded = 0;
    let before = allocations_so_far();
    for tick in 0..20_000_u64 {
        let t = tick as f64 * 1e-3;
        // The robot 1–1.6 m from the door, head swaying, an arm sweeping through the view.
        let eye = Vector3::new(0.6 + 0.3 * (0.5 * t).sin(), 0.4 * (0.3 * t).sin(), 1.6);
        let camera = Pose::from_parts(
            Translation3::from(eye),
            UnitQuaternion::from_euler_angles(0.0, 0.25, 0.6 * (0.4 * t).sin()),
        );
        occluders.set_pose(leaf, &(t_world_door * t_door_leaf));
        occluders.set_pose(
            arm,
            &Pose::from_parts(
                Translation3::from(eye + Vector3::new(0.4, 0.3 * (2.0 * t).sin(), -0.3)),
                UnitQuaternion::identity(),
            ),
        );
        if let Some(v) = estimator.observe(tick, &camera, &t_world_door, &occluders, &mut rng) {
            visible += usize::from(v.is_visible());
            occluded += usize::from(matches!(
                v,
                Visibility::NotVisible(HiddenReason::Occluded { .. })
            ));
        }
        if let Some(e) = estimator.estimate() {
            checksum += e.t_world_object.translation.x;
        }
    }
    let allocations = allocations_so_far() - before;
    assert!(checksum.is_finite());
    // The sweep must exercise both outcomes, or this test proves little.
    // (458 visible, 119 occluded by the arm, 48 out of view when written.)
    assert!(
        visible > 50 && occluded > 50,
        "{visible} visible, {occluded} occluded of 625 frames"
    );
    assert_eq!(allocations, 0, "{allocations} allocations in 20 000 ticks");
}
