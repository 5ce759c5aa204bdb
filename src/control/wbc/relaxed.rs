//! The whole-body QP without its torque rows and q̈ bounds (the relaxed QP of
//! [`super::WbcSettings::lazy_constraints`]), solved on its structure rather than as a general
//! QP:
//!
//! ```text
//! minimize   ½ q̈ᵀ P_q q̈ + q_qᵀ q̈ + Σᵢ (½ dᵢ ρᵢ² + q_ρ,ᵢ ρᵢ)
//! subject to A_q q̈ + A_ρ ρ = b        (n_eq rows; A_ρ is zero below its first `coupled` rows)
//!            ρ ≥ ρ_min
//! ```
//!
//! The tasks and the momentum rate are written in q̈ alone and ρ carries only its
//! regularization, so the Hessian is block diagonal with a diagonal ρ block, and only the
//! floating-base rows of the equalities see ρ (the foot rows are kinematic). Eliminating q̈ and
//! the free ρ leaves the multipliers λ of the equality rows (aᵢ is column i of A_ρ):
//!
//! ```text
//! (S_q + Σ_{i free} aᵢaᵢᵀ/dᵢ) λ = −b − A_q P_q⁻¹ q_q − Σ_{i free} aᵢ q_ρ,ᵢ/dᵢ + Σ_{i at bound} aᵢ ρ_min,ᵢ
//! q̈ = −P_q⁻¹ (q_q + A_qᵀ λ),   ρᵢ = −(q_ρ,ᵢ + aᵢᵀλ)/dᵢ when free, ρ_min,ᵢ at its bound
//! ```
//!
//! with `S_q = A_q P_q⁻¹ A_qᵀ`, formed once a tick from the Cholesky factor of P_q (37 × 37 for
//! nadia). Which ρ sit at their bound changes only the `coupled` × `coupled` corner of that
//! n_eq × n_eq system, and the right-hand side's other rows not at all, so the uncoupled rows
//! (the feet's 12) are eliminated once a tick too, through the Cholesky factor of their block:
//! a working set then costs a 6 × 6 Cholesky, instead of a factorization of the 69-variable
//! problem.
//!
//! The working set comes from the primal active-set method on ρ (Nocedal & Wright, *Numerical
//! Optimization*, 2nd ed., Algorithm 16.3): with the equalities eliminated the only constraints
//! are the bounds, every ρ ≥ ρ_min is feasible, and a solve starts from the previous solve's set
//! (its face's minimizer, clamped to the bounds). Each step solves the current face, moves
//! toward its minimizer until a bound blocks (that ρ joins the set), or, at the face's
//! minimizer, drops the bound of most negative multiplier `μᵢ = dᵢρ_min,ᵢ + q_ρ,ᵢ + aᵢᵀλ`. The
//! objective is strictly convex, so the end is its unique minimizer: the point
//! [`crate::control::ActiveSetQp`] finds for the same problem, to rounding
//! (tests/control/control_active_set.rs).
//!
//! [`RelaxedWbcQp::solve_relaxation_fixing`] also holds up to [`MAX_FIXED_ACCELERATIONS`] q̈
//! at a bound, each an extra uncoupled row `q̈ᵢ = bound`: a guess of the full QP's active q̈
//! bounds (a joint resting on its stop), checked afterwards by the signs of their multipliers
//! ([`RelaxedWbcQp::fixed_bounds_hold`]).

use crate::control::dense::{
    axpy, dot, objective, skyline_backward, skyline_cholesky, skyline_cholesky_solve, skyline_of,
};
use crate::control::qp::{QpProblem, QpSolution, QpSolver, QpStatus};

/// A multiplier is negative when below `−MULTIPLIER_TOLERANCE` times its terms' magnitude
/// (`1 + |dᵢρ_min,ᵢ| + |q_ρ,ᵢ| + Σ|aᵢλ|`): far above the rounding of the sum, far below any
/// multiplier that matters.
const MULTIPLIER_TOLERANCE: f64 = 1e-9;
/// Relative pivot floor of both Cholesky factorizations (as in [`crate::control::ActiveSetQp`]).
const PIVOT_FLOOR: f64 = 1e-14;
/// Most q̈ a solve can hold at their bounds ([`RelaxedWbcQp::solve_relaxation_fixing`]).
pub const MAX_FIXED_ACCELERATIONS: usize = 4;

