//! A dense, warm-started active-set solver for the strictly convex QPs of the controllers,
//! behind the [`QpSolver`] interface (DESIGN §6.2), as IHMC's controller core solves its QPs.
//! Its parts: the factorization updates (`factorization.rs`: Householder and Givens), the
//! warm fast path (`warm.rs`), the equalities' factorization kept for a solve's second pass
//! (`equality_start.rs`); its dense kernels (skyline Cholesky included) are `control/dense.rs`.
//!
//! # Algorithm
//!
//! The dual method of Goldfarb & Idnani ("A numerically stable dual method for solving
//! strictly convex quadratic programs", Math. Programming 27, 1983). Every constraint is
//! written as a one-sided row `nᵀx ≥ b` (an equality is a row that is always active):
//! `l ≤ cᵢx` is `(cᵢ, lᵢ)`, `cᵢx ≤ u` is `(−cᵢ, −uᵢ)`, and bounds are `(±eᵢ, ±x_boundᵢ)`.
//! The rows are never copied into a doubled matrix: a [`Constraint`] names a row and a side,
//! and its normal is read from the problem (a bound's normal is a column of the identity,
//! so `Jᵀeᵢ` is a row of `J`, O(n) instead of O(n²)).
//!
//! With `P = UᵀU` (Cholesky; `U` upper triangular) and the active normals `N` (n × q), the
//! solver keeps `J = U⁻¹ Q` and the upper-triangular `R` (q × q) such that `U⁻ᵀN = Q [R; 0]`,
//! `Q` orthogonal. Then `J₁ = J[:, ..q]`, `J₂ = J[:, q..]` give the primal step direction
//! `z = J₂J₂ᵀ n` (the step that moves `nᵀx` and keeps every active row) and the dual
//! direction `r = R⁻¹J₁ᵀn`. Adding a row appends a column to `R` and reflects `J₂` by one
//! Householder reflection; dropping one removes a column of `R` and restores its triangle by
//! Givens rotations: O(n²) per change, never a refactorization, and orthogonal updates only (the
//! numerical stability the method is named for).
//!
//! A solve starts at the unconstrained minimizer `x₀ = −P⁻¹q`, puts the equalities in the
//! active set, and then repeats: pick the most violated row (violation divided by the row's
//! norm), step along `z` while the multipliers of the active inequality rows stay ≥ 0 (a
//! *partial* step drops the row whose multiplier reaches zero; a *full* step makes the chosen
//! row active). No phase 1: infeasibility shows as a violated row with `z = 0` and no
//! active inequality that can be dropped (the problem's dual is then unbounded).
//!
//! Invariants between iterations: `x` minimizes the objective subject to the active rows held
//! as equalities, every active inequality multiplier is ≥ 0 (dual feasibility), and the active
//! normals are linearly independent (so at most n rows are active).
//!
//! # Warm start
//!
//! After a solve, the active inequality rows are remembered. The next solve first tries them
//! as the answer ([`SolveStart::RememberedSetDirect`]): the active bounds' variables are fixed,
//! and the QP with the equalities and the remembered rows held as equalities is solved directly
//! on the free variables (Cholesky of `P_FF`, then of the Schur complement `A_F P_FF⁻¹ A_Fᵀ`;
//! a Schur pivot ≤ 1e-12 of its diagonal means a degenerate set, e.g. a redundant equality,
//! and the path is abandoned). The point
//! is accepted when it is the optimum — every inequality multiplier ≥ 0, bound multipliers
//! from the stationarity residual on the fixed variables ≥ 0, no other row violated — which on
//! consecutive controller ticks is the common case, at the cost of a factorization of the free
//! block only. Otherwise ([`SolveStart::RememberedSetIterated`]) the solve puts the
//! equalities and then those rows (those still linearly independent and finite) into the
//! factorization, computes the minimizer on that set directly,
//! `x = x₀ + J₁R⁻ᵀ(b_A − Nᵀx₀)` with multipliers `R⁻¹R⁻ᵀ(b_A − Nᵀx₀)`, and drops the row of
//! most negative multiplier until all are ≥ 0. That point satisfies the invariants above, so
//! the dual iterations continue from it. If a warm-started solve ends in
//! anything but [`QpStatus::Solved`], the solve is repeated cold, so the reported status never
//! depends on the history.
//!
//! [`QpSolution::iterations`] counts active-set changes of the dual iterations (adds, drops,
//! and drops of remembered rows); putting the equalities and remembered rows into the
//! factorization is not counted, so a direct warm solve reports 0.
//!
//! # Tolerances (see [`ActiveSetSettings`])
//!
//! - A row is violated when `(b − nᵀx)/‖n‖ > 1e-9`: the point is the exact minimizer on its
//!   active set, so this is the only tolerance on the result; it is 10× below Clarabel's
//!   feasibility tolerance in [`crate::control::ClarabelQp`] and far above the rounding of `nᵀx`
//!   for the controllers' magnitudes.
//! - A new row is linearly dependent on the active ones when the part of `Jᵀn` outside the
//!   active columns has norm ≤ 1e-10 ‖Jᵀn‖ (exactly 0 in exact arithmetic; rounding leaves
//!   ~1e-16 times the conditioning).
//! - `P` must be positive definite: a Cholesky pivot ≤ 1e-14 · max(1, max Pᵢᵢ) reports
//!   [`QpStatus::NumericalError`] (use [`crate::control::ClarabelQp`] for semidefinite
//!   problems). No regularization is added by default: the IK and whole-body QPs carry their
//!   own (IK `regularization`, WBC q̈ and ρ weights), and a silent one would change their
//!   solutions. [`ActiveSetSettings::regularization`] adds `δ I` for callers who want it.
//!
//! # Cost
//!
//! A warm solve whose remembered set is right: the Cholesky of the free block (n_f³/3), the
//! Schur complement of the m active rows (m·n_f² + m³/3) and one O(n·n_in) scan of the other
//! rows. Otherwise: the Cholesky of P (n³/3) and `U⁻¹` (n³/6), plus O(n²) per active-set
//! change and O(n·n_in) per iteration to find the most violated row. Measured figures:
//! results/bench.md (IK tick, WBC tick).
//!
//! Two savings keep every result bit for bit (the tests compare them with the plain
//! computation):
//!
//! - The Cholesky factorizations and solves form only the products inside `P`'s skyline (the
//!   first non-zero row of each column; `dense.rs`): the whole-body QP's ρ block is diagonal,
//!   so 32 of its 69 columns cost nothing. The dot products start at a multiple of four, so
//!   each product lands in the partial sum it would have had.
//! - A cold start that tries the remembered rows first and fails starts its second pass from
//!   the factorization with the equalities in it that the first pass saved
//!   (`equality_start.rs`), instead of adding every equality again.
//!
//! Workspace is sized on the first solve of a (n, n_eq, n_in) and reused: no allocation per
//! solve after that. A size change resizes the buffers in place (no allocation once the
//! largest size has been seen) and forgets the warm start.

