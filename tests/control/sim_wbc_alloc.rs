//! The whole-body controller's tick allocates nothing itself (developers' rules): assembly,
//! the relaxed solve and its lazy-constraint check, inverse dynamics and the safe hold.
//! Clarabel allocates inside every solve (src/control/qp.rs), so the full QP's solver here
//! replays a solution Clarabel computed beforehand, through the same `QpSolver` interface,
//! without allocating.
//!
//! The binary's counting allocator (tests/support/counting_alloc.rs) counts this thread's
//! allocations only, so the tests running beside this one do not disturb the count.

use nalgebra::DVector;
use teleassist::control::{
    ActiveSetQp, ClarabelQp, IkTargets, QpProblem, QpSolution, QpSolver, QpStatus, WbcCommand,
    WbcReferences, WbcSettings, WholeBodyController,
};
use teleassist::robot::nominal_configuration;

use crate::support::counting_alloc::allocations_so_far;
use crate::support::nadia;

/// Solves with Clarabel while `recording`, then replays the last solution (or a failure).
struct ReplaySolver {
    clarabel: ClarabelQp,
    recorded: Option<QpSolution>,
    fail: bool,
}

impl QpSolver for ReplaySolver {
    fn solve(&mut self, problem: &QpProblem, solution: &mut QpSolution) -> QpStatus {
        if self.fail {
            solution.status = QpStatus::Infeasible;
            return solution.status;
        }
        match &self.recorded {
            Some(recorded) => {
                solution.x.copy_from(&recorded.x);
                solution.status = recorded.status;
                solution.iterations = recorded.iterations;
                solution.objective = recorded.objective;
            }
            None => {
                self.clarabel.solve(problem, solution);
            }
        }
        solution.status
    }
}

#[test]
fn wbc_tick_allocates_nothing() {
    let model = nadia();
    let q = nominal_configuration(&model);
    let v = DVector::zeros(model.nv());
    let targets = IkTargets::default();
    let references = WbcReferences {
        ghost_q: &q,
        ghost_v: &v,
        targets: &targets,
    };
    // With the lazy rows (the default), the relaxed solve's solution passes their check; without
    // them every tick goes to the full QP's solver, which replays Clarabel's solution of the
    // first tick's full QP, then fails, so the hold paths run.
    let controller = |lazy_constraints: bool| {
        let solver = ReplaySolver {
            clarabel: ClarabelQp::default(),
            recorded: None,
            fail: false,
        };
        let settings = WbcSettings {
            lazy_constraints,
            ..WbcSettings::default()
        };
        let mut wbc =
            WholeBodyController::with_solver(&model, settings, solver, &q).expect("the WBC builds");
        let first = wbc.compute_torques(&q, &v, &references).clone();
        assert_eq!(first.command, WbcCommand::Solved);
        let mut recorded = QpSolution::new(wbc.problem().n());
        ClarabelQp::default().solve(wbc.problem(), &mut recorded);
        assert!(recorded.status.has_solution());
        wbc.solver_mut().recorded = Some(recorded);
        wbc
    };
    let (mut lazy, mut full) = (controller(true), controller(false));
    let mut checksum = 0.0;
    let before = allocations_so_far();
    for _ in 0..5 {
        let out = lazy.compute_torques(&q, &v, &references);
        assert!(!out.full_qp_solved, "the relaxed solution holds");
        checksum += out.tau[0];
        checksum += full.compute_torques(&q, &v, &references).tau[0];
    }
    full.solver_mut().fail = true;
    for _ in 0..15 {
        let out = full.compute_torques(&q, &v, &references);
        checksum += out.tau[0];
    }
    let allocations = allocations_so_far() - before;
    assert!(checksum.is_finite());
    assert_eq!(full.output().command, WbcCommand::JointHold);
    assert_eq!(allocations, 0, "the WBC tick allocated {allocations} times");
}

/// [`WbcSettings::hold_active_bounds`] on a joint driven against its stop (the ghost beyond
/// the wrist's lower limit, the robot on it): the first tick falls back to the full QP, whose
/// solution ends on that joint's q̈ bound; the next ticks hold it in the relaxed QP, skip the
/// fallback, allocate nothing, and give the full QP's torques (a controller without the
/// setting solves the full QP every tick beside it).
#[test]
fn holding_a_joint_on_its_stop_skips_the_fallback_and_allocates_nothing() {
    let model = nadia();
    let wrist = model
        .joints()
        .iter()
        .position(|j| j.name == "LEFT_WRIST_X")
        .expect("nadia has LEFT_WRIST_X");
    let lower = model.joints()[wrist].lower_limit;
    let mut q = nominal_configuration(&model);
    q[7 + wrist] = lower;
    let mut ghost_q = q.clone();
    ghost_q[7 + wrist] = lower - 0.3;
    let v = DVector::zeros(model.nv());
    let targets = IkTargets::default();
    let references = WbcReferences {
        ghost_q: &ghost_q,
        ghost_v: &v,
        targets: &targets,
    };
    let controller = |hold_active_bounds: bool| {
        let settings = WbcSettings {
            hold_active_bounds,
            ..WbcSettings::default()
        };
        WholeBodyController::with_solver(&model, settings, ActiveSetQp::default(), &q)
            .expect("the WBC builds")
    };
    let (mut holding, mut plain) = (controller(true), controller(false));
    for wbc in [&mut holding, &mut plain] {
        let first = wbc.compute_torques(&q, &v, &references);
        assert_eq!(first.command, WbcCommand::Solved);
        assert!(
            first.full_qp_solved,
            "the wrist's bound breaks the relaxed solution"
        );
    }
    let before = allocations_so_far();
    let mut worst = 0.0f64;
    for _ in 0..5 {
        let held = holding.compute_torques(&q, &v, &references);
        assert!(
            !held.full_qp_solved,
            "the held bound keeps the relaxed solution"
        );
        let full = plain.compute_torques(&q, &v, &references);
        assert!(full.full_qp_solved);
        // Compared without allocating: element by element.
        for (a, b) in holding.output().tau.iter().zip(plain.output().tau.iter()) {
            worst = worst.max((a - b).abs());
        }
    }
    let allocations = allocations_so_far() - before;
    assert!(worst <= 1e-6, "torques differ by {worst} N·m");
    assert_eq!(allocations, 0, "the WBC tick allocated {allocations} times");
}