/// `entry = UᵀU` over `skyline` into `u` (n × n), with the pivot floor relative to the largest
/// diagonal entry; false when not positive definite.
fn factor(entry: impl Fn(usize, usize) -> f64, skyline: &[usize], n: usize, u: &mut [f64]) -> bool {
    let largest = (0..n).map(|i| entry(i, i)).fold(1.0, f64::max);
    skyline_cholesky(entry, skyline, 0.0, PIVOT_FLOOR * largest, n, u)
}

/// The relaxed whole-body QP's solver: the problem's layout (`nv` q̈ then `n_rho` ρ variables,
/// `n_eq` equality rows of which the first `coupled` see ρ) is fixed at construction, and
/// [`QpSolver::solve`] reports [`QpStatus::InvalidProblem`] for a problem of another shape or
/// structure (inequality rows, bounds on q̈, an upper bound on ρ, a q̈–ρ or ρ–ρ Hessian term, ρ
/// outside the coupled rows). It allocates nothing per solve.
#[derive(Debug, Clone)]
pub struct RelaxedWbcQp {
    nv: usize,
    n_rho: usize,
    n_eq: usize,
    coupled: usize,
    /// The q̈ held at a bound in this solve: index, value and whether it is the lower bound,
    /// each an extra uncoupled equality row `q̈ᵢ = value` after the problem's; `rows` counts
    /// them all.
    fixed: Vec<(usize, f64, bool)>,
    rows: usize,
    /// `P_q = UᵀU`: U upper triangular, column-major nv × nv, and its skyline.
    u: Vec<f64>,
    skyline: Vec<usize>,
    /// `U⁻ᵀ [A_qᵀ q_q]`, row-major nv × (n_eq + 1): a forward substitution of all the columns
    /// at once runs on contiguous rows (vectorized), where one column at a time would be a
    /// chain of dependent dot products.
    y: Vec<f64>,
    /// Its Gram matrix `[A_q; q_qᵀ] P_q⁻¹ [A_qᵀ q_q]`, row-major, upper triangle.
    gram: Vec<f64>,
    /// `S_q` (column-major n_eq × n_eq, both triangles): the `coupled` rows (c) first, then
    /// the uncoupled ones (f), as in the problem.
    s_q: Vec<f64>,
    /// The multipliers' right-hand side without the ρ terms, `−b − A_q P_q⁻¹ q_q`.
    r: Vec<f64>,
    /// The uncoupled block's factor `S_ff = U_fᵀU_f` (f × f) and a dense skyline of that size.
    u_f: Vec<f64>,
    dense_f: Vec<usize>,
    /// `S_ff⁻¹ S_fc` (f × c) and `S_ff⁻¹ r_f`.
    w: Vec<f64>,
    z_f: Vec<f64>,
    /// The coupled rows' Schur complement `T = S_cc − S_cf S_ff⁻¹ S_fc` (c × c) and
    /// right-hand side `r_c − S_cf S_ff⁻¹ r_f`.
    t: Vec<f64>,
    t_rhs: Vec<f64>,
    /// A working set's c × c system, its factor and a dense skyline of that size.
    face_matrix: Vec<f64>,
    face_factor: Vec<f64>,
    dense_c: Vec<usize>,
    /// The multipliers: the coupled rows' per face, all of them at the end.
    lambda: Vec<f64>,
    /// Per ρ: dᵢ, q_ρ,ᵢ, ρ_min,ᵢ; aᵢ as the columns of a column-major coupled × n_rho block.
    d: Vec<f64>,
    q_rho: Vec<f64>,
    lower: Vec<f64>,
    a: Vec<f64>,
    /// The iterate, the current face's minimizer and which ρ are held at their bound.
    rho: Vec<f64>,
    face: Vec<f64>,
    at_bound: Vec<bool>,
    /// q̈ scratch.
    qdd: Vec<f64>,
}

