//! Shared set-up of the door, grasp and punch plant tests: nadia standing at a pose under the
//! joint hold (`teleassist::robot::standing_configuration` places it), and the scenario files'
//! doors.

use nalgebra::DVector;
use teleassist::control::{JointHold, JointHoldGains};
use teleassist::robot::Model;
use teleassist::scenario::{Door, Scenario, WorldObject, load_scenario};
use teleassist::sim::{Plant, PlantConfig, RapierPlant};

/// A scenario file of the repository, loaded and validated.
pub fn scenario(relative: &str) -> Scenario {
    let path = super::root().join(relative);
    load_scenario(&path).unwrap_or_else(|e| panic!("{} loads: {e}", path.display()))
}

/// The first door of a scenario file.
pub fn door_of(scenario: &Scenario) -> Door {
    scenario
        .objects
        .iter()
        .find_map(|o| match o {
            WorldObject::Door(d) => Some(d.clone()),
            WorldObject::PunchTarget(_) => None,
        })
        .expect("the scenario has a door")
}

/// A plant with nadia standing at `q` and the hold that keeps it there.
pub fn standing_plant(q: &DVector<f64>, config: PlantConfig) -> (Model, RapierPlant, JointHold) {
    let (model, text) = super::nadia_urdf();
    let gains = JointHoldGains::from_effort_limits(&model, q, config.armature, 0.1, 1.0)
        .expect("valid gain rule");
    let hold = JointHold::new(&model, q.clone(), gains, ["LEFT_SOLE", "RIGHT_SOLE"])
        .expect("the model has both soles");
    let plant = RapierPlant::new(model.clone(), &text, config, q).expect("the plant builds");
    (model, plant, hold)
}

/// One step with the hold's torques.
pub fn step_held(model: &Model, plant: &mut RapierPlant, hold: &mut JointHold) {
    let tau = hold.torques(model, plant.configuration(), plant.velocity());
    plant.set_joint_torques(tau).expect("finite torques");
    plant.step();
}
