//! Cost of one plant step while the robot stands under the holding controller (DESIGN §6.3),
//! on rapier and — in a build with the default `mujoco` feature — on MuJoCo,
//! measured in the same run. The real-time factor at the 1 ms step is
//! `1 ms / median step time` on one core.
//!
//! `plant/<backend>/step_with_hold_torques` is what a closed-loop tick costs (controller +
//! step); `plant/hold_torques` is the controller alone, so the step itself is the difference.
//! The door scenario's objects are in the scene (`with_door`): what a study trial steps.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use teleassist::control::{JointHold, JointHoldGains};
use teleassist::robot::{Model, nadia_urdf_path, nominal_configuration};
use teleassist::scenario::load_scenario;
use teleassist::sim::{Plant, PlantBackend, PlantConfig, build_plant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn standing_robot(backend: PlantBackend, with_door: bool) -> (Model, JointHold, Box<dyn Plant>) {
    let text =
        std::fs::read_to_string(nadia_urdf_path()).expect("robots/nadia/nadia.urdf is readable");
    let model = Model::from_urdf_str(&text).expect("nadia.urdf is a valid model");
    let config = PlantConfig {
        backend,
        ..PlantConfig::default()
    };
    let q = nominal_configuration(&model);
    let gains = JointHoldGains::from_effort_limits(&model, &q, config.armature, 0.1, 1.0)
        .expect("valid gain rule");
    let controller = JointHold::new(&model, q.clone(), gains, ["LEFT_SOLE", "RIGHT_SOLE"])
        .expect("the model has both soles");
    let objects = if with_door {
        load_scenario(&root().join("scenarios/door-feasibility.toml"))
            .expect("the feasibility scenario loads")
            .objects
    } else {
        Vec::new()
    };
    let (plant, _) =
        build_plant(model.clone(), &text, config, &q, &objects).expect("the plant builds");
    (model, controller, plant)
}

fn backends() -> Vec<PlantBackend> {
    let mut all = vec![PlantBackend::Rapier];
    if cfg!(feature = "mujoco") {
        all.push(PlantBackend::Mujoco);
    }
    all
}

fn bench_plant(c: &mut Criterion) {
    let mut group = c.benchmark_group("plant");
    group.sample_size(30);
    for backend in backends() {
        for with_door in [false, true] {
            let (model, mut controller, mut plant) = standing_robot(backend, with_door);
            // Settle into contact first, so the benchmark measures steady standing.
            for _ in 0..500 {
                let tau = controller.torques(&model, plant.configuration(), plant.velocity());
                plant.set_joint_torques(tau).expect("finite torques");
                plant.step();
            }
            let name = match with_door {
                false => format!("{backend}/step_with_hold_torques"),
                true => format!("{backend}/step_with_hold_torques_door_scene"),
            };
            group.bench_function(name, |b| {
                b.iter(|| {
                    let tau = controller.torques(&model, plant.configuration(), plant.velocity());
                    plant.set_joint_torques(tau).expect("finite torques");
                    plant.step();
                    black_box(plant.configuration()[2])
                })
            });
        }
    }
    let (model, mut controller, plant) = standing_robot(PlantBackend::Rapier, false);
    group.bench_function("hold_torques", |b| {
        b.iter(|| black_box(controller.torques(&model, plant.configuration(), plant.velocity())[0]))
    });
    group.finish();
}

criterion_group!(benches, bench_plant);
criterion_main!(benches);
