//! The factorization with the equalities in it, kept for the second pass of a solve: a cold
//! start that tries the remembered rows first and, when that fails, starts again from the
//! equalities alone would add every equality to the factorization twice. The first pass saves
//! `J`, `R` and the redundant equalities just after the equalities, the second restores them:
//! the same numbers the second pass would compute again, so the results are unchanged.

use super::ActiveSetQp;
use super::Constraint;

#[derive(Debug, Clone, Default)]
pub(super) struct EqualityStart {
    valid: bool,
    /// `J` and `R` after the independent equalities (R's leading `active` columns), and the
    /// equalities found redundant.
    j: Vec<f64>,
    r: Vec<f64>,
    active: usize,
    redundant: Vec<usize>,
}

impl EqualityStart {
    /// Sizes the buffers for `n` variables and `n_eq` equalities and forgets the saved start.
    pub(super) fn resize(&mut self, n: usize, n_eq: usize) {
        self.valid = false;
        for buffer in [&mut self.j, &mut self.r] {
            buffer.clear();
            buffer.resize(n * n, 0.0);
        }
        self.redundant.clear();
        self.redundant.reserve(n_eq);
    }
}

impl ActiveSetQp {
    /// `J`, `R`, the active equalities and the redundant ones as the saved start has them;
    /// false (nothing changed) when there is none.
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

    /// Saves `J`, `R` and the redundant equalities just after the equalities went into the
    /// factorization.
    pub(super) fn save_equalities(&mut self) {
        let n = self.n;
        let start = &mut self.equality_start;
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
