//! ProMP benchmarks: learn, condition, recognize, mean trajectory.
//!
//! Run with `cargo bench --bench promp`; `bash scripts/bench_promp.sh` also times the same
//! operations in movement_primitives (scripts/mp_bench.py) and writes results/bench.md.
//! Workloads: 20 pose demonstrations (`x, y, z, qx, qy, qz, qw`, learned in 6-D) of 200
//! samples, 20 basis functions (the default `ihmc` basis); 10 via-points + the goal with the
//! default noise; K = 5 candidate ProMPs and n_obs = 20 observations; 200-sample trajectories.
//! The learned model (20 demonstrations, 120 weights) keeps a factor of `Σ_w`, so `condition`
//! times the factored update; `condition_dense` times the dense one on the same prior.
//! The inputs are deterministic closed-form curves (no random generator), so every run times
//! the same numbers.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, Vector3};
use teleassist::pose::so3_exp;
use teleassist::promp::condition::DEFAULT_VIA_POINT_VARIANCE;
use teleassist::promp::model::linspace_phases;
use teleassist::promp::recognize::recognize_in_layout;
use teleassist::promp::{
    LearnOptions, PoseProMP, ProMP, RecognitionOptions, ValueLayout, ViaPoint,
};

const DEMOS: usize = 20;
const SAMPLES: usize = 200;
const VIA_POINTS: usize = 10;
const TASKS: usize = 5;
const OBSERVATIONS: usize = 20;
const TRAJECTORY_SAMPLES: usize = 200;

/// Demonstration `k` of task `task`: a reach whose path and wrist rotation vary smoothly with
/// `k` (a few centimetres and degrees), as recorded demonstrations do.
fn pose_demo(task: usize, k: usize) -> DMatrix<f64> {
    let (task, k) = (task as f64, k as f64);
    let spread = (0.7 * k + 0.3 * task).sin();
    DMatrix::from_fn(SAMPLES, 7, |t, c| {
        let z = t as f64 / (SAMPLES - 1) as f64;
        let bump = (std::f64::consts::PI * z).sin();
        let q = so3_exp(&Vector3::new(
            0.3 * z + 0.05 * spread * bump,
            -0.2 * z + 0.1 * task,
            0.8 * z * (1.0 + 0.05 * spread) + 0.4 * task,
        ));
        match c {
            0 => 0.4 * z + 0.03 * spread * bump + 0.1 * task,
            1 => -0.2 + 0.3 * z * z + 0.02 * (1.3 * k).cos() * bump,
            2 => 0.9 + 0.25 * bump * (1.0 + 0.1 * spread) - 0.1 * task * z,
            3 => q.i,
            4 => q.j,
            5 => q.k,
            _ => q.w,
        }
    })
}

fn demos(task: usize) -> Vec<DMatrix<f64>> {
    (0..DEMOS).map(|k| pose_demo(task, k)).collect()
}

fn learn(task: usize) -> PoseProMP {
    PoseProMP::learn(ValueLayout::Pose, &demos(task), &LearnOptions::default())
        .expect("benchmark demonstrations are valid")
        .model
}

fn bench_promp(c: &mut Criterion) {
    let mut group = c.benchmark_group("promp");
    group
        .sample_size(25)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));

    // learn: sign continuity, reference orientation, log map, resampling, 20 ridge fits, μ_w, Σ_w
    let demonstrations = demos(0);
    let options = LearnOptions::default();
    group.bench_function("learn", |b| {
        b.iter(|| {
            PoseProMP::learn(ValueLayout::Pose, black_box(&demonstrations), &options)
                .expect("valid demonstrations")
        })
    });

    // condition: 10 via-points taken from a held-out demonstration, plus its final pose
    let model = learn(0);
    let held_out = pose_demo(0, DEMOS + 3);
    let via_points: Vec<ViaPoint> = (0..=VIA_POINTS)
        .map(|j| {
            let (phase, row) = if j == VIA_POINTS {
                (1.0, SAMPLES - 1) // the goal
            } else {
                let row = (j + 1) * (SAMPLES - 1) / (VIA_POINTS + 2);
                (row as f64 / (SAMPLES - 1) as f64, row)
            };
            let values: Vec<f64> = held_out.row(row).iter().copied().collect();
            model
                .via_point(phase, &values, DEFAULT_VIA_POINT_VARIANCE)
                .expect("valid via-point")
        })
        .collect();
    group.bench_function("condition", |b| {
        b.iter(|| {
            model
                .condition_on_via_points(black_box(&via_points))
                .expect("conditioning succeeds")
        })
    });

    // the same update on the same prior without its covariance factor: the dense path, which
    // models learned from many demonstrations (D > n·m/2) take
    let promp = model.promp();
    let dense = ProMP::from_weight_distribution(
        promp.basis().clone(),
        promp.dims(),
        promp.mean_weights().clone(),
        promp.weight_covariance().clone(),
        promp.mean_length(),
        promp.sample_period(),
    )
    .expect("a learned prior is valid");
    assert!(
        promp.weight_covariance_factor().is_some() && dense.weight_covariance_factor().is_none()
    );
    group.bench_function("condition_dense", |b| {
        b.iter(|| {
            dense
                .condition_on_via_points(black_box(&via_points))
                .expect("conditioning succeeds")
        })
    });

    // the posterior mean alone (no Σ̂), for loops that only replay the mean
    group.bench_function("condition_mean_only", |b| {
        b.iter(|| {
            model
                .promp()
                .conditioned_mean_weights(black_box(&via_points))
                .expect("conditioning succeeds")
        })
    });

    // recognize: K = 5 pose ProMPs, the first 20 samples of a held-out demonstration of task 2,
    // given as poses; each candidate maps them through its own log map
    let candidates: Vec<PoseProMP> = (0..TASKS).map(learn).collect();
    let models: Vec<&PoseProMP> = candidates.iter().collect();
    let observed = pose_demo(2, DEMOS + 1).rows(0, OBSERVATIONS).into_owned();
    let options = RecognitionOptions::default();
    let period = candidates[0].promp().sample_period();
    // the timed work must be meaningful: the generating task is the one recognized
    let check = recognize_in_layout(&models, &observed, period, &options).expect("recognition");
    assert_eq!(check.nearest_mean, 2, "benchmark tasks are not told apart");
    group.bench_function("recognize", |b| {
        b.iter(|| {
            recognize_in_layout(&models, black_box(&observed), period, &options)
                .expect("recognition succeeds")
        })
    });

    // mean trajectory: 200 samples, in the pose layout (exp map back to quaternions) and in
    // the 6-D learned space
    let phases = linspace_phases(TRAJECTORY_SAMPLES);
    group.bench_function("mean_trajectory", |b| {
        b.iter(|| model.mean_values(black_box(&phases)))
    });
    group.bench_function("mean_trajectory_learned", |b| {
        b.iter(|| model.promp().mean_trajectory(black_box(&phases)))
    });
    group.finish();
}

criterion_group!(benches, bench_promp);
criterion_main!(benches);
