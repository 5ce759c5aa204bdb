//! Cost of one rapier plant step while the robot stands under the holding controller
//! (DESIGN §6.3; issue 4 "Benchmarks"). The real-time factor at the 1 ms step is
//! `1 ms / median step time` on one core.
//!
//! `plant/step_with_hold_torques` is what a closed-loop tick costs (controller + step);
//! `plant/hold_torques` is the controller alone, so the step itself is the difference.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use teleassist::robot::Model;
use teleassist::sim::{JointHold, JointHoldGains, Plant, RapierConfig, RapierPlant};

fn standing_robot() -> (Model, JointHold, RapierPlant) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/nadia/nadia.urdf");
    let text = std::fs::read_to_string(&path).expect("robots/nadia/nadia.urdf is readable");
    let model = Model::from_urdf_str(&text).expect("nadia.urdf is a valid model");
    let config = RapierConfig::default();
    let mut q = model.neutral_configuration();
    q[2] = 1.001; // nominal pelvis height, robots/nadia/README.md
    let gains = JointHoldGains::from_effort_limits(&model, &q, config.armature, 0.1, 1.0)
        .expect("valid gain rule");
    let controller = JointHold::new(&model, q.clone(), gains, ["LEFT_SOLE", "RIGHT_SOLE"])
        .expect("the model has both soles");
    let plant = RapierPlant::new(model.clone(), &text, config, &q).expect("the plant builds");
    (model, controller, plant)
}

fn bench_plant(c: &mut Criterion) {
    let (model, mut controller, mut plant) = standing_robot();
    // Settle into contact first, so the benchmark measures steady standing.
    for _ in 0..500 {
        let tau = controller.torques(&model, plant.configuration(), plant.velocity());
        plant.set_joint_torques(tau).expect("finite torques");
        plant.step();
    }
    let mut group = c.benchmark_group("plant");
    group.sample_size(30);
    group.bench_function("step_with_hold_torques", |b| {
        b.iter(|| {
            let tau = controller.torques(&model, plant.configuration(), plant.velocity());
            plant.set_joint_torques(tau).expect("finite torques");
            plant.step();
            black_box(plant.configuration()[2])
        })
    });
    group.bench_function("hold_torques", |b| {
        b.iter(|| black_box(controller.torques(&model, plant.configuration(), plant.velocity())[0]))
    });
    group.finish();
}

criterion_group!(benches, bench_plant);
criterion_main!(benches);