mod equality_start;
mod factorization;
mod warm;

use equality_start::EqualityStart;

use crate::control::dense::{
    axpy, back_substitute, dot, norm, objective, skyline_cholesky, skyline_of,
};

use crate::control::qp::{QpProblem, QpSolution, QpSolver, QpStatus};

/// Settings of [`ActiveSetQp`]; the defaults and their reasons are in the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveSetSettings {
    /// Start from the previous solve's active set. Default on.
    pub warm_start: bool,
    /// Limit on active-set changes per solve (each add or drop counts one). Default 1000: the
    /// controllers' QPs need tens; the limit bounds the worst-case tick if degeneracy cycles.
    pub max_iterations: u32,
    /// Largest accepted violation of a row, in units of `x` along the row's unit normal.
    /// Default 1e-9.
    pub feasibility_tolerance: f64,
    /// Relative size below which a row counts as linearly dependent on the active rows.
    /// Default 1e-10.
    pub dependence_tolerance: f64,
    /// Added to the diagonal of `P` before the factorization. Default 0.
    pub regularization: f64,
}

impl Default for ActiveSetSettings {
    fn default() -> Self {
        ActiveSetSettings {
            warm_start: true,
            max_iterations: 1000,
            feasibility_tolerance: 1e-9,
            dependence_tolerance: 1e-10,
            regularization: 0.0,
        }
    }
}

