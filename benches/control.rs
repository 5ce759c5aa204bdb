//! Cost of one IK tick (assembly + Clarabel solve + integration + foot projection) on
//! nadia.urdf (DESIGN §6.2; issue 4 "Benchmarks"). The states are taken mid-motion (0.3 s
//! into a reach), so the solve is representative of a reach rather than of standing still.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use teleassist::control::ik::{LEFT_PALM, RIGHT_PALM};
use teleassist::control::{
    ClarabelQp, FrameTarget, IkSettings, IkSolver, IkTargets, QpSolution, QpSolver,
};
use teleassist::robot::{Data, Model, frames_forward_kinematics};

fn nadia() -> (Model, DVector<f64>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/nadia/nadia.urdf");
    let model = Model::from_urdf_file(&path).expect("nadia.urdf loads");
    let mut q = model.neutral_configuration();
    q[2] = 1.001; // nominal pelvis height, robots/nadia/README.md
    (model, q)
}

/// The reach targets of tests/control_ik.rs for one or both palms.
fn reach_targets(model: &Model, q: &DVector<f64>, both: bool) -> IkTargets {
    let mut data = Data::new(model);
    frames_forward_kinematics(model, &mut data, q);
    let pitch_forward =
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    let target = |frame: &str, side: f64| {
        let start = data.o_m_f[model.frame_index(frame).expect("palm frame")].to_isometry();
        FrameTarget::pose(&Isometry3::from_parts(
            Translation3::new(0.35, 0.25 * side, 1.0),
            pitch_forward * start.rotation,
        ))
    };
    IkTargets {
        right_palm: Some(target(RIGHT_PALM, -1.0)),
        left_palm: both.then(|| target(LEFT_PALM, 1.0)),
        chest: both.then(|| FrameTarget::orientation(UnitQuaternion::identity())),
        ..IkTargets::default()
    }
}

fn bench_ik(c: &mut Criterion) {
    let (model, nominal) = nadia();
    let mut group = c.benchmark_group("ik");
    group.sample_size(50);
    for (name, both) in [("tick_right_palm", false), ("tick_both_palms_chest", true)] {
        let targets = reach_targets(&model, &nominal, both);
        let mut ik = IkSolver::new(&model, IkSettings::default(), &nominal).expect("IK builds");
        // 60 ticks (0.3 s) into the reach: arms moving.
        let mut q = nominal.clone();
        for _ in 0..60 {
            q = ik.solve_tick(&model, &q, &targets).q.clone();
        }
        group.bench_function(name, |b| {
            b.iter(|| black_box(ik.solve_tick(&model, black_box(&q), &targets).status))
        });
        // The solve alone on the same tick's QP: the tick minus assembly and projection.
        let iterations = ik.solve_tick(&model, &q, &targets).iterations;
        let problem = ik.problem().clone();
        let mut solver = ClarabelQp::default();
        let mut solution = QpSolution::new(problem.n());
        println!("{name}: {iterations} interior-point iterations");
        group.bench_function(format!("{name}_clarabel_solve_only"), |b| {
            b.iter(|| black_box(solver.solve(black_box(&problem), &mut solution)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_ik);
criterion_main!(benches);
