//! Cost of one whole-body QP tick (assembly + Clarabel solve + inverse dynamics) on nadia.urdf
//! (DESIGN §6.2), and the real-time factor of the scripted reach run
//! (IK 200 Hz → WBC 500 Hz → rapier 1 kHz, one core).
//!
//! - criterion: the tick at a mid-reach state (the IK ghost 0.5 s into the right-palm reach,
//!   measured state = ghost state, arm moving), with the default lazy constraint rows and
//!   with the full QP every tick, and the Clarabel solve alone on that tick's full QP.
//! - criterion reports no percentiles, so the p50/p99 of the tick come from the wall time of
//!   every WBC tick of a real reach run on the plant (`ScriptOptions::record_wbc_tick_times`),
//!   printed with the run's real-time factor.

use std::hint::black_box;
use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, criterion_group, criterion_main};
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use teleassist::control::ik::RIGHT_PALM;
use teleassist::control::{
    ActiveSetQp, ActiveSetSettings, ClarabelQp, FrameTarget, IkSettings, IkSolver, IkTargets,
    MinimumJerkPose, QpSolution, QpSolver, WbcReferences, WbcSettings, WholeBodyController,
};
use teleassist::operator::Script;
use teleassist::robot::{Data, Model, frames_forward_kinematics};
use teleassist::robot::{nadia_urdf_path, nominal_configuration};
use teleassist::studies::scripted::{ScriptOptions, run_script};

/// The ghost 0.5 s into the reach of `studies::scripted` and the targets of that tick.
fn mid_reach_state(model: &Model) -> (DVector<f64>, DVector<f64>, IkTargets) {
    let q0 = nominal_configuration(model);
    let mut data = Data::new(model);
    frames_forward_kinematics(model, &mut data, &q0);
    let start = data.o_m_f[model.frame_index(RIGHT_PALM).expect("palm frame")].to_isometry();
    let pitch_forward =
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    let reach = MinimumJerkPose {
        start,
        end: Isometry3::from_parts(
            Translation3::new(0.35, -0.25, 1.0),
            pitch_forward * start.rotation,
        ),
        duration: 1.5,
    };
    let settings = IkSettings::default();
    let dt = settings.dt;
    let mut ik = IkSolver::new(model, settings, &q0).expect("IK builds");
    let mut q = q0;
    let mut v = DVector::zeros(model.nv());
    let mut targets = IkTargets::default();
    for tick in 0..100 {
        let s = reach.sample(tick as f64 * dt);
        targets.right_palm = Some(FrameTarget {
            position: Some(s.pose.translation.vector),
            orientation: Some(s.pose.rotation),
            linear_velocity: s.linear_velocity,
            angular_velocity: s.angular_velocity,
        });
        let out = ik.solve_tick(model, &q, &targets);
        q.copy_from(&out.q);
        v.copy_from(&out.v);
    }
    (q, v, targets)
}

/// The tick with lazy rows (`{prefix}tick`) and with the full QP every tick
/// (`{prefix}tick_full_qp`) for the WBC on a solver from `solver`, and `standalone` alone on the full QP.
#[allow(clippy::too_many_arguments)]
fn bench_ticks<S: QpSolver>(
    group: &mut BenchmarkGroup<'_, WallTime>,
    model: &Model,
    state: &(DVector<f64>, DVector<f64>, IkTargets),
    solver: impl Fn() -> S,
    suffix: &str,
    standalone_name: &str,
    mut standalone: impl QpSolver,
) {
    let (q, v, targets) = state;
    let q0 = nominal_configuration(model);
    for (name, lazy) in [("tick", true), ("tick_full_qp", false)] {
        let settings = WbcSettings {
            lazy_constraints: lazy,
            ..WbcSettings::default()
        };
        let mut wbc =
            WholeBodyController::with_solver(model, settings, solver(), &q0).expect("WBC builds");
        let references = WbcReferences {
            ghost_q: q,
            ghost_v: v,
            targets,
        };
        assert!(wbc.compute_torques(q, v, &references).status.has_solution());
        group.bench_function(format!("{name}{suffix}"), |b| {
            b.iter(|| black_box(wbc.compute_torques(black_box(q), v, &references).status))
        });
        if !lazy {
            let problem = wbc.problem().clone();
            let mut solution = QpSolution::new(problem.n());
            group.bench_function(standalone_name, |b| {
                b.iter(|| black_box(standalone.solve(black_box(&problem), &mut solution)))
            });
        }
    }
}

fn bench_wbc(c: &mut Criterion) {
    let model = Model::from_urdf_file(nadia_urdf_path()).expect("nadia.urdf loads");
    let state = mid_reach_state(&model);
    let mut group = c.benchmark_group("wbc");
    group
        .sample_size(30)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    bench_ticks(
        &mut group,
        &model,
        &state,
        ClarabelQp::default,
        "",
        "clarabel_solve_full_qp",
        ClarabelQp::default(),
    );
    // The same ticks with the warm-started active-set solver (`control::active_set`), checked
    // against Clarabel on every WBC problem of tests/control/control_active_set.rs; the standalone
    // solve is a cold one.
    let cold = ActiveSetQp::new(ActiveSetSettings {
        warm_start: false,
        ..ActiveSetSettings::default()
    });
    bench_ticks(
        &mut group,
        &model,
        &state,
        ActiveSetQp::default,
        "_active_set",
        "active_set_cold_solve_full_qp",
        cold,
    );
    group.finish();
}

/// p50/p99 of the WBC tick over a real reach run on the plant, and the run's real-time factor.
fn reach_run_percentiles() {
    let options = ScriptOptions {
        record_wbc_tick_times: true,
        ..ScriptOptions::default()
    };
    let figures =
        run_script(Script::Reach, &nadia_urdf_path(), &options).expect("the reach run starts");
    let mut ticks = figures.wbc_tick_seconds.clone();
    ticks.sort_by(f64::total_cmp);
    let percentile = |p: f64| ticks[((ticks.len() - 1) as f64 * p).round() as usize] * 1e6;
    println!(
        "wbc/reach_run: {} ticks, p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs; full-QP solves {}",
        ticks.len(),
        percentile(0.5),
        percentile(0.99),
        percentile(1.0),
        figures.wbc_full_qp_solves
    );
    println!(
        "wbc/reach_run: {:.1} s simulated in {:.2} s wall: real-time factor {:.2} (WBC {:.0} % of the wall time)",
        figures.simulated_seconds,
        figures.wall_seconds,
        figures.real_time_factor,
        100.0 * figures.wbc_wall_seconds / figures.wall_seconds
    );
}

fn benches(c: &mut Criterion) {
    bench_wbc(c);
    reach_run_percentiles();
}

criterion_group!(wbc, benches);
criterion_main!(wbc);
