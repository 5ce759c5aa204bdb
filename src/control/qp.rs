//! One interface for the convex QPs of the controllers (DESIGN §6.2):
//!
//! ```text
//! minimize    ½ xᵀ P x + qᵀ x
//! subject to  A_eq x = b_eq
//!             l ≤ C x ≤ u
//!             x_lower ≤ x ≤ x_upper
//! ```
//!
//! A [`QpProblem`] is sized once and refilled every tick (dense storage: the controllers' QPs
//! have tens of variables, and their Jacobians are mostly dense). A [`QpSolver`] solves it into
//! a [`QpSolution`] and reports a [`QpStatus`]; it never panics, bad data included. Infinite
//! entries of `l`, `u`, `x_lower`, `x_upper` mean "no bound" and cost nothing.
//!
//! [`ClarabelQp`] is the reference implementation (Goulart & Chen, "Clarabel: An
//! interior-point solver for conic programs with quadratic objectives", 2024). For the
//! controllers' ticks, [`crate::control::ActiveSetQp`] (a warm-started dense Goldfarb–Idnani
//! dual active-set method, strictly convex problems only) solves the same problems exactly on
//! their active set, allocation-free, and is checked against Clarabel in
//! tests/control/control_active_set.rs; select it with `IkSolver::with_solver`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use nalgebra::{DMatrix, DVector};

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QpStatus {
    /// Converged to the requested tolerances.
    Solved,
    /// Converged to the reduced tolerances only; the solution is usable with care.
    AlmostSolved,
    /// The constraints admit no point (a certificate was found).
    Infeasible,
    /// The objective is unbounded below on the feasible set.
    Unbounded,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The solver broke down (factorization failure, lack of progress).
    NumericalError,
    /// The problem data is malformed: non-finite entries, `l > u`, or inconsistent sizes.
    InvalidProblem,
    /// No solve has run yet.
    Unsolved,
}

impl QpStatus {
    /// A solution that may be applied: [`QpStatus::Solved`] or [`QpStatus::AlmostSolved`].
    pub fn has_solution(self) -> bool {
        matches!(self, QpStatus::Solved | QpStatus::AlmostSolved)
    }
}

/// The data of one QP, sized at construction and refilled in place.
#[derive(Debug, Clone, PartialEq)]
pub struct QpProblem {
    /// Hessian, n × n, symmetric positive semidefinite (only its upper triangle is read).
    pub p: DMatrix<f64>,
    /// Linear cost, n.
    pub q: DVector<f64>,
    /// Equality rows, n_eq × n.
    pub a_eq: DMatrix<f64>,
    /// Equality right-hand side, n_eq.
    pub b_eq: DVector<f64>,
    /// Two-sided inequality rows, n_in × n.
    pub c: DMatrix<f64>,
    /// Lower bounds of `C x` (−∞ for none), n_in.
    pub l: DVector<f64>,
    /// Upper bounds of `C x` (+∞ for none), n_in.
    pub u: DVector<f64>,
    /// Lower bounds of x (−∞ for none), n.
    pub x_lower: DVector<f64>,
    /// Upper bounds of x (+∞ for none), n.
    pub x_upper: DVector<f64>,
}

impl QpProblem {
    /// A problem with `n` variables, `n_eq` equality and `n_in` inequality rows, all zero and
    /// unbounded.
    pub fn new(n: usize, n_eq: usize, n_in: usize) -> QpProblem {
        QpProblem {
            p: DMatrix::zeros(n, n),
            q: DVector::zeros(n),
            a_eq: DMatrix::zeros(n_eq, n),
            b_eq: DVector::zeros(n_eq),
            c: DMatrix::zeros(n_in, n),
            l: DVector::from_element(n_in, f64::NEG_INFINITY),
            u: DVector::from_element(n_in, f64::INFINITY),
            x_lower: DVector::from_element(n, f64::NEG_INFINITY),
            x_upper: DVector::from_element(n, f64::INFINITY),
        }
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.q.len()
    }

