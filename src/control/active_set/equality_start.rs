//! The factorization with the equalities in it, kept from the last cold start of
//! [`ActiveSetQp`]: the next problem with the same `P` and the same equality rows starts from
//! it instead of factoring `P` and adding every equality again. The whole-body QP is solved
//! without its torque rows and, when their check fails, again with them in the same tick: the
//! second solve's `P` and equalities are the first one's. The saved factors are the ones the
//! computation would give again (the inputs are compared bit for bit), so the solve's results
//! are unchanged.

use super::ActiveSetQp;
use super::Constraint;
use crate::control::qp::QpProblem;

#[derive(Debug, Clone, Default)]
pub(super) struct EqualityStart {
    valid: bool,
    /// What it was computed from: `P` (column-major, its upper triangle read) and the
    /// equality rows as [`ActiveSetQp`] copies them. The settings that enter (regularization,
    /// dependence tolerance) are fixed at construction, so they need no copy.
    p: Vec<f64>,
    a_eq_rows: Vec<f64>,
    /// `U⁻¹`, then `J` and `R` after the independent equalities (R's leading `active`
    /// columns), and the equalities found redundant.
    j0: Vec<f64>,
    j: Vec<f64>,
    r: Vec<f64>,
    active: usize,
    redundant: Vec<usize>,
}

impl EqualityStart {
    /// Sizes the buffers for `n` variables and `n_eq` equalities and forgets the saved start.
    pub(super) fn resize(&mut self, n: usize, n_eq: usize) {
        self.valid = false;
        for (buffer, len) in [
            (&mut self.p, n * n),
            (&mut self.a_eq_rows, n * n_eq),
            (&mut self.j0, n * n),
            (&mut self.j, n * n),
            (&mut self.r, n * n),
        ] {
            buffer.clear();
            buffer.resize(len, 0.0);
        }
        self.redundant.clear();
        self.redundant.reserve(n_eq);
    }
}

impl ActiveSetQp {
    /// Whether the saved start was computed from this problem's `P` and equality rows (copied
    /// by `copy_rows` already).
    pub(super) fn equality_start_holds(&self, problem: &QpProblem) -> bool {
        let start = &self.equality_start;
        let n = self.n;
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        start.valid
            && (0..n)
                .all(|col| (0..=col).all(|row| same(start.p[row + col * n], problem.p[(row, col)])))
            && start
                .a_eq_rows
                .iter()
                .zip(&self.a_eq_rows)
                .all(|(&a, &b)| same(a, b))
    }

    /// `U⁻¹` of the saved start into `j0`.
    pub(super) fn restore_inverse_factor(&mut self) {
        self.j0.copy_from_slice(&self.equality_start.j0);
    }

    /// `J`, `R`, the active equalities and the redundant ones as the saved start has them;
    /// false (nothing changed) when it is not valid.
    pub(super) fn restore_equalities(&mut self) -> bool {
        let start = &self.equality_start;
        if !start.valid {
            return false;
        }
        let n = self.n;
        self.j.copy_from_slice(&start.j);
        self.r[..start.active * n].copy_from_slice(&start.r[..start.active * n]);
        self.active.clear();
        self.multipliers.clear();
        let mut redundant = start.redundant.iter().peekable();
        for i in 0..self.n_eq {
            if redundant.next_if_eq(&&i).is_none() {
                self.active.push(Constraint::Equality(i));
                self.multipliers.push(0.0);
            }
        }
        self.redundant_equalities.clear();
        self.redundant_equalities
            .extend_from_slice(&start.redundant);
        true
    }

    /// Saves `U⁻¹`, `J`, `R` and the redundant equalities just after the equalities went into
    /// the factorization of `problem`.
    pub(super) fn save_equalities(&mut self, problem: &QpProblem) {
        let n = self.n;
        let start = &mut self.equality_start;
        for col in 0..n {
            for row in 0..=col {
                start.p[row + col * n] = problem.p[(row, col)];
            }
        }
        start.a_eq_rows.copy_from_slice(&self.a_eq_rows);
        start.j0.copy_from_slice(&self.j0);
        start.j.copy_from_slice(&self.j);
        start.active = self.active.len();
        start.r[..start.active * n].copy_from_slice(&self.r[..start.active * n]);
        start.redundant.clear();
        start
            .redundant
            .extend_from_slice(&self.redundant_equalities);
        start.valid = true;
    }

    /// Forgets the saved start (a new factorization is under way).
    pub(super) fn forget_equality_start(&mut self) {
        self.equality_start.valid = false;
    }
}
