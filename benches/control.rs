//! Cost of one IK tick (assembly + QP solve + integration + foot projection) on nadia.urdf
//! with Clarabel and with the warm-started active-set solver (DESIGN §6.2), and of the solve
//! alone.
//!
//! - Criterion medians on a fixed state 0.3 s into a step reach (arms moving), as before. The
//!   active-set solver re-solving one state starts from that state's own active set, so its
//!   criterion figure is the best case of warm start; `*_active_set_cold` disables it.
//! - Criterion gives no p99, so `ik_reach_percentiles` times every tick of whole minimum-jerk
//!   reaches (the run of tests/control/control_ik.rs: 2 s, 400 ticks, repeated) with each solver in
//!   the same process and prints p50, p99 and max per solver and their ratio. Two reaches:
//!   the handle reach (no inequality active) and a reach 1.3 m forward, beyond the arm, that
//!   leans the CoM onto the shrunk support polygon (CoM rows and joint limits active).
//! - A QP of the whole-body QP's shape (69 variables: 37 q̈ + 32 ρ ≥ ρ_min, 6 equality rows,
//!   31 two-sided torque rows), solve only, both solvers, for the WBC's budget.

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use teleassist::control::ik::{LEFT_PALM, RIGHT_PALM};
use teleassist::control::{
    ActiveSetQp, ActiveSetSettings, ClarabelQp, FrameTarget, IkSettings, IkSolver, IkTargets,
    MinimumJerkPose, QpProblem, QpSolution, QpSolver,
};
use teleassist::robot::{
    Data, Model, frames_forward_kinematics, nadia_urdf_path, nominal_configuration,
};

fn nadia() -> (Model, DVector<f64>) {
    let model = Model::from_urdf_file(nadia_urdf_path()).expect("nadia.urdf loads");
    let q = nominal_configuration(&model);
    (model, q)
}

fn palm_pose(model: &Model, q: &DVector<f64>, frame: &str) -> Isometry3<f64> {
    let mut data = Data::new(model);
    frames_forward_kinematics(model, &mut data, q);
    data.o_m_f[model.frame_index(frame).expect("palm frame")].to_isometry()
}

/// The reach goal of tests/control/control_ik.rs: 0.35 m forward on the arm's side at 1.0 m, the hand
/// pitched forward.
fn handle_goal(start: &Isometry3<f64>, side: f64) -> Isometry3<f64> {
    let pitch_forward =
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    Isometry3::from_parts(
        Translation3::new(0.35, 0.25 * side, 1.0),
        pitch_forward * start.rotation,
    )
}

/// The reach targets of tests/control/control_ik.rs for one or both palms, as fixed (step) targets.
fn reach_targets(model: &Model, q: &DVector<f64>, both: bool) -> IkTargets {
    let target =
        |frame: &str, side: f64| FrameTarget::pose(&handle_goal(&palm_pose(model, q, frame), side));
    IkTargets {
        right_palm: Some(target(RIGHT_PALM, -1.0)),
        left_palm: both.then(|| target(LEFT_PALM, 1.0)),
        chest: both.then(|| FrameTarget::orientation(UnitQuaternion::identity())),
        ..IkTargets::default()
    }
}

fn cold_active_set() -> ActiveSetQp {
    ActiveSetQp::new(ActiveSetSettings {
        warm_start: false,
        ..ActiveSetSettings::default()
    })
}

/// Criterion: one tick at a fixed state 60 ticks into a step reach with `solver`.
fn bench_tick<S: QpSolver>(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    model: &Model,
    nominal: &DVector<f64>,
    targets: &IkTargets,
    solver: S,
) -> (QpProblem, u32) {
    let mut ik =
        IkSolver::with_solver(model, IkSettings::default(), solver, nominal).expect("IK builds");
    let mut q = nominal.clone();
    for _ in 0..60 {
        q = ik.solve_tick(model, &q, targets).q.clone();
    }
    c.bench_function(name, |b| {
        b.iter(|| black_box(ik.solve_tick(model, black_box(&q), targets).status))
    });
    let iterations = ik.solve_tick(model, &q, targets).iterations;
    (ik.problem().clone(), iterations)
}

