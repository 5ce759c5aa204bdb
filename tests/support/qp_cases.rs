//! Small QPs with known answers, posed once for the tests of every solver behind
//! `control::QpSolver` (Clarabel in `control_qp.rs`, the active set in
//! `control_active_set.rs`); each test holds its solver to its own tolerance.

use nalgebra::{DMatrix, DVector};
use teleassist::control::{QpProblem, QpSolution, QpStatus};

/// Whether `a` and `b` have the same length and agree entry by entry within `tol`.
pub fn close(a: &DVector<f64>, b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol)
}

/// min ½‖x‖² s.t. x₀ + x₁ + x₂ = 3 → x = (1, 1, 1).
pub fn projection_onto_a_plane() -> (QpProblem, [f64; 3]) {
    let mut problem = QpProblem::new(3, 1, 0);
    problem.p.fill_with_identity();
    problem.a_eq.fill(1.0);
    problem.b_eq[0] = 3.0;
    (problem, [1.0, 1.0, 1.0])
}

/// min ½‖x − (2, −3)‖² s.t. −1 ≤ x ≤ 1 → x = (1, −1), both bounds active.
pub fn clipped_by_bounds() -> (QpProblem, [f64; 2]) {
    let mut problem = QpProblem::new(2, 0, 0);
    problem.p.fill_with_identity();
    problem.q = DVector::from_row_slice(&[-2.0, 3.0]);
    problem.x_lower.fill(-1.0);
    problem.x_upper.fill(1.0);
    (problem, [1.0, -1.0])
}

/// min ½‖x − (1, 1)‖² s.t. 0 ≤ x₀ + x₁ ≤ 1 and x₀ − x₁ ≥ 0.4 (upper side free) → on
/// x₀ + x₁ = 1, x₀ − x₁ = 0.4: x = (0.7, 0.3).
pub fn two_sided_rows() -> (QpProblem, [f64; 2]) {
    let mut problem = QpProblem::new(2, 0, 2);
    problem.p.fill_with_identity();
    problem.q = DVector::from_row_slice(&[-1.0, -1.0]);
    problem.c = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, -1.0]);
    problem.l = DVector::from_row_slice(&[0.0, 0.4]);
    problem.u = DVector::from_row_slice(&[1.0, f64::INFINITY]);
    (problem, [0.7, 0.3])
}

/// x₀ + x₁ = 1 and x₀ + x₁ = 2: infeasible (`b_eq[1] = 1` makes the rows redundant, with
/// the minimum-norm answer (0.5, 0.5)).
pub fn contradictory_equalities() -> QpProblem {
    let mut problem = QpProblem::new(2, 2, 0);
    problem.p.fill_with_identity();
    problem.a_eq = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
    problem.b_eq = DVector::from_row_slice(&[1.0, 2.0]);
    problem
}

/// x ∈ [0, 1]² but x₀ + x₁ ≥ 3: infeasible.
pub fn bounds_excluding_a_row() -> QpProblem {
    let mut problem = QpProblem::new(2, 0, 1);
    problem.p.fill_with_identity();
    problem.c.fill(1.0);
    problem.l[0] = 3.0;
    problem.x_lower.fill(0.0);
    problem.x_upper.fill(1.0);
    problem
}

/// A NaN in q, crossed bounds and a P of the wrong size are each `InvalidProblem`, without a
/// panic.
pub fn assert_malformed_data_is_refused(solve: impl Fn(&QpProblem) -> QpSolution) {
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
