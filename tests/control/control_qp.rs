//! The QP interface on small problems with known solutions (DESIGN §6.2).

use nalgebra::{DMatrix, DVector};
use teleassist::control::{ClarabelQp, QpProblem, QpSolution, QpSolver, QpStatus};

use crate::support::box_qp::{box_qp_by_enumeration, random_box_qp};
use crate::support::qp_cases::{self, close};

fn solve(problem: &QpProblem) -> QpSolution {
    let mut solver = ClarabelQp::default();
    let mut solution = QpSolution::new(problem.n());
    solver.solve(problem, &mut solution);
    solution
}

#[test]
fn unconstrained_minimizer_solves_p_x_equals_minus_q() {
    let mut problem = QpProblem::new(3, 0, 0);
    problem.p = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0]);
    problem.q = DVector::from_row_slice(&[1.0, -2.0, 0.5]);
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    let expected = -problem
        .p
        .clone()
        .lu()
        .solve(&problem.q)
        .expect("P is invertible");
    assert!(
        close(&solution.x, expected.as_slice(), 1e-7),
        "{}",
        solution.x
    );
    let objective = 0.5 * solution.x.dot(&(&problem.p * &solution.x)) + problem.q.dot(&solution.x);
    assert!((solution.objective - objective).abs() < 1e-7);
}

#[test]
fn equality_constrained_minimum_norm_point_is_the_projection() {
    let (problem, expected) = qp_cases::projection_onto_a_plane();
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &expected, 1e-7), "{}", solution.x);
}

#[test]
fn active_bounds_clip_the_unconstrained_minimizer() {
    let (problem, expected) = qp_cases::clipped_by_bounds();
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &expected, 1e-7), "{}", solution.x);
}

#[test]
fn two_sided_inequality_rows_hold_at_the_optimum() {
    let (problem, expected) = qp_cases::two_sided_rows();
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &expected, 1e-7), "{}", solution.x);
}

#[test]
fn contradictory_equalities_are_reported_infeasible() {
    let problem = qp_cases::contradictory_equalities();
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Infeasible);
    assert!(!solution.status.has_solution());
}

#[test]
fn bounds_excluding_an_inequality_row_are_reported_infeasible() {
    assert_eq!(
        solve(&qp_cases::bounds_excluding_a_row()).status,
        QpStatus::Infeasible
    );
}

#[test]
fn malformed_data_is_refused_without_panic() {
    qp_cases::assert_malformed_data_is_refused(solve);
}

#[test]
fn solver_is_reusable_after_an_infeasible_problem() {
    let mut solver = ClarabelQp::default();
    let mut solution = QpSolution::new(2);
    let mut problem = qp_cases::contradictory_equalities();
    assert_eq!(solver.solve(&problem, &mut solution), QpStatus::Infeasible);
    problem.b_eq[1] = 1.0;
    assert_eq!(solver.solve(&problem, &mut solution), QpStatus::Solved);
    assert!(close(&solution.x, &[0.5, 0.5], 1e-7), "{}", solution.x);
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// A box-constrained strictly convex QP against the exact optimum found by enumerating
        /// every active set (each coordinate free, at its lower or at its upper bound).
        #[test]
        fn box_qp_solution_matches_active_set_enumeration(
            a in proptest::collection::vec(-1.0f64..1.0, 16),
            q in proptest::collection::vec(-3.0f64..3.0, 4),
            half_widths in proptest::collection::vec(0.1f64..2.0, 4),
        ) {
            let problem = random_box_qp(&a, &q, &half_widths);
            let solution = solve(&problem);
            prop_assert_eq!(solution.status, QpStatus::Solved);
            let x = &solution.x;
            for i in 0..4 {
                prop_assert!(x[i] >= problem.x_lower[i] - 1e-7 && x[i] <= problem.x_upper[i] + 1e-7);
            }
            let exact = box_qp_by_enumeration(&problem);
            let objective = |x: &DVector<f64>| 0.5 * x.dot(&(&problem.p * x)) + problem.q.dot(x);
            let (f, f_exact) = (objective(x), objective(&exact));
            // Clarabel stops at a duality gap of 1e-8 (absolute and relative); a bound that is
            // active with a near-zero multiplier may be left ~1e-4 away at that gap, so the
            // objective is the sharp measure and the point gets a looser one.
            prop_assert!(f - f_exact < 1e-7 * (1.0 + f_exact.abs()), "objective {} vs exact {}", f, f_exact);
            prop_assert!((x - &exact).amax() < 1e-3, "x {} vs exact {}", x, exact);
        }

        /// With equality rows only, x* solves the KKT system [P Aᵀ; A 0] [x; λ] = [−q; b].
        #[test]
        fn equality_qp_solution_solves_the_kkt_system(
            a in proptest::collection::vec(-1.0f64..1.0, 16),
            rows in proptest::collection::vec(-1.0f64..1.0, 8),
            q in proptest::collection::vec(-3.0f64..3.0, 4),
            b in proptest::collection::vec(-1.0f64..1.0, 2),
        ) {
            let a = DMatrix::from_row_slice(4, 4, &a);
            let mut problem = QpProblem::new(4, 2, 0);
            problem.p = &a * a.transpose() + DMatrix::identity(4, 4);
            problem.q = DVector::from_row_slice(&q);
            problem.a_eq = DMatrix::from_row_slice(2, 4, &rows);
            problem.b_eq = DVector::from_row_slice(&b);
            let gram = &problem.a_eq * problem.a_eq.transpose();
            prop_assume!(gram.determinant().abs() > 1e-3);
            let mut kkt = DMatrix::zeros(6, 6);
            kkt.view_mut((0, 0), (4, 4)).copy_from(&problem.p);
            kkt.view_mut((0, 4), (4, 2)).copy_from(&problem.a_eq.transpose());
            kkt.view_mut((4, 0), (2, 4)).copy_from(&problem.a_eq);
            let mut rhs = DVector::zeros(6);
            rhs.rows_mut(0, 4).copy_from(&(-&problem.q));
            rhs.rows_mut(4, 2).copy_from(&problem.b_eq);
            let expected = kkt.lu().solve(&rhs).expect("KKT matrix is invertible");
            let solution = solve(&problem);
            prop_assert_eq!(solution.status, QpStatus::Solved);
            for i in 0..4 {
                prop_assert!((solution.x[i] - expected[i]).abs() < 1e-6, "{} vs {}", solution.x, expected);
            }
        }
    }
}