/// How the last solve started (see the module docs, "Warm start").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolveStart {
    /// From the unconstrained minimizer and the equalities (no usable previous solve).
    Cold,
    /// The previous active set was the answer: solved directly on it, no iteration.
    RememberedSetDirect,
    /// From the previous active set, then dual iterations (and, had they failed, cold).
    RememberedSetIterated,
}

/// One side of one row of a [`QpProblem`], as a constraint `nᵀx ≥ b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Constraint {
    /// Equality row `i` (always active).
    Equality(usize),
    /// Inequality row `i`: `C x ≥ l` (`upper == false`) or `C x ≤ u` (`upper == true`).
    Row { index: usize, upper: bool },
    /// Variable bound: `x ≥ x_lower` or `x ≤ x_upper`.
    Bound { index: usize, upper: bool },
}

/// The dense Goldfarb–Idnani solver with its workspace; see the module docs.
#[derive(Debug, Clone)]
pub struct ActiveSetQp {
    settings: ActiveSetSettings,
    n: usize,
    n_eq: usize,
    n_in: usize,
    /// `U⁻¹`, n × n column-major, kept for a cold restart.
    j0: Vec<f64>,
    /// `J = U⁻¹Q`, n × n column-major.
    j: Vec<f64>,
    /// `R`, n × n column-major; its leading q × q upper triangle is used.
    r: Vec<f64>,
    /// Unconstrained minimizer.
    x0: Vec<f64>,
    x: Vec<f64>,
    /// `Jᵀn`, the primal direction and the dual direction (length ≤ q used).
    d: Vec<f64>,
    z: Vec<f64>,
    dual_step: Vec<f64>,
    work: Vec<f64>,
    /// Equality and inequality rows transposed (each row contiguous) and their norms.
    a_eq_rows: Vec<f64>,
    c_rows: Vec<f64>,
    eq_norms: Vec<f64>,
    c_norms: Vec<f64>,
    /// Whether a side of each row / bound is active.
    row_active: Vec<bool>,
    bound_active: Vec<bool>,
    active: Vec<Constraint>,
    multipliers: Vec<f64>,
    redundant_equalities: Vec<usize>,
    warm: Vec<Constraint>,
    /// Whether `warm` holds the active set of a solved problem of this size.
    warm_valid: bool,
    last_start: SolveStart,
    /// Fast-path workspace: free variables, Cholesky factor of P_FF (stride n), the active rows
    /// restricted to the free variables (stride n), `P_FF⁻¹` times them (stride n), their
    /// Schur complement (stride n_eq + n) and its right-hand side.
    free: Vec<usize>,
    free_factor: Vec<f64>,
    free_rows: Vec<f64>,
    free_solves: Vec<f64>,
    schur: Vec<f64>,
    schur_rhs: Vec<f64>,
    /// The skyline of `P` and of `P_FF` (first non-zero row of each column's upper part).
    skyline: Vec<usize>,
    free_skyline: Vec<usize>,
    equality_start: EqualityStart,
}

impl Default for ActiveSetQp {
    fn default() -> Self {
        ActiveSetQp::new(ActiveSetSettings::default())
    }
}

enum Outcome {
    Solved,
    Infeasible,
    MaxIterations,
}

impl ActiveSetQp {
    pub fn new(settings: ActiveSetSettings) -> ActiveSetQp {
        ActiveSetQp {
            settings,
            n: usize::MAX,
            n_eq: 0,
            n_in: 0,
            j0: Vec::new(),
            j: Vec::new(),
            r: Vec::new(),
            x0: Vec::new(),
            x: Vec::new(),
            d: Vec::new(),
            z: Vec::new(),
            dual_step: Vec::new(),
            work: Vec::new(),
            a_eq_rows: Vec::new(),
            c_rows: Vec::new(),
            eq_norms: Vec::new(),
            c_norms: Vec::new(),
            row_active: Vec::new(),
            bound_active: Vec::new(),
            active: Vec::new(),
            multipliers: Vec::new(),
            redundant_equalities: Vec::new(),
            warm: Vec::new(),
            warm_valid: false,
            last_start: SolveStart::Cold,
            free: Vec::new(),
            free_factor: Vec::new(),
            free_rows: Vec::new(),
            free_solves: Vec::new(),
            schur: Vec::new(),
            schur_rhs: Vec::new(),
            skyline: Vec::new(),
            free_skyline: Vec::new(),
            equality_start: EqualityStart::default(),
        }
    }