impl RelaxedWbcQp {
    /// A solver for problems with `nv` q̈ and `n_rho` ρ variables and `n_eq` equality rows, of
    /// which the first `coupled` see ρ.
    pub fn new(nv: usize, n_rho: usize, n_eq: usize, coupled: usize) -> RelaxedWbcQp {
        assert!(
            coupled <= n_eq,
            "the coupled rows are among the equality rows"
        );
        let most = n_eq + MAX_FIXED_ACCELERATIONS;
        RelaxedWbcQp {
            nv,
            n_rho,
            n_eq,
            coupled,
            fixed: Vec::with_capacity(MAX_FIXED_ACCELERATIONS),
            rows: n_eq,
            u: vec![0.0; nv * nv],
            skyline: vec![0; nv],
            y: vec![0.0; nv * (most + 1)],
            gram: vec![0.0; (most + 1) * (most + 1)],
            s_q: vec![0.0; most * most],
            r: vec![0.0; most],
            u_f: vec![0.0; (most - coupled) * (most - coupled)],
            dense_f: vec![0; most - coupled],
            w: vec![0.0; (most - coupled) * coupled],
            z_f: vec![0.0; most - coupled],
            t: vec![0.0; coupled * coupled],
            t_rhs: vec![0.0; coupled],
            face_matrix: vec![0.0; coupled * coupled],
            face_factor: vec![0.0; coupled * coupled],
            dense_c: vec![0; coupled],
            lambda: vec![0.0; most],
            d: vec![0.0; n_rho],
            q_rho: vec![0.0; n_rho],
            lower: vec![0.0; n_rho],
            a: vec![0.0; coupled * n_rho],
            rho: vec![0.0; n_rho],
            face: vec![0.0; n_rho],
            at_bound: vec![false; n_rho],
            qdd: vec![0.0; nv],
        }
    }

    /// Forgets the working set: the next solve starts with every ρ free.
    pub fn forget_warm_start(&mut self) {
        self.at_bound.fill(false);
    }

    /// Solves the relaxation of the full whole-body QP `problem`: `problem` without its
    /// inequality rows and without its bounds on q̈, read in place (what
    /// [`QpSolver::solve`] does for a copy of `problem` with those rows and bounds removed,
    /// to the bit, without making the copy). The rest of the structure is checked as there.
    pub fn solve_relaxation(&mut self, problem: &QpProblem, solution: &mut QpSolution) -> QpStatus {
        self.solve_as(problem, solution, Relaxation::OfFullQp, &[])
    }

    /// [`RelaxedWbcQp::solve_relaxation`] with the q̈ of `fixed` held at their bound of the
    /// full problem (`(index, true)` the lower one, `(index, false)` the upper one), as extra
    /// equality rows: the relaxed QP with a guess of the full QP's active q̈ bounds. Whether the
    /// guess holds — each fixed bound's multiplier of the sign of an active bound — is
    /// [`RelaxedWbcQp::fixed_bounds_hold`]; with it and every set-aside constraint satisfied,
    /// the point is the full QP's minimizer (its KKT conditions hold). Refused
    /// ([`QpStatus::InvalidProblem`]) for more than [`MAX_FIXED_ACCELERATIONS`], an index
    /// twice or outside q̈, or an infinite bound.
    pub fn solve_relaxation_fixing(
        &mut self,
        problem: &QpProblem,
        fixed: &[(usize, bool)],
        solution: &mut QpSolution,
    ) -> QpStatus {
        self.solve_as(problem, solution, Relaxation::OfFullQp, fixed)
    }

    /// Whether every q̈ fixed in the last solve pulls against its bound (a lower bound's
    /// multiplier ≤ 0, an upper bound's ≥ 0, in this solver's convention `P x + q + Aᵀλ = 0`):
    /// releasing none of them would lower the objective. True when none was fixed.
    pub fn fixed_bounds_hold(&self) -> bool {
        self.fixed.iter().enumerate().all(|(slot, &(_, _, lower))| {
            let multiplier = self.lambda[self.n_eq + slot];
            if lower {
                multiplier <= 0.0
            } else {
                multiplier >= 0.0
            }
        })
    }

    /// Whether `problem` has the layout and structure this solver is for.
    fn fits(&self, problem: &QpProblem, relaxation: Relaxation) -> bool {
        let (nv, n) = (self.nv, self.nv + self.n_rho);
        let exact = relaxation == Relaxation::Given;
        if problem.n() != n
            || problem.a_eq.nrows() != self.n_eq
            || (exact && problem.c.nrows() != 0)
            || !problem.is_well_formed()
        {
            return false;
        }
        let p = problem.p.as_slice();
        let q_free = !exact
            || (0..nv).all(|i| {
                problem.x_lower[i] == f64::NEG_INFINITY && problem.x_upper[i] == f64::INFINITY
            });
        let rho_bounds =
            (nv..n).all(|i| problem.x_lower[i].is_finite() && problem.x_upper[i] == f64::INFINITY);
        // Upper triangle of the ρ columns: zero but for the diagonal.
        let rho_hessian = (nv..n).all(|col| (0..col).all(|row| p[row + col * n] == 0.0));
        let rho_rows =
            (nv..n).all(|col| (self.coupled..self.n_eq).all(|r| problem.a_eq[(r, col)] == 0.0));
        q_free && rho_bounds && rho_hessian && rho_rows
    }