fn bench_ik(c: &mut Criterion) {
    let (model, nominal) = nadia();
    let mut group = c.benchmark_group("ik");
    group.sample_size(50);
    for (name, both) in [("tick_right_palm", false), ("tick_both_palms_chest", true)] {
        let targets = reach_targets(&model, &nominal, both);
        let (problem, iterations) = bench_tick(
            &mut group,
            name,
            &model,
            &nominal,
            &targets,
            ClarabelQp::default(),
        );
        println!("{name}: {iterations} interior-point iterations");
        bench_tick(
            &mut group,
            &format!("{name}_active_set"),
            &model,
            &nominal,
            &targets,
            ActiveSetQp::default(),
        );
        bench_tick(
            &mut group,
            &format!("{name}_active_set_cold"),
            &model,
            &nominal,
            &targets,
            cold_active_set(),
        );
        // The solve alone on the same tick's QP: the tick minus assembly and projection.
        let mut solution = QpSolution::new(problem.n());
        let mut clarabel = ClarabelQp::default();
        group.bench_function(format!("{name}_clarabel_solve_only"), |b| {
            b.iter(|| black_box(clarabel.solve(black_box(&problem), &mut solution)))
        });
        let mut active_set = cold_active_set();
        group.bench_function(format!("{name}_active_set_cold_solve_only"), |b| {
            b.iter(|| black_box(active_set.solve(black_box(&problem), &mut solution)))
        });
        for (solver_name, solver, solves) in [
            ("clarabel", &mut clarabel as &mut dyn QpSolver, 300),
            ("active_set_cold", &mut active_set, 2000),
        ] {
            let (p50, p99) = cpu_percentiles(solver, &problem, &mut solution, solves);
            println!(
                "solve_only_cpu {name} {solver_name} cpu_p50_us={p50:.2} cpu_p99_us={p99:.2} solves={solves}"
            );
        }
    }
    group.finish();
}

/// Thread-CPU p50 and p99 (µs) of `solves` solves of `problem` (criterion's wall clock
/// includes the preemption of a shared machine).
fn cpu_percentiles(
    solver: &mut dyn QpSolver,
    problem: &QpProblem,
    solution: &mut QpSolution,
    solves: usize,
) -> (f64, f64) {
    let mut times: Vec<f64> = (0..solves)
        .map(|_| {
            let begin = thread_cpu_ns();
            black_box(solver.solve(black_box(problem), solution));
            thread_cpu_ns() - begin
        })
        .collect();
    times.sort_by(f64::total_cmp);
    (
        percentile(&times, 0.5) / 1e3,
        percentile(&times, 0.99) / 1e3,
    )
}

/// CPU time of the calling thread (ns): excludes the time the scheduler gives other processes,
/// which on a shared machine dominates wall-clock percentiles.
fn thread_cpu_ns() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec; the clock id is a constant Linux supports.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    t.tv_sec as f64 * 1e9 + t.tv_nsec as f64
}

