//! The QP interface on small problems with known solutions (DESIGN §6.2).

use nalgebra::{DMatrix, DVector};
use teleassist::control::{ClarabelQp, QpProblem, QpSolution, QpSolver, QpStatus};

fn solve(problem: &QpProblem) -> QpSolution {
    let mut solver = ClarabelQp::default();
    let mut solution = QpSolution::new(problem.n());
    solver.solve(problem, &mut solution);
    solution
}

fn close(a: &DVector<f64>, b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol)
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
    // min ½‖x‖² s.t. x₀ + x₁ + x₂ = 3 → x = (1, 1, 1).
    let mut problem = QpProblem::new(3, 1, 0);
    problem.p.fill_with_identity();
    problem.a_eq.fill(1.0);
    problem.b_eq[0] = 3.0;
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &[1.0, 1.0, 1.0], 1e-7), "{}", solution.x);
}

#[test]
fn active_bounds_clip_the_unconstrained_minimizer() {
    // min ½‖x − (2, −3)‖² s.t. −1 ≤ x ≤ 1 → x = (1, −1).
    let mut problem = QpProblem::new(2, 0, 0);
    problem.p.fill_with_identity();
    problem.q = DVector::from_row_slice(&[-2.0, 3.0]);
    problem.x_lower.fill(-1.0);
    problem.x_upper.fill(1.0);
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &[1.0, -1.0], 1e-7), "{}", solution.x);
}

#[test]
fn two_sided_inequality_rows_hold_at_the_optimum() {
    // min ½‖x − (1, 1)‖² s.t. 0 ≤ x₀ + x₁ ≤ 1 and x₀ − x₁ ≥ 0.4 (upper side free)
    // → on x₀ + x₁ = 1, x₀ − x₁ = 0.4: x = (0.7, 0.3).
    let mut problem = QpProblem::new(2, 0, 2);
    problem.p.fill_with_identity();
    problem.q = DVector::from_row_slice(&[-1.0, -1.0]);
    problem.c = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, -1.0]);
    problem.l = DVector::from_row_slice(&[0.0, 0.4]);
    problem.u = DVector::from_row_slice(&[1.0, f64::INFINITY]);
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &[0.7, 0.3], 1e-7), "{}", solution.x);
}

#[test]
fn contradictory_equalities_are_reported_infeasible() {
    let mut problem = QpProblem::new(2, 2, 0);
    problem.p.fill_with_identity();
    problem.a_eq = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
    problem.b_eq = DVector::from_row_slice(&[1.0, 2.0]);
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Infeasible);
    assert!(!solution.status.has_solution());
}

#[test]
fn bounds_excluding_an_inequality_row_are_reported_infeasible() {
    // x ∈ [0, 1]² but x₀ + x₁ ≥ 3.
    let mut problem = QpProblem::new(2, 0, 1);
    problem.p.fill_with_identity();
    problem.c.fill(1.0);
    problem.l[0] = 3.0;
    problem.x_lower.fill(0.0);
    problem.x_upper.fill(1.0);
    assert_eq!(solve(&problem).status, QpStatus::Infeasible);
}

#[test]
fn malformed_data_is_refused_without_panic() {
    let mut problem = QpProblem::new(2, 0, 0);
    problem.p.fill_with_identity();
    problem.q[0] = f64::NAN;
    assert_eq!(solve(&problem).status, QpStatus::InvalidProblem);
    problem.q[0] = 0.0;
    problem.x_lower[1] = 2.0;
    problem.x_upper[1] = 1.0;
    assert_eq!(solve(&problem).status, QpStatus::InvalidProblem);
    let mut wrong = QpProblem::new(2, 0, 0);
    wrong.p = DMatrix::identity(3, 3);
    assert_eq!(solve(&wrong).status, QpStatus::InvalidProblem);
}

#[test]
fn solver_is_reusable_after_an_infeasible_problem() {
    let mut solver = ClarabelQp::default();
    let mut solution = QpSolution::new(2);
    let mut problem = QpProblem::new(2, 2, 0);
    problem.p.fill_with_identity();
    problem.a_eq = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
    problem.b_eq = DVector::from_row_slice(&[1.0, 2.0]);
    assert_eq!(solver.solve(&problem, &mut solution), QpStatus::Infeasible);
    problem.b_eq[1] = 1.0;
    assert_eq!(solver.solve(&problem, &mut solution), QpStatus::Solved);
    assert!(close(&solution.x, &[0.5, 0.5], 1e-7), "{}", solution.x);
}
