//! The exact optimum of a small strictly convex box QP, the reference of the QP solvers'
//! tests (tests/control/control_qp.rs, tests/control/control_active_set.rs).

use nalgebra::{DMatrix, DVector};
use teleassist::control::QpProblem;

/// The box QP of the solvers' property tests: P = AAᵀ + I (A 4 × 4, row-major in `a`),
/// the linear term `q`, and bounds `±half_widths`.
pub fn random_box_qp(a: &[f64], q: &[f64], half_widths: &[f64]) -> QpProblem {
    let a = DMatrix::from_row_slice(4, 4, a);
    let mut problem = QpProblem::new(4, 0, 0);
    problem.p = &a * a.transpose() + DMatrix::identity(4, 4);
    problem.q = DVector::from_row_slice(q);
    for (i, w) in half_widths.iter().enumerate() {
        problem.x_lower[i] = -w;
        problem.x_upper[i] = *w;
    }
    problem
}

/// The optimum of a strictly convex box QP: it is the minimizer of the face it lies on, so the
/// best in-box face minimizer over all 3ⁿ faces (each coordinate free, at lower or at upper).
pub fn box_qp_by_enumeration(problem: &QpProblem) -> DVector<f64> {
    let n = problem.n();
    let mut best: Option<(f64, DVector<f64>)> = None;
    for code in 0..3usize.pow(n as u32) {
        let mut x = DVector::zeros(n);
        let mut free = Vec::new();
        let mut c = code;
        for i in 0..n {
            match c % 3 {
                0 => free.push(i),
                1 => x[i] = problem.x_lower[i],
                _ => x[i] = problem.x_upper[i],
            }
            c /= 3;
        }
        if !free.is_empty() {
            let p_ff = problem.p.select_rows(&free).select_columns(&free);
            let rhs = -(problem.p.select_rows(&free) * &x + problem.q.select_rows(&free));
            let Some(x_free) = p_ff.cholesky().map(|c| c.solve(&rhs)) else {
                continue;
            };
            for (k, &i) in free.iter().enumerate() {
                x[i] = x_free[k];
            }
        }
        let inside = (0..n)
            .all(|i| x[i] >= problem.x_lower[i] - 1e-12 && x[i] <= problem.x_upper[i] + 1e-12);
        if !inside {
            continue;
        }
        let objective = 0.5 * x.dot(&(&problem.p * &x)) + problem.q.dot(&x);
        if best.as_ref().is_none_or(|(f, _)| objective < *f) {
            best = Some((objective, x));
        }
    }
    best.expect("the all-free-or-clamped enumeration always has a feasible member")
        .1
}