/// Per-tick times of `repeats` minimum-jerk reach runs of `ticks` ticks: wall-clock and
/// thread-CPU (ns, each sorted), and the solver iterations summed.
fn reach_tick_times<S: QpSolver>(
    model: &Model,
    nominal: &DVector<f64>,
    goal: &dyn Fn(&Isometry3<f64>) -> Isometry3<f64>,
    make_solver: &dyn Fn() -> S,
    ticks: usize,
    repeats: usize,
) -> (Vec<f64>, Vec<f64>, u64) {
    let start = palm_pose(model, nominal, RIGHT_PALM);
    let reference = MinimumJerkPose {
        start,
        end: goal(&start),
        duration: 1.5,
    };
    let settings = IkSettings::default();
    let dt = settings.dt;
    let mut times = Vec::with_capacity(ticks * repeats);
    let mut cpu_times = Vec::with_capacity(ticks * repeats);
    let mut iterations = 0u64;
    for _ in 0..repeats {
        let mut ik = IkSolver::with_solver(model, settings.clone(), make_solver(), nominal)
            .expect("IK builds");
        let mut q = nominal.clone();
        for tick in 0..ticks {
            let sample = reference.sample((tick + 1) as f64 * dt);
            let targets = IkTargets {
                right_palm: Some(FrameTarget {
                    position: Some(sample.pose.translation.vector),
                    orientation: Some(sample.pose.rotation),
                    linear_velocity: sample.linear_velocity,
                    angular_velocity: sample.angular_velocity,
                }),
                ..IkTargets::default()
            };
            let (begin, cpu_begin) = (Instant::now(), thread_cpu_ns());
            let output = ik.solve_tick(model, black_box(&q), &targets);
            times.push(begin.elapsed().as_nanos() as f64);
            cpu_times.push(thread_cpu_ns() - cpu_begin);
            iterations += u64::from(output.iterations);
            q.copy_from(&output.q);
        }
    }
    times.sort_by(f64::total_cmp);
    cpu_times.sort_by(f64::total_cmp);
    (times, cpu_times, iterations)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let index = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[index]
}

/// Own timed loop: p50 / p99 / max of the IK tick over whole reaches, both solvers, printed
/// as `reach_percentiles <reach> <solver> p50_us=… p99_us=… max_us=… cpu_p50_us=… cpu_p99_us=…
/// iterations_per_tick=…`.
fn ik_reach_percentiles(_c: &mut Criterion) {
    let (model, nominal) = nadia();
    let far = |start: &Isometry3<f64>| {
        Isometry3::from_parts(Translation3::new(1.3, -0.25, 1.0), start.rotation)
    };
    let handle = |start: &Isometry3<f64>| handle_goal(start, -1.0);
    let (ticks, repeats) = (400, 10);
    for (reach, goal) in [
        (
            "handle",
            &handle as &dyn Fn(&Isometry3<f64>) -> Isometry3<f64>,
        ),
        ("far", &far),
    ] {
        let (mut p50, mut cpu_p50) = ([0.0; 2], [0.0; 2]);
        type Run<'a> = Box<dyn Fn() -> (Vec<f64>, Vec<f64>, u64) + 'a>;
        let runs: [(&str, Run); 3] = [
            (
                "clarabel",
                Box::new(|| {
                    reach_tick_times(&model, &nominal, goal, &ClarabelQp::default, ticks, repeats)
                }),
            ),
            (
                "active_set",
                Box::new(|| {
                    reach_tick_times(
                        &model,
                        &nominal,
                        goal,
                        &ActiveSetQp::default,
                        ticks,
                        repeats,
                    )
                }),
            ),
            (
                "active_set_cold",
                Box::new(|| {
                    reach_tick_times(&model, &nominal, goal, &cold_active_set, ticks, repeats)
                }),
            ),
        ];
        for (k, (solver, run)) in runs.iter().enumerate() {
            let (times, cpu_times, iterations) = run();
            let (median, p99) = (percentile(&times, 0.5), percentile(&times, 0.99));
            let (cpu_median, cpu_p99) = (percentile(&cpu_times, 0.5), percentile(&cpu_times, 0.99));
            if k < 2 {
                p50[k] = median;
                cpu_p50[k] = cpu_median;
            }
            println!(
                "reach_percentiles {reach} {solver} p50_us={:.2} p99_us={:.2} max_us={:.2} cpu_p50_us={:.2} cpu_p99_us={:.2} iterations_per_tick={:.2} ticks={}",
                median / 1e3,
                p99 / 1e3,
                times[times.len() - 1] / 1e3,
                cpu_median / 1e3,
                cpu_p99 / 1e3,
                iterations as f64 / times.len() as f64,
                times.len()
            );
        }
        println!(
            "reach_percentiles {reach} ratio_active_set_over_clarabel_p50={:.4} cpu_p50={:.4}",
            p50[1] / p50[0],
            cpu_p50[1] / cpu_p50[0]
        );
    }
}