    /// A solver with its workspace already sized for `(n, n_eq, n_in)`.
    pub fn with_capacity(
        settings: ActiveSetSettings,
        n: usize,
        n_eq: usize,
        n_in: usize,
    ) -> ActiveSetQp {
        let mut solver = ActiveSetQp::new(settings);
        solver.ensure_workspace(n, n_eq, n_in);
        solver
    }

    pub fn settings(&self) -> &ActiveSetSettings {
        &self.settings
    }

    /// The active set of the last solve (equalities first), with one multiplier per entry
    /// (`P x + q = Σ λᵢ nᵢ`, λ ≥ 0 for inequalities, normals as in [`Constraint`]). Empty
    /// after a solve that did not end [`QpStatus::Solved`].
    pub fn active_set(&self) -> (&[Constraint], &[f64]) {
        (&self.active, &self.multipliers)
    }

    /// How the last solve started.
    pub fn last_start(&self) -> SolveStart {
        self.last_start
    }

    /// Forgets the remembered active set: the next solve starts cold.
    pub fn forget_warm_start(&mut self) {
        self.warm.clear();
        self.warm_valid = false;
    }

    fn ensure_workspace(&mut self, n: usize, n_eq: usize, n_in: usize) {
        if (self.n, self.n_eq, self.n_in) == (n, n_eq, n_in) {
            return;
        }
        if (self.n, self.n_eq) != (n, n_eq) {
            self.equality_start.resize(n, n_eq);
        }
        self.n = n;
        self.n_eq = n_eq;
        self.n_in = n_in;
        // Resized in place: a problem that alternates between sizes (the whole-body QP with
        // and without its torque rows) reuses the largest buffers instead of allocating.
        fn zeroed<T: Clone>(buffer: &mut Vec<T>, len: usize, zero: T) {
            buffer.clear();
            buffer.resize(len, zero);
        }
        fn emptied<T>(buffer: &mut Vec<T>, capacity: usize) {
            buffer.clear();
            buffer.reserve(capacity);
        }
        let m = n_eq + n;
        for (buffer, len) in [
            (&mut self.j0, n * n),
            (&mut self.j, n * n),
            (&mut self.r, n * n),
            (&mut self.x0, n),
            (&mut self.x, n),
            (&mut self.d, n),
            (&mut self.z, n),
            (&mut self.dual_step, n),
            (&mut self.work, n.max(n_eq + n)),
            (&mut self.a_eq_rows, n * n_eq),
            (&mut self.c_rows, n * n_in),
            (&mut self.eq_norms, n_eq),
            (&mut self.c_norms, n_in),
            (&mut self.free_factor, n * n),
            (&mut self.free_rows, m * n),
            (&mut self.free_solves, m * n),
            (&mut self.schur, m * m),
            (&mut self.schur_rhs, m),
        ] {
            zeroed(buffer, len, 0.0);
        }
        zeroed(&mut self.row_active, n_in, false);
        zeroed(&mut self.bound_active, n, false);
        zeroed(&mut self.skyline, n, 0);
        emptied(&mut self.active, n);
        emptied(&mut self.multipliers, n);
        emptied(&mut self.redundant_equalities, n_eq);
        emptied(&mut self.warm, n);
        emptied(&mut self.free, n);
        emptied(&mut self.free_skyline, n);
        self.warm_valid = false;
    }

    /// Copies the rows transposed (each row contiguous) and their norms.
    fn copy_rows(&mut self, problem: &QpProblem) {
        let (n, n_eq, n_in) = (self.n, self.n_eq, self.n_in);
        for i in 0..n_eq {
            let row = &mut self.a_eq_rows[i * n..(i + 1) * n];
            for (k, value) in row.iter_mut().enumerate() {
                *value = problem.a_eq[(i, k)];
            }
            self.eq_norms[i] = norm(row);
        }
        for i in 0..n_in {
            let row = &mut self.c_rows[i * n..(i + 1) * n];
            for (k, value) in row.iter_mut().enumerate() {
                *value = problem.c[(i, k)];
            }
            self.c_norms[i] = norm(row);
        }
    }