    /// Zeroes the cost and the rows and removes every bound, keeping the sizes.
    pub fn clear(&mut self) {
        // On the slices: nalgebra's `fill` walks an element iterator, 10× slower than a
        // memset at the whole-body QP's size, twice a tick.
        for zeros in [
            self.p.as_mut_slice(),
            self.q.as_mut_slice(),
            self.a_eq.as_mut_slice(),
            self.b_eq.as_mut_slice(),
            self.c.as_mut_slice(),
        ] {
            zeros.fill(0.0);
        }
        self.l.as_mut_slice().fill(f64::NEG_INFINITY);
        self.u.as_mut_slice().fill(f64::INFINITY);
        self.x_lower.as_mut_slice().fill(f64::NEG_INFINITY);
        self.x_upper.as_mut_slice().fill(f64::INFINITY);
    }

    /// Sizes agree, the matrices and costs are finite, no bound is NaN and no lower bound
    /// exceeds its upper bound.
    pub fn is_well_formed(&self) -> bool {
        let n = self.n();
        let sizes = self.p.shape() == (n, n)
            && self.a_eq.ncols() == n
            && self.a_eq.nrows() == self.b_eq.len()
            && self.c.ncols() == n
            && self.c.nrows() == self.l.len()
            && self.c.nrows() == self.u.len()
            && self.x_lower.len() == n
            && self.x_upper.len() == n;
        // Without a short circuit, so that the check vectorizes (it runs on every solve).
        let finite = |m: &[f64]| m.iter().fold(true, |all, x| all & x.is_finite());
        let ordered = |lo: &DVector<f64>, hi: &DVector<f64>| {
            lo.iter().zip(hi.iter()).all(|(&a, &b)| {
                !a.is_nan() && !b.is_nan() && a <= b && a != f64::INFINITY && b != f64::NEG_INFINITY
            })
        };
        sizes
            && finite(self.p.as_slice())
            && finite(self.q.as_slice())
            && finite(self.a_eq.as_slice())
            && finite(self.b_eq.as_slice())
            && finite(self.c.as_slice())
            && ordered(&self.l, &self.u)
            && ordered(&self.x_lower, &self.x_upper)
    }
}

/// The outcome of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The minimizer when [`QpStatus::has_solution`]; otherwise unspecified (zeros).
    pub x: DVector<f64>,
    pub status: QpStatus,
    /// Objective `½ xᵀPx + qᵀx` at `x` (NaN without a solution).
    pub objective: f64,
    /// Solver iterations used.
    pub iterations: u32,
}

impl QpSolution {
    /// An unsolved solution for `n` variables.
    pub fn new(n: usize) -> QpSolution {
        QpSolution {
            x: DVector::zeros(n),
            status: QpStatus::Unsolved,
            objective: f64::NAN,
            iterations: 0,
        }
    }

    /// Clears the solution for a solve of `n` variables (resized only if `n` changed), so that
    /// a failed solve never leaves an earlier answer behind.
    pub(crate) fn clear_for(&mut self, n: usize) {
        if self.x.len() != n {
            self.x = DVector::zeros(n);
        }
        self.x.fill(0.0);
        self.objective = f64::NAN;
        self.iterations = 0;
    }
}

/// A QP solver: solves [`QpProblem`]s into a caller-owned [`QpSolution`], reusing its own
/// workspace between calls. Never panics; failure is a [`QpStatus`].
pub trait QpSolver {
    /// Solves `problem` into `solution` and returns `solution.status`.
    fn solve(&mut self, problem: &QpProblem, solution: &mut QpSolution) -> QpStatus;
}

/// Settings of [`ClarabelQp`], chosen for the controllers' QPs (tens of variables, tens to a
/// hundred constraint rows, one solve per 2–5 ms tick).
#[derive(Debug, Clone, PartialEq)]
pub struct ClarabelSettings {
    /// Absolute and relative duality-gap tolerance. Default 1e-8 (Clarabel's own): the IK
    /// holds the feet by equality rows in velocity units, and 1e-8 rad/s or m/s over a 5 ms
    /// tick is 5e-11 m, far below the 1e-6 m foot tolerance; looser tolerances save only one
    /// or two interior-point iterations on these sizes.
    pub tolerance_gap: f64,
    /// Primal and dual feasibility tolerance. Default 1e-8, for the same reason.
    pub tolerance_feasibility: f64,
    /// Iteration limit. Default 50: these QPs converge in 8–20 iterations; a solve that needs
    /// more is degenerate, and the limit bounds the worst-case tick (Clarabel's default, 200,
    /// is sized for hard conic problems).
    pub max_iterations: u32,
    /// Ruiz equilibration before solving. Default on: task weights (20 vs 1e-4
    /// regularization), Jacobian rows and identity bound rows differ by orders of magnitude.
    pub equilibrate: bool,
    /// Clarabel's direct KKT solver. Default `"qdldl"`: its built-in sparse LDLᵀ,
    /// single-threaded and deterministic (no thread pool, no BLAS), and at ~40 variables the
    /// alternatives' setup costs more than the factorization.
    pub direct_solve_method: String,
}

