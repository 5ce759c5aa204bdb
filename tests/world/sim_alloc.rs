//! Per-tick code allocates nothing (developers' rules): the holding controller's torques and
//! the plant's state read-outs. (Rapier's own step allocates inside the library: its
//! multibody LU factorization is rebuilt every substep.)
//!
//! The binary's counting allocator (tests/support/counting_alloc.rs) counts this thread's
//! allocations only, so the tests running beside this one do not disturb the count.

use teleassist::control::{JointHold, JointHoldGains};
use teleassist::robot::nominal_configuration;
use teleassist::sim::{Plant, PlantConfig, RapierPlant, Side};

use crate::support::counting_alloc::allocations_so_far;
use crate::support::nadia_urdf;

#[test]
fn hold_controller_and_plant_read_outs_allocate_nothing() {
    let (model, text) = nadia_urdf();
    let config = PlantConfig::default();
    let q = nominal_configuration(&model);
    let gains = JointHoldGains::from_effort_limits(&model, &q, config.armature, 0.1, 1.0)
        .expect("valid gain rule");
    let mut controller =
        JointHold::new(&model, q.clone(), gains, ["LEFT_SOLE", "RIGHT_SOLE"]).expect("soles");
    let mut plant = RapierPlant::new(model.clone(), &text, config, &q).expect("builds");
    for _ in 0..10 {
        let tau = controller.torques(&model, plant.configuration(), plant.velocity());
        plant.set_joint_torques(tau).expect("finite torques");
        plant.step();
    }
    let before = allocations_so_far();
    let mut checksum = 0.0;
    for _ in 0..10 {
        let tau = controller.torques(&model, plant.configuration(), plant.velocity());
        checksum += tau[0];
        plant.set_joint_torques(tau).expect("finite torques");
        checksum += plant.body_pose(5).translation.vector.z;
        checksum += plant.foot_contact(Side::Left).normal_force;
    }
    let allocations = allocations_so_far() - before;
    assert!(checksum.is_finite());
    let before_steps = allocations_so_far();
    for _ in 0..10 {
        plant.step();
    }
    // Reported, not asserted: these are rapier's internal allocations.
    eprintln!(
        "rapier step: {} allocations per step",
        (allocations_so_far() - before_steps) / 10
    );
    assert_eq!(
        allocations, 0,
        "the per-tick calls allocated {allocations} times"
    );
}