/// A QP of the whole-body QP's shape: 37 accelerations and 32 contact-force magnitudes
/// ρ ≥ 4 (N), 6 momentum-like equality rows over all variables, 31 two-sided rows on the
/// accelerations, a cost that pulls about half of the ρ onto their bound. Deterministic data.
fn wbc_shaped_problem() -> QpProblem {
    let (n_qdd, n_rho, n_eq, n_in) = (37, 32, 6, 31);
    let n = n_qdd + n_rho;
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut problem = QpProblem::new(n, n_eq, n_in);
    let tasks = DMatrix::from_fn(24, n_qdd, |_, _| uniform());
    let mut p = DMatrix::zeros(n, n);
    p.view_mut((0, 0), (n_qdd, n_qdd))
        .copy_from(&(tasks.transpose() * &tasks * 5.0));
    for i in 0..n_qdd {
        p[(i, i)] += 0.005;
    }
    for i in n_qdd..n {
        p[(i, i)] += 1e-5;
    }
    problem.p = p;
    problem.q = DVector::from_fn(n, |i, _| {
        if i < n_qdd {
            5.0 * uniform()
        } else {
            1e-3 * uniform()
        }
    });
    problem.a_eq = DMatrix::from_fn(n_eq, n, |_, _| uniform());
    problem.b_eq = DVector::from_fn(n_eq, |_, _| 50.0 * uniform());
    problem.c = DMatrix::from_fn(n_in, n, |_, j| if j < n_qdd { uniform() } else { 0.0 });
    for i in 0..n_in {
        problem.l[i] = -20.0;
        problem.u[i] = 20.0;
    }
    for i in n_qdd..n {
        problem.x_lower[i] = 4.0;
    }
    problem
}

fn bench_wbc_shaped_solve(c: &mut Criterion) {
    let problem = wbc_shaped_problem();
    let mut group = c.benchmark_group("qp_wbc_shaped_69");
    group.sample_size(30);
    let mut solution = QpSolution::new(problem.n());
    let mut clarabel = ClarabelQp::default();
    let status = clarabel.solve(&problem, &mut solution);
    println!(
        "wbc_shaped clarabel {status:?} {} iterations",
        solution.iterations
    );
    group.bench_function("clarabel_solve", |b| {
        b.iter(|| black_box(clarabel.solve(black_box(&problem), &mut solution)))
    });
    let mut cold = cold_active_set();
    let status = cold.solve(&problem, &mut solution);
    println!(
        "wbc_shaped active_set {status:?} {} iterations, {} active",
        solution.iterations,
        cold.active_set().0.len()
    );
    group.bench_function("active_set_cold_solve", |b| {
        b.iter(|| black_box(cold.solve(black_box(&problem), &mut solution)))
    });
    let mut warm = ActiveSetQp::default();
    group.bench_function("active_set_warm_same_problem_solve", |b| {
        b.iter(|| black_box(warm.solve(black_box(&problem), &mut solution)))
    });
    group.finish();
    for (name, solver, solves) in [
        ("clarabel", &mut clarabel as &mut dyn QpSolver, 300),
        ("active_set_cold", &mut cold, 2000),
        ("active_set_warm_same_problem", &mut warm, 2000),
    ] {
        let (p50, p99) = cpu_percentiles(solver, &problem, &mut solution, solves);
        println!("wbc_shaped_cpu {name} cpu_p50_us={p50:.2} cpu_p99_us={p99:.2} solves={solves}");
    }
}

criterion_group!(
    benches,
    bench_ik,
    ik_reach_percentiles,
    bench_wbc_shaped_solve
);
criterion_main!(benches);