impl Default for ClarabelSettings {
    fn default() -> Self {
        ClarabelSettings {
            tolerance_gap: 1e-8,
            tolerance_feasibility: 1e-8,
            max_iterations: 50,
            equilibrate: true,
            direct_solve_method: "qdldl".to_string(),
        }
    }
}

impl ClarabelSettings {
    fn to_clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            max_iter: self.max_iterations,
            // No wall-clock limit: the outcome must not depend on the machine (determinism).
            time_limit: f64::INFINITY,
            verbose: false,
            tol_gap_abs: self.tolerance_gap,
            tol_gap_rel: self.tolerance_gap,
            tol_feas: self.tolerance_feasibility,
            equilibrate_enable: self.equilibrate,
            direct_solve_method: self.direct_solve_method.clone(),
            // The rows are assembled by `ClarabelQp` without infinite bounds already; presolve
            // would only rescan them.
            presolve_enable: false,
            max_threads: 1,
            ..DefaultSettings::default()
        }
    }
}

/// [`QpSolver`] backed by Clarabel's interior-point method.
///
/// The problem is written in Clarabel's conic form `A x + s = b`, `s ∈ K`: equality rows in
/// the zero cone, each finite inequality side (`C x ≤ u`, `−C x ≤ −l`, `x ≤ x_upper`,
/// `−x ≤ −x_lower`) as a row of the nonnegative cone. The CSC buffers are kept between solves,
/// so assembly allocates nothing once they have grown to the problem's size; Clarabel itself
/// copies the data and allocates its KKT workspace in every `DefaultSolver::new`, which its
/// API offers no way around for a changing set of active rows.
#[derive(Debug)]
pub struct ClarabelQp {
    settings: ClarabelSettings,
    clarabel_settings: DefaultSettings<f64>,
    p_csc: CscMatrix<f64>,
    a_csc: CscMatrix<f64>,
    b: Vec<f64>,
    /// Where each row of the conic A comes from, with its sign; see `assemble`.
    rows: Vec<RowSource>,
    q: Vec<f64>,
}

#[derive(Debug, Clone, Copy)]
enum RowSource {
    Equality(usize),
    Inequality(usize, f64),
    Bound(usize, f64),
}

impl Default for ClarabelQp {
    fn default() -> Self {
        ClarabelQp::new(ClarabelSettings::default())
    }
}

impl ClarabelQp {
    pub fn new(settings: ClarabelSettings) -> ClarabelQp {
        let clarabel_settings = settings.to_clarabel();
        ClarabelQp {
            settings,
            clarabel_settings,
            p_csc: CscMatrix::zeros((0, 0)),
            a_csc: CscMatrix::zeros((0, 0)),
            b: Vec::new(),
            rows: Vec::new(),
            q: Vec::new(),
        }
    }

    pub fn settings(&self) -> &ClarabelSettings {
        &self.settings
    }