    /// Factors P_q and forms everything the working sets share. False when P_q or a dᵢ is not
    /// positive.
    fn prepare(&mut self, problem: &QpProblem) -> bool {
        let (nv, n, m, c) = (self.nv, problem.n(), self.rows, self.coupled);
        let n_eq = self.n_eq;
        let p = problem.p.as_slice();
        let entry = |row: usize, col: usize| p[row + col * n];
        skyline_of(entry, &mut self.skyline);
        if !factor(entry, &self.skyline, nv, &mut self.u) {
            return false;
        }
        // Row i of Y: (row i of [A_qᵀ q_q] − Σ_{k<i} U_ki · row k of Y) / U_ii.
        let width = m + 1;
        let a_eq = problem.a_eq.as_slice();
        for i in 0..nv {
            let (done, rest) = self.y.split_at_mut(i * width);
            let row = &mut rest[..width];
            row[..n_eq].copy_from_slice(&a_eq[i * n_eq..(i + 1) * n_eq]);
            for (value, &(index, _, _)) in row[n_eq..m].iter_mut().zip(&self.fixed) {
                *value = if index == i { 1.0 } else { 0.0 };
            }
            row[m] = problem.q[i];
            for k in self.skyline[i]..i {
                let factor = self.u[k + i * nv];
                if factor != 0.0 {
                    axpy(-factor, &done[k * width..(k + 1) * width], row);
                }
            }
            let pivot = self.u[i + i * nv];
            for value in row.iter_mut() {
                *value /= pivot;
            }
        }
        self.gram.fill(0.0);
        for row in self.y[..nv * width].chunks_exact(width) {
            for (j, &factor) in row.iter().enumerate() {
                if factor != 0.0 {
                    axpy(
                        factor,
                        &row[j..],
                        &mut self.gram[j * width + j..(j + 1) * width],
                    );
                }
            }
        }
        for k in 0..m {
            for j in 0..=k {
                let value = self.gram[j * width + k];
                self.s_q[j + k * m] = value;
                self.s_q[k + j * m] = value;
            }
            let b = if k < n_eq {
                problem.b_eq[k]
            } else {
                self.fixed[k - n_eq].1
            };
            self.r[k] = -b - self.gram[k * width + m];
        }
        if !self.eliminate_uncoupled_rows() {
            return false;
        }
        for i in 0..self.n_rho {
            let d = entry(nv + i, nv + i);
            if d.is_nan() || d <= 0.0 {
                return false;
            }
            self.d[i] = d;
            self.q_rho[i] = problem.q[nv + i];
            self.lower[i] = problem.x_lower[nv + i];
            for r in 0..c {
                self.a[r + i * c] = problem.a_eq[(r, nv + i)];
            }
        }
        true
    }

    /// `T` and its right-hand side: the uncoupled rows eliminated through the Cholesky factor of
    /// their block. False when that block is not positive definite (A_q rank deficient).
    fn eliminate_uncoupled_rows(&mut self) -> bool {
        let (m, c) = (self.rows, self.coupled);
        let f = m - c;
        let s_q = &self.s_q;
        let block = |row: usize, col: usize| s_q[(c + row) + (c + col) * m];
        let dense_f = &self.dense_f[..f];
        if !factor(block, dense_f, f, &mut self.u_f) {
            return false;
        }
        for col in 0..c {
            let w = &mut self.w[col * f..(col + 1) * f];
            for (row, value) in w.iter_mut().enumerate() {
                *value = s_q[(c + row) + col * m];
            }
            skyline_cholesky_solve(&self.u_f, f, dense_f, w);
        }
        self.z_f[..f].copy_from_slice(&self.r[c..m]);
        skyline_cholesky_solve(&self.u_f, f, dense_f, &mut self.z_f[..f]);
        for col in 0..c {
            let w = &self.w[col * f..(col + 1) * f];
            for row in 0..=col {
                let cross = &s_q[row + c * m..];
                let coupling: f64 = (0..f).map(|k| cross[k * m] * w[k]).sum();
                self.t[row + col * c] = s_q[row + col * m] - coupling;
            }
        }
        for row in 0..c {
            let cross = &s_q[row + c * m..];
            let coupling: f64 = (0..f).map(|k| cross[k * m] * self.z_f[k]).sum();
            self.t_rhs[row] = self.r[row] - coupling;
        }
        true
    }

