//! Shared set-up of the door, grasp and punch plant tests: nadia standing at a start pose
//! under the joint hold, and the scenario files' doors.
#![allow(dead_code)]

use std::path::PathBuf;

use nalgebra::{DVector, UnitQuaternion};
use teleassist::control::{JointHold, JointHoldGains};
use teleassist::robot::Model;
use teleassist::scenario::{Door, Scenario, WorldObject, load_scenario};
use teleassist::sim::{Plant, PlantConfig, RapierPlant};

/// Pelvis height of the nominal standing pose, soles at z = 0 (robots/nadia/README.md).
pub const NOMINAL_PELVIS_HEIGHT: f64 = 1.001;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn scenario(relative: &str) -> Scenario {
    let path = repo().join(relative);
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

pub fn urdf() -> (Model, String) {
    let text = std::fs::read_to_string(repo().join("robots/nadia/nadia.urdf"))
        .expect("robots/nadia/nadia.urdf is readable");
    let model = Model::from_urdf_str(&text).expect("nadia.urdf is a valid model");
    (model, text)
}

/// The nominal standing configuration at ground position `xy`, heading `yaw`.
pub fn standing_configuration(model: &Model, xy: [f64; 2], yaw: f64) -> DVector<f64> {
    let mut q = model.neutral_configuration();
    q[0] = xy[0];
    q[1] = xy[1];
    q[2] = NOMINAL_PELVIS_HEIGHT;
    let r = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw);
    q[3] = r.i;
    q[4] = r.j;
    q[5] = r.k;
    q[6] = r.w;
    q
}

/// A plant with nadia standing at `q` and the hold that keeps it there.
pub fn standing_plant(q: &DVector<f64>, config: PlantConfig) -> (Model, RapierPlant, JointHold) {
    let (model, text) = urdf();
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