    /// Fills the CSC buffers from `problem`; returns the number of zero-cone rows.
    fn assemble(&mut self, problem: &QpProblem) -> usize {
        let n = problem.n();
        // Upper triangle of P, column by column.
        let p = &mut self.p_csc;
        empty_csc(p, n, n);
        for j in 0..n {
            for i in 0..=j {
                let value = problem.p[(i, j)];
                if value != 0.0 {
                    p.rowval.push(i);
                    p.nzval.push(value);
                }
            }
            p.colptr.push(p.rowval.len());
        }

        // Rows of the conic A: equalities first (zero cone), then every finite inequality side.
        self.rows.clear();
        self.b.clear();
        for i in 0..problem.a_eq.nrows() {
            self.rows.push(RowSource::Equality(i));
            self.b.push(problem.b_eq[i]);
        }
        let n_eq = self.rows.len();
        // Each finite side of a two-sided row `l ≤ r ≤ u` is one row: `r ≤ u` and `−r ≤ −l`.
        let mut two_sided = |source: fn(usize, f64) -> RowSource, i: usize, l: f64, u: f64| {
            for (sign, bound) in [(1.0, u), (-1.0, l)] {
                if bound.is_finite() {
                    self.rows.push(source(i, sign));
                    self.b.push(sign * bound);
                }
            }
        };
        for i in 0..problem.c.nrows() {
            two_sided(RowSource::Inequality, i, problem.l[i], problem.u[i]);
        }
        for i in 0..n {
            two_sided(RowSource::Bound, i, problem.x_lower[i], problem.x_upper[i]);
        }
        let a = &mut self.a_csc;
        empty_csc(a, self.rows.len(), n);
        for j in 0..n {
            for (r, source) in self.rows.iter().enumerate() {
                let value = match *source {
                    RowSource::Equality(i) => problem.a_eq[(i, j)],
                    RowSource::Inequality(i, sign) => sign * problem.c[(i, j)],
                    RowSource::Bound(i, sign) => {
                        if i == j {
                            sign
                        } else {
                            0.0
                        }
                    }
                };
                if value != 0.0 {
                    a.rowval.push(r);
                    a.nzval.push(value);
                }
            }
            a.colptr.push(a.rowval.len());
        }
        self.q.clear();
        self.q.extend(problem.q.iter());
        n_eq
    }
}

impl QpSolver for ClarabelQp {
    fn solve(&mut self, problem: &QpProblem, solution: &mut QpSolution) -> QpStatus {
        let n = problem.n();
        solution.clear_for(n);
        if !problem.is_well_formed() {
            solution.status = QpStatus::InvalidProblem;
            return solution.status;
        }
        let n_eq = self.assemble(problem);
        let n_rows = self.rows.len();
        let all_cones = [ZeroConeT(n_eq), NonnegativeConeT(n_rows - n_eq)];
        // Only non-empty cones are passed.
        let cones: &[SupportedConeT<f64>] = match (n_eq > 0, n_rows > n_eq) {
            (true, true) => &all_cones,
            (true, false) => &all_cones[..1],
            (false, true) => &all_cones[1..],
            (false, false) => &[],
        };
        let solver = DefaultSolver::new(
            &self.p_csc,
            &self.q,
            &self.a_csc,
            &self.b,
            cones,
            self.clarabel_settings.clone(),
        );
        let mut solver = match solver {
            Ok(solver) => solver,
            Err(_) => {
                solution.status = QpStatus::InvalidProblem;
                return solution.status;
            }
        };
        solver.solve();
        let result = &solver.solution;
        solution.iterations = result.iterations;
        solution.status = match result.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpStatus::Unbounded
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::MaxIterations,
            SolverStatus::NumericalError
            | SolverStatus::InsufficientProgress
            | SolverStatus::CallbackTerminated
            | SolverStatus::Unsolved => QpStatus::NumericalError,
        };
        if solution.status.has_solution() {
            solution.x.copy_from_slice(&result.x);
            solution.objective = result.obj_val;
        }
        solution.status
    }
}

/// Makes `m` an empty `rows × cols` CSC matrix, keeping its buffers' capacity.
fn empty_csc(m: &mut CscMatrix<f64>, rows: usize, cols: usize) {
    m.m = rows;
    m.n = cols;
    m.colptr.clear();
    m.rowval.clear();
    m.nzval.clear();
    m.colptr.push(0);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assembled_rows_skip_infinite_bounds() {
        let mut problem = QpProblem::new(2, 1, 1);
        problem.p.fill_with_identity();
        problem.a_eq[(0, 0)] = 1.0;
        problem.c[(0, 1)] = 2.0;
        problem.u[0] = 3.0;
        problem.x_lower[1] = -1.0;
        let mut qp = ClarabelQp::default();
        let n_eq = qp.assemble(&problem);
        assert_eq!(n_eq, 1);
        // equality, C x ≤ u, −x₁ ≤ 1.
        assert_eq!(qp.b, vec![0.0, 3.0, 1.0]);
        assert_eq!(qp.a_csc.m, 3);
        assert_eq!(qp.p_csc.nzval, vec![1.0, 1.0]);
    }
}