    /// The minimizer on the current face (the set ρ at their bounds, the others free): the
    /// coupled multipliers into `lambda[..c]` and ρ into `face`. False when its system is not
    /// positive definite.
    fn solve_face(&mut self) -> bool {
        let c = self.coupled;
        self.face_matrix.copy_from_slice(&self.t);
        let rhs = &mut self.lambda[..c];
        rhs.copy_from_slice(&self.t_rhs);
        for i in 0..self.n_rho {
            let a = &self.a[i * c..(i + 1) * c];
            if self.at_bound[i] {
                for (l, value) in rhs.iter_mut().zip(a) {
                    *l += value * self.lower[i];
                }
            } else {
                let w = 1.0 / self.d[i];
                for (l, value) in rhs.iter_mut().zip(a) {
                    *l -= value * self.q_rho[i] * w;
                }
                for col in 0..c {
                    let scaled = a[col] * w;
                    let column = &mut self.face_matrix[col * c..=col * c + col];
                    for (entry, value) in column.iter_mut().zip(a) {
                        *entry += value * scaled;
                    }
                }
            }
        }
        let matrix = &self.face_matrix;
        let entry = |row: usize, col: usize| matrix[row + col * c];
        if !factor(entry, &self.dense_c, c, &mut self.face_factor) {
            return false;
        }
        skyline_cholesky_solve(&self.face_factor, c, &self.dense_c, rhs);
        for i in 0..self.n_rho {
            self.face[i] = if self.at_bound[i] {
                self.lower[i]
            } else {
                -(self.q_rho[i] + dot(&self.a[i * c..(i + 1) * c], &self.lambda[..c])) / self.d[i]
            };
        }
        true
    }

    /// The uncoupled rows' multipliers from the coupled ones: `λ_f = S_ff⁻¹ r_f − S_ff⁻¹ S_fc λ_c`.
    fn complete_multipliers(&mut self) {
        let (m, c) = (self.rows, self.coupled);
        let f = m - c;
        for k in 0..f {
            let coupling: f64 = (0..c)
                .map(|col| self.w[k + col * f] * self.lambda[col])
                .sum();
            self.lambda[c + k] = self.z_f[k] - coupling;
        }
    }

    /// The bound of most negative multiplier at the current face's minimizer, if any.
    fn most_negative_multiplier(&self) -> Option<usize> {
        let c = self.coupled;
        let mut worst = None;
        let mut worst_value = 0.0;
        for i in (0..self.n_rho).filter(|&i| self.at_bound[i]) {
            let a = &self.a[i * c..(i + 1) * c];
            let pull = dot(a, &self.lambda[..c]);
            let base = self.d[i] * self.lower[i] + self.q_rho[i];
            let mu = base + pull;
            let scale: f64 = a
                .iter()
                .zip(&self.lambda[..c])
                .map(|(x, l)| (x * l).abs())
                .sum::<f64>()
                + base.abs()
                + 1.0;
            if mu < -MULTIPLIER_TOLERANCE * scale && mu < worst_value {
                worst = Some(i);
                worst_value = mu;
            }
        }
        worst
    }

