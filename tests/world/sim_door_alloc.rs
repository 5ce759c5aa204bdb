//! The world-object read-outs and commands allocate nothing per tick (developers' rules):
//! door state, grasp state, target touches, world boxes (into a buffer with capacity),
//! object wrenches, palm pose and nearest lever. The step's allocations with a door and a
//! target are reported beside the bare plant's (both are rapier's internal ones: the plant's
//! own per-step door and target code only reads poses and, on a latch change, edits a joint).
//!
//! The binary's counting allocator (tests/support/counting_alloc.rs) counts this thread's
//! allocations only, so the tests running beside this one do not disturb the count.

use teleassist::robot::{Force, standing_configuration};
use teleassist::scenario::WorldObject;
use teleassist::sim::{
    DoorId, GripperCommand, ObjectBody, Plant, PlantConfig, RapierPlant, Side, WorldBox,
    WorldObjectId,
};

use crate::support::counting_alloc::allocations_so_far;
use crate::support::{self, world};

fn step_allocations(plant: &mut RapierPlant) -> usize {
    let before = allocations_so_far();
    for _ in 0..10 {
        plant.step();
    }
    (allocations_so_far() - before) / 10
}

#[test]
fn world_object_read_outs_allocate_nothing() {
    let (model, _) = support::nadia_urdf();
    let q = standing_configuration(&model, [0.9, 0.0], 0.0);
    let (_, mut bare, _) = world::standing_plant(&q, PlantConfig::default());
    let (_, mut plant, _) = world::standing_plant(&q, PlantConfig::default());
    let mut objects = world::scenario("scenarios/door-feasibility.toml").objects;
    objects.extend(
        world::scenario("scenarios/punch-rms.toml")
            .objects
            .into_iter()
            .filter(|o| matches!(o, WorldObject::PunchTarget(_))),
    );
    let ids = plant
        .add_scenario_objects(&objects)
        .expect("the objects build");
    let door: DoorId = match ids[0] {
        WorldObjectId::Door(door) => door,
        other => panic!("the first object is the door, got {other:?}"),
    };
    assert!(matches!(ids[1], WorldObjectId::PunchTarget(_)));
    for _ in 0..10 {
        plant.step();
        bare.step();
    }
    let mut boxes: Vec<WorldBox> = Vec::with_capacity(16);
    plant.world_boxes_into(&mut boxes);
    let before = allocations_so_far();
    let mut checksum = 0.0;
    for _ in 0..10 {
        let s = plant.door_state(door).expect("a door");
        checksum += s.opening_angle_rad + s.handle_angle_rad + s.marker_pose.translation.x;
        checksum += plant.door_count() as f64;
        checksum += plant
            .held_door(Side::Left)
            .map_or(0.0, |d| d.index() as f64);
        checksum += plant.target_touches().len() as f64;
        plant.world_boxes_into(&mut boxes);
        checksum += boxes[0].half_extents.x;
        checksum += plant.palm_pose(Side::Right).translation.z;
        checksum += plant
            .nearest_lever(Side::Right)
            .map_or(0.0, |(_, o)| o.distance_m);
        plant
            .set_object_wrench(ObjectBody::DoorLeaf(door), Force::zero())
            .expect("a door");
        checksum += plant
            .last_grasp_attempt(Side::Right)
            .map_or(0.0, |a| a.tick as f64);
    }
    let read_outs = allocations_so_far() - before;
    assert!(checksum.is_finite());
    // A miss (the hand is far from the lever) records its attempt without allocating.
    let before = allocations_so_far();
    plant.set_gripper(Side::Right, GripperCommand::Closed);
    plant.set_gripper(Side::Right, GripperCommand::Open);
    let missed_close = allocations_so_far() - before;
    eprintln!(
        "rapier step: {} allocations bare, {} with a door and a punch target",
        step_allocations(&mut bare),
        step_allocations(&mut plant)
    );
    assert_eq!(read_outs, 0, "the read-outs allocated {read_outs} times");
    assert_eq!(
        missed_close, 0,
        "a missed grasp allocated {missed_close} times"
    );
}