    /// Factors `P` and forms `U⁻¹`. False when `P` is not positive definite.
    fn factor(&mut self, problem: &QpProblem) -> bool {
        let n = self.n;
        // Cholesky P = UᵀU from the upper triangle over its skyline (the ρ block of the
        // whole-body QP is diagonal), U into `r` temporarily.
        let max_diagonal = (0..n).map(|i| problem.p[(i, i)]).fold(1.0f64, f64::max);
        let entry = |row: usize, col: usize| problem.p[(row, col)];
        skyline_of(entry, &mut self.skyline);
        let u = &mut self.r;
        if !skyline_cholesky(
            entry,
            &self.skyline,
            self.settings.regularization,
            1e-14 * max_diagonal,
            n,
            u,
        ) {
            return false;
        }
        for col in 0..n {
            u[col * n + col + 1..(col + 1) * n].fill(0.0);
        }
        // U⁻¹ column by column (back substitution, column oriented). A zero factor, or an
        // entry of U above its skyline, adds a zero product: skipped, the same bits.
        let j0 = &mut self.j0;
        j0.fill(0.0);
        for col in 0..n {
            let column = &mut j0[col * n..(col + 1) * n];
            column[col] = 1.0;
            for k in (0..=col).rev() {
                column[k] /= u[k + k * n];
                let factor = column[k];
                if factor == 0.0 {
                    continue;
                }
                for i in self.skyline[k]..k {
                    column[i] -= factor * u[i + k * n];
                }
            }
        }
        true
    }

    /// The unconstrained minimizer `x₀ = −U⁻¹U⁻ᵀq` from `U⁻¹` in `j0`.
    fn unconstrained_minimizer(&mut self, problem: &QpProblem) {
        let (n, j0) = (self.n, &self.j0);
        for k in 0..n {
            self.work[k] = dot(&j0[k * n..(k + 1) * n], problem.q.as_slice());
        }
        self.x0.fill(0.0);
        for k in 0..n {
            axpy(-self.work[k], &j0[k * n..(k + 1) * n], &mut self.x0);
        }
    }

    /// `(nᵀx − b)` for `constraint` at `x` and the norm of its normal.
    fn slack(&self, problem: &QpProblem, constraint: Constraint, x: &[f64]) -> (f64, f64) {
        let n = self.n;
        match constraint {
            Constraint::Equality(i) => (
                dot(&self.a_eq_rows[i * n..(i + 1) * n], x) - problem.b_eq[i],
                self.eq_norms[i],
            ),
            Constraint::Row { index, upper } => {
                let value = dot(&self.c_rows[index * n..(index + 1) * n], x);
                if upper {
                    (problem.u[index] - value, self.c_norms[index])
                } else {
                    (value - problem.l[index], self.c_norms[index])
                }
            }
            Constraint::Bound { index, upper } => {
                if upper {
                    (problem.x_upper[index] - x[index], 1.0)
                } else {
                    (x[index] - problem.x_lower[index], 1.0)
                }
            }
        }
    }

