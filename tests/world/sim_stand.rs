//! Standing on the rapier plant: from the nominal pose (robots/nadia/README.md) the robot
//! stands under joint PD + two-sole gravity compensation ([`JointHold`]).
//! Targets: CoM horizontal drift < 5 mm, pelvis height within 1 cm, no foot slips more than
//! 2 mm or lifts; joint position, velocity and torque limits hold at every tick.
//!
//! The full 10 s runs in the default suite: the dev profile simulates about twice real time
//! (the test prints its wall time and figures with `--nocapture`).

use teleassist::sim::PlantBackend;

use crate::support::stand_checks::*;

#[test]
fn robot_stands_ten_seconds_from_nominal_pose() {
    assert_stands(&run_stand(10.0, PlantBackend::Rapier));
}

/// The per-foot contact wrenches carry the tangential load too: under a steady horizontal
/// push on the pelvis the friction forces of both feet sum to the opposite of the push.
#[test]
fn contact_friction_balances_a_steady_push_on_rapier() {
    contact_friction_balances_a_steady_push(PlantBackend::Rapier);
}
