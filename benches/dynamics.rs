//! Dynamics benchmarks on robots/nadia/nadia.urdf (operations and semantics: the bench contract
//! in `scripts/bench_dynamics.sh`, which times the same calls in Pinocchio in the same run).
//!
//! Ids: `fk` (body placements + every frame placement), `frame_jacobians` (joint Jacobians,
//! then the LOCAL_WORLD_ALIGNED Jacobians of LEFT_PALM, RIGHT_PALM, LEFT_SOLE, RIGHT_SOLE,
//! CHEST, HEAD_CAMERA), `crba` (full symmetric M), `rnea`, `centroidal` (A_G, h_G and Ȧ_G v).
//! One fixed state, seeded, joints inside their limits.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DVector, Matrix6xX, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use teleassist::pose::so3_exp;
use teleassist::robot::{
    Data, Model, ReferenceFrame, ccrba_with_drift, compute_joint_jacobians, crba, frame_jacobian,
    frames_forward_kinematics, nadia_urdf_path, randomize_joint_positions, rnea,
};

const FRAMES: [&str; 6] = [
    "LEFT_PALM",
    "RIGHT_PALM",
    "LEFT_SOLE",
    "RIGHT_SOLE",
    "CHEST",
    "HEAD_CAMERA",
];

fn state(model: &Model) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut q = model.neutral_configuration();
    q[2] = 1.0;
    let rotation: UnitQuaternion<f64> = so3_exp(&Vector3::new(
        rng.random_range(-0.5..0.5),
        rng.random_range(-0.5..0.5),
        rng.random_range(-3.0..3.0),
    ));
    q[3] = rotation.i;
    q[4] = rotation.j;
    q[5] = rotation.k;
    q[6] = rotation.w;
    randomize_joint_positions(model, &mut rng, &mut q);
    let v = DVector::from_fn(model.nv(), |_, _| rng.random_range(-1.0..1.0));
    let a = DVector::from_fn(model.nv(), |_, _| rng.random_range(-1.0..1.0));
    (q, v, a)
}

fn dynamics(c: &mut Criterion) {
    let model = match Model::from_urdf_file(nadia_urdf_path()) {
        Ok(model) => model,
        Err(e) => {
            eprintln!("skipping dynamics benchmarks: {e}");
            return;
        }
    };
    let frames: Vec<usize> = FRAMES
        .iter()
        .map(|name| {
            model
                .frame_index(name)
                .unwrap_or_else(|| panic!("nadia.urdf has no frame {name}"))
        })
        .collect();
    let (q, v, a) = state(&model);
    let mut data = Data::new(&model);
    let mut jacobians: Vec<Matrix6xX<f64>> = frames
        .iter()
        .map(|_| Matrix6xX::zeros(model.nv()))
        .collect();

    let mut group = c.benchmark_group("nadia");
    group.sample_size(30);
    group.measurement_time(Duration::from_secs(2));
    group.warm_up_time(Duration::from_millis(500));
    group.bench_function("fk", |b| {
        b.iter(|| frames_forward_kinematics(&model, &mut data, black_box(&q)))
    });
    group.bench_function("frame_jacobians", |b| {
        b.iter(|| {
            compute_joint_jacobians(&model, &mut data, black_box(&q));
            for (&frame, jacobian) in frames.iter().zip(jacobians.iter_mut()) {
                frame_jacobian(
                    &model,
                    &mut data,
                    frame,
                    ReferenceFrame::LocalWorldAligned,
                    jacobian,
                );
            }
        })
    });
    group.bench_function("crba", |b| {
        b.iter(|| crba(&model, &mut data, black_box(&q)))
    });
    group.bench_function("rnea", |b| {
        b.iter(|| {
            rnea(
                &model,
                &mut data,
                black_box(&q),
                black_box(&v),
                black_box(&a),
            )
        })
    });
    group.bench_function("centroidal", |b| {
        b.iter(|| ccrba_with_drift(&model, &mut data, black_box(&q), black_box(&v)))
    });
    group.finish();
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