    /// One solve from the equalities alone (`warm == false`) or from the equalities plus the
    /// remembered rows; `iterations` counts active-set changes.
    fn run(&mut self, problem: &QpProblem, warm: bool, iterations: &mut u32) -> Outcome {
        let n = self.n;
        self.row_active.fill(false);
        self.bound_active.fill(false);
        let dependence = self.settings.dependence_tolerance;
        let dependence_squared = dependence * dependence;

        if !self.restore_equalities() {
            self.j.copy_from_slice(&self.j0);
            self.active.clear();
            self.multipliers.clear();
            self.redundant_equalities.clear();
            for i in 0..self.n_eq {
                let constraint = Constraint::Equality(i);
                let total = self.compute_d(constraint);
                if self.outside_norm_squared() <= dependence_squared * total || total == 0.0 {
                    self.redundant_equalities.push(i);
                } else {
                    self.append_to_factorization(constraint, 0.0);
                }
            }
            if warm {
                // A second pass from the equalities alone may follow.
                self.save_equalities();
            }
        }
        if warm {
            for w in 0..self.warm.len() {
                let constraint = self.warm[w];
                let finite = match constraint {
                    Constraint::Equality(_) => false,
                    Constraint::Row { index, upper } => {
                        index < self.n_in
                            && !self.row_active[index]
                            && if upper {
                                problem.u[index]
                            } else {
                                problem.l[index]
                            }
                            .is_finite()
                    }
                    Constraint::Bound { index, upper } => {
                        index < n
                            && !self.bound_active[index]
                            && if upper {
                                problem.x_upper[index]
                            } else {
                                problem.x_lower[index]
                            }
                            .is_finite()
                    }
                };
                if !finite || self.active.len() == n {
                    continue;
                }
                let total = self.compute_d(constraint);
                if self.outside_norm_squared() > dependence_squared * total && total > 0.0 {
                    self.append_to_factorization(constraint, 0.0);
                }
            }
        }
        self.minimize_on_active_set(problem);
        if warm {
            // Drop the remembered rows that pull the wrong way, most negative first.
            loop {
                let mut most_negative: Option<(usize, f64)> = None;
                for (k, &lambda) in self.multipliers.iter().enumerate() {
                    let is_equality = matches!(self.active[k], Constraint::Equality(_));
                    if !is_equality && lambda < most_negative.map_or(0.0, |(_, m)| m) {
                        most_negative = Some((k, lambda));
                    }
                }
                let Some((k, _)) = most_negative else {
                    break;
                };
                self.drop_from_factorization(k);
                self.minimize_on_active_set(problem);
                *iterations += 1;
            }
        }
        // A dependent equality is a combination of the independent ones, so its residual is
        // the same at every point satisfying them.
        let tolerance = self.settings.feasibility_tolerance;
        for k in 0..self.redundant_equalities.len() {
            let i = self.redundant_equalities[k];
            let (slack, norm) = self.slack(problem, Constraint::Equality(i), &self.x);
            let residual = if norm > 0.0 { slack / norm } else { slack };
            if residual.abs() > tolerance {
                return Outcome::Infeasible;
            }
        }

        loop {
            if *iterations >= self.settings.max_iterations {
                return Outcome::MaxIterations;
            }
            let Some((constraint, mut slack)) = self.most_violated(problem) else {
                return Outcome::Solved;
            };
            let mut added_multiplier = 0.0;
            loop {
                if *iterations >= self.settings.max_iterations {
                    return Outcome::MaxIterations;
                }
                *iterations += 1;
                let total = self.compute_d(constraint);
                let q = self.active.len();
                let outside = self.outside_norm_squared();
                let dependent = outside <= dependence_squared * total || total == 0.0;
                // Dual direction r = R⁻¹ d[..q].
                self.dual_step[..q].copy_from_slice(&self.d[..q]);
                back_substitute(&self.r, n, q, &mut self.dual_step[..q]);
                let r_max = self.dual_step[..q]
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                // Partial step: the largest step keeping the inequality multipliers ≥ 0.
                let mut partial: Option<(usize, f64)> = None;
                for k in 0..q {
                    if matches!(self.active[k], Constraint::Equality(_)) {
                        continue;
                    }
                    let rk = self.dual_step[k];
                    if rk > f64::EPSILON * r_max {
                        let step = self.multipliers[k].max(0.0) / rk;
                        if partial.is_none_or(|(_, best)| step < best) {
                            partial = Some((k, step));
                        }
                    }
                }
                // Full step: makes the row active (zero when rounding in a partial step has
                // already satisfied it).
                let full = (!dependent).then(|| (-slack).max(0.0) / outside);
                let take_full = match (full, partial) {
                    (Some(full), Some((_, t))) => full <= t,
                    (Some(_), None) => true,
                    (None, _) => false,
                };
                if let (true, Some(full)) = (take_full, full) {
                    self.step_primal(full, q);
                    self.step_dual(full, q);
                    added_multiplier += full;
                    self.append_to_factorization(constraint, added_multiplier);
                    break;
                }
                let Some((k, t)) = partial else {
                    // The row cannot be moved (z = 0) and no multiplier limits the dual
                    // step: the dual is unbounded, the primal infeasible.
                    return Outcome::Infeasible;
                };
                if full.is_some() {
                    self.step_primal(t, q);
                }
                self.step_dual(t, q);
                added_multiplier += t;
                self.multipliers[k] = 0.0;
                self.drop_from_factorization(k);
                slack = self.slack(problem, constraint, &self.x).0;
            }
        }
    }