    /// The primal active-set iterations; the number of working-set changes when they end at the
    /// minimizer.
    fn iterate(&mut self) -> Result<u32, QpStatus> {
        let mut changes = 0;
        let mut feasible = false;
        for _ in 0..4 * self.n_rho + 8 {
            if !self.solve_face() {
                return Err(QpStatus::NumericalError);
            }
            if !feasible {
                // The start: the face's minimizer, clamped to the bounds.
                feasible = true;
                let mut clamped = false;
                for i in 0..self.n_rho {
                    if !self.at_bound[i] && self.face[i] < self.lower[i] {
                        self.at_bound[i] = true;
                        clamped = true;
                        changes += 1;
                    }
                    self.rho[i] = self.face[i].max(self.lower[i]);
                }
                if clamped {
                    continue;
                }
            } else {
                let mut step = 1.0;
                let mut blocking = None;
                for i in (0..self.n_rho).filter(|&i| !self.at_bound[i]) {
                    let p = self.face[i] - self.rho[i];
                    if p < 0.0 {
                        let reach = ((self.lower[i] - self.rho[i]) / p).max(0.0);
                        if reach < step {
                            step = reach;
                            blocking = Some(i);
                        }
                    }
                }
                if let Some(j) = blocking {
                    for i in (0..self.n_rho).filter(|&i| !self.at_bound[i]) {
                        self.rho[i] += step * (self.face[i] - self.rho[i]);
                    }
                    self.rho[j] = self.lower[j];
                    self.at_bound[j] = true;
                    changes += 1;
                    continue;
                }
                self.rho.copy_from_slice(&self.face);
            }
            match self.most_negative_multiplier() {
                None => return Ok(changes),
                Some(j) => {
                    self.at_bound[j] = false;
                    changes += 1;
                }
            }
        }
        Err(QpStatus::MaxIterations)
    }
}

/// Which problem a solve is given: the relaxed QP itself, or a full whole-body QP whose
/// inequality rows and q̈ bounds it sets aside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Relaxation {
    Given,
    OfFullQp,
}

impl QpSolver for RelaxedWbcQp {
    fn solve(&mut self, problem: &QpProblem, solution: &mut QpSolution) -> QpStatus {
        self.solve_as(problem, solution, Relaxation::Given, &[])
    }
}

impl RelaxedWbcQp {
    /// Takes `fixed` for this solve (none when it is refused); false when refused.
    fn fix(&mut self, problem: &QpProblem, fixed: &[(usize, bool)]) -> bool {
        self.fixed.clear();
        self.rows = self.n_eq;
        if fixed.len() > MAX_FIXED_ACCELERATIONS {
            return false;
        }
        let nv = self.nv.min(problem.n());
        for (k, &(index, lower)) in fixed.iter().enumerate() {
            let bounds = if lower {
                &problem.x_lower
            } else {
                &problem.x_upper
            };
            match bounds.get(index) {
                Some(&value)
                    if index < nv
                        && value.is_finite()
                        && fixed[..k].iter().all(|&(other, _)| other != index) =>
                {
                    self.fixed.push((index, value, lower));
                }
                _ => {
                    self.fixed.clear();
                    return false;
                }
            }
        }
        self.rows = self.n_eq + fixed.len();
        true
    }

    fn solve_as(
        &mut self,
        problem: &QpProblem,
        solution: &mut QpSolution,
        relaxation: Relaxation,
        fixed: &[(usize, bool)],
    ) -> QpStatus {
        let fixing = self.fix(problem, fixed);
        let status =
            if !fixing || !self.fits(problem, relaxation) || solution.x.len() != problem.n() {
                QpStatus::InvalidProblem
            } else if !self.prepare(problem) {
                QpStatus::NumericalError
            } else {
                match self.iterate() {
                    Ok(changes) => {
                        self.complete_multipliers();
                        // q̈ = −U⁻¹ U⁻ᵀ (q_q + A_qᵀλ), U⁻ᵀ(…) a row of Y each.
                        let nv = self.nv;
                        let m = self.rows;
                        for (t, row) in self.qdd.iter_mut().zip(self.y.chunks_exact(m + 1)) {
                            *t = row[m] + dot(&row[..m], &self.lambda[..m]);
                        }
                        skyline_backward(&self.u, nv, &self.skyline, &mut self.qdd);
                        let x = solution.x.as_mut_slice();
                        for (x, t) in x[..nv].iter_mut().zip(&self.qdd) {
                            *x = -t;
                        }
                        x[nv..].copy_from_slice(&self.rho);
                        for &(index, value, _) in &self.fixed {
                            x[index] = value;
                        }
                        solution.iterations = changes;
                        QpStatus::Solved
                    }
                    Err(status) => status,
                }
            };
        solution.status = status;
        if status.has_solution() {
            solution.objective = objective(problem, solution.x.as_slice());
        } else {
            solution.x.fill(0.0);
            solution.objective = f64::NAN;
            solution.iterations = 0;
            self.forget_warm_start();
        }
        status
    }
}