    /// `x += t z` with `z = J₂ d[q..]`.
    fn step_primal(&mut self, t: f64, q: usize) {
        let n = self.n;
        self.z.fill(0.0);
        for k in q..n {
            axpy(self.d[k], &self.j[k * n..(k + 1) * n], &mut self.z);
        }
        axpy(t, &self.z, &mut self.x);
    }

    /// `λ_A −= t r`.
    fn step_dual(&mut self, t: f64, q: usize) {
        for k in 0..q {
            self.multipliers[k] -= t * self.dual_step[k];
        }
    }
}

impl QpSolver for ActiveSetQp {
    fn solve(&mut self, problem: &QpProblem, solution: &mut QpSolution) -> QpStatus {
        let n = problem.n();
        solution.clear_for(n);
        if !problem.is_well_formed() || !self.settings.regularization.is_finite() {
            solution.status = QpStatus::InvalidProblem;
            return solution.status;
        }
        self.ensure_workspace(n, problem.a_eq.nrows(), problem.c.nrows());
        self.copy_rows(problem);
        let mut iterations = 0;
        let fast =
            self.settings.warm_start && self.warm_valid && self.solve_on_remembered_set(problem);
        self.last_start = SolveStart::RememberedSetDirect;
        let outcome = if fast {
            Outcome::Solved
        } else {
            self.last_start = SolveStart::Cold;
            self.forget_equality_start();
            if !self.factor(problem) {
                self.active.clear();
                self.multipliers.clear();
                self.forget_warm_start();
                solution.status = QpStatus::NumericalError;
                return solution.status;
            }
            self.unconstrained_minimizer(problem);
            let warm = self.settings.warm_start && !self.warm.is_empty();
            if warm {
                self.last_start = SolveStart::RememberedSetIterated;
            }
            let mut outcome = self.run(problem, warm, &mut iterations);
            if warm && !matches!(outcome, Outcome::Solved) {
                outcome = self.run(problem, false, &mut iterations);
            }
            outcome
        };
        solution.iterations = iterations;
        solution.status = match outcome {
            Outcome::Solved => QpStatus::Solved,
            Outcome::Infeasible => QpStatus::Infeasible,
            Outcome::MaxIterations => QpStatus::MaxIterations,
        };
        self.forget_warm_start();
        if solution.status == QpStatus::Solved {
            if !self.x.iter().all(|v| v.is_finite()) {
                solution.status = QpStatus::NumericalError;
                self.active.clear();
                self.multipliers.clear();
                return solution.status;
            }
            self.warm_valid = true;
            solution.x.copy_from_slice(&self.x);
            solution.objective = objective(problem, &self.x);
            for &constraint in &self.active {
                if !matches!(constraint, Constraint::Equality(_)) {
                    self.warm.push(constraint);
                }
            }
        } else {
            self.active.clear();
            self.multipliers.clear();
        }
        solution.status
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn factorization_updates_keep_j_transpose_n_triangular() {
        // After adding rows and dropping one, Jᵀ N must equal [R; 0] for the active normals.
        let n = 4;
        let mut problem = QpProblem::new(n, 0, 3);
        problem.p = DMatrix::from_fn(n, n, |i, j| if i == j { 2.0 + i as f64 } else { 0.3 });
        problem.c = DMatrix::from_fn(3, n, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let mut solver = ActiveSetQp::default();
        solver.ensure_workspace(n, 0, 3);
        solver.copy_rows(&problem);
        assert!(solver.factor(&problem));
        solver.j.copy_from_slice(&solver.j0);
        for i in 0..3 {
            let constraint = Constraint::Row {
                index: i,
                upper: false,
            };
            solver.compute_d(constraint);
            solver.append_to_factorization(constraint, 0.0);
        }
        solver.drop_from_factorization(0);
        let check = |solver: &mut ActiveSetQp| {
            let q = solver.active.len();
            for (k, &constraint) in solver.active.clone().iter().enumerate() {
                solver.compute_d(constraint);
                assert!(k < q);
                for i in 0..n {
                    let expected = if i <= k { solver.r[i + k * n] } else { 0.0 };
                    assert!((solver.d[i] - expected).abs() < 1e-12, "{i} {k}");
                }
            }
        };
        check(&mut solver);
    }
}
