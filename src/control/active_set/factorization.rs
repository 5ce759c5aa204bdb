//! The factorization of [`ActiveSetQp`]'s active set, `U⁻ᵀN = Q [R; 0]` kept as `J = U⁻¹Q`
//! and `R`: adding a row appends a column to `R` by one Householder reflection, dropping one
//! restores the triangle by Givens rotations (the module docs of [`super`], "Algorithm").

use super::{ActiveSetQp, Constraint};
use crate::control::dense::{axpy, back_substitute, dot, rotate_columns};
use crate::control::qp::QpProblem;

impl ActiveSetQp {
    /// `d = Jᵀn` for the normal of `constraint`; returns ‖d‖².
    pub(super) fn compute_d(&mut self, constraint: Constraint) -> f64 {
        let n = self.n;
        let (j, d) = (&self.j, &mut self.d);
        match constraint {
            Constraint::Equality(i) => {
                let row = &self.a_eq_rows[i * n..(i + 1) * n];
                for k in 0..n {
                    d[k] = dot(&j[k * n..(k + 1) * n], row);
                }
            }
            Constraint::Row { index, upper } => {
                let row = &self.c_rows[index * n..(index + 1) * n];
                let sign = if upper { -1.0 } else { 1.0 };
                for k in 0..n {
                    d[k] = sign * dot(&j[k * n..(k + 1) * n], row);
                }
            }
            Constraint::Bound { index, upper } => {
                let sign = if upper { -1.0 } else { 1.0 };
                for k in 0..n {
                    d[k] = sign * j[index + k * n];
                }
            }
        }
        dot(d, d)
    }

    /// ‖d[q..]‖²: the squared size of the new normal outside the span of the active ones.
    pub(super) fn outside_norm_squared(&self) -> f64 {
        let q = self.active.len();
        dot(&self.d[q..self.n], &self.d[q..self.n])
    }

    /// Appends the constraint whose `d = Jᵀn` is in `self.d` to the factorization: one
    /// Householder reflection `H` maps `d[q..]` onto `d[q]`, `J₂ ← J₂H` (a matrix-vector
    /// product and a rank-1 update, both vectorizable), and `d[..=q]` becomes R's new column.
    pub(super) fn append_to_factorization(&mut self, constraint: Constraint, multiplier: f64) {
        let (n, q) = (self.n, self.active.len());
        let tail = &self.d[q..n];
        let sigma = dot(tail, tail).sqrt();
        if q + 1 < n && sigma > 0.0 {
            // u = d[q..] − α e₀ with α = −sign(d[q]) σ (no cancellation), H = I − 2uuᵀ/uᵀu.
            let alpha = if self.d[q] > 0.0 { -sigma } else { sigma };
            let u = &mut self.work[..n - q];
            u.copy_from_slice(&self.d[q..n]);
            u[0] -= alpha;
            let beta = 2.0 / dot(u, u);
            // w = J₂ u, then J₂ −= β w uᵀ.
            let w = &mut self.z;
            w.fill(0.0);
            for (k, &uk) in u.iter().enumerate() {
                axpy(uk, &self.j[(q + k) * n..(q + k + 1) * n], w);
            }
            for (k, &uk) in u.iter().enumerate() {
                axpy(-beta * uk, w, &mut self.j[(q + k) * n..(q + k + 1) * n]);
            }
            self.d[q] = alpha;
            self.d[q + 1..n].fill(0.0);
        }
        self.r[q * n..q * n + q + 1].copy_from_slice(&self.d[..=q]);
        self.active.push(constraint);
        self.multipliers.push(multiplier);
        self.set_active_flag(constraint, true);
    }

    /// Removes the active constraint at position `k` and restores R's triangle.
    pub(super) fn drop_from_factorization(&mut self, k: usize) {
        let (n, q) = (self.n, self.active.len());
        // Shift R's columns k+1.. left by one.
        for col in k..q - 1 {
            let (left, right) = self.r.split_at_mut((col + 1) * n);
            left[col * n..col * n + col + 2].copy_from_slice(&right[..col + 2]);
        }
        // Zero the subdiagonal entries R[col+1, col] by rotations of rows col, col+1.
        for col in k..q - 1 {
            let (a, b) = (self.r[col + col * n], self.r[col + 1 + col * n]);
            if b == 0.0 {
                continue;
            }
            // |a|, |b| ≤ ‖R‖, far from overflow for these problems; libm's hypot costs 8 %.
            let h = (a * a + b * b).sqrt();
            let (c, s) = (a / h, b / h);
            self.r[col + col * n] = h;
            self.r[col + 1 + col * n] = 0.0;
            for other in col + 1..q - 1 {
                let (top, bottom) = (self.r[col + other * n], self.r[col + 1 + other * n]);
                self.r[col + other * n] = c * top + s * bottom;
                self.r[col + 1 + other * n] = -s * top + c * bottom;
            }
            rotate_columns(&mut self.j, n, col, col + 1, c, s);
        }
        let constraint = self.active.remove(k);
        self.multipliers.remove(k);
        self.set_active_flag(constraint, false);
    }

    pub(super) fn set_active_flag(&mut self, constraint: Constraint, active: bool) {
        match constraint {
            Constraint::Equality(_) => {}
            Constraint::Row { index, .. } => self.row_active[index] = active,
            Constraint::Bound { index, .. } => self.bound_active[index] = active,
        }
    }

    /// Sets `x` to the minimizer with the active rows held as equalities and the multipliers
    /// to theirs: `w = R⁻ᵀ(b_A − Nᵀx₀)`, `x = x₀ + J₁w`, `λ = R⁻¹w`.
    pub(super) fn minimize_on_active_set(&mut self, problem: &QpProblem) {
        let (n, q) = (self.n, self.active.len());
        for i in 0..q {
            let (slack, _) = self.slack(problem, self.active[i], &self.x0);
            self.work[i] = -slack;
        }
        // Forward substitution with Rᵀ.
        for i in 0..q {
            let column = &self.r[i * n..i * n + i];
            self.work[i] = (self.work[i] - dot(column, &self.work[..i])) / self.r[i + i * n];
        }
        self.x.copy_from_slice(&self.x0);
        for k in 0..q {
            axpy(self.work[k], &self.j[k * n..(k + 1) * n], &mut self.x);
        }
        self.multipliers.copy_from_slice(&self.work[..q]);
        back_substitute(&self.r, n, q, &mut self.multipliers);
    }

    /// The most violated inactive row at `x` (by normalized violation), if any exceeds the
    /// tolerance; returns it with its slack `nᵀx − b` (negative).
    pub(super) fn most_violated(&self, problem: &QpProblem) -> Option<(Constraint, f64)> {
        let (n, n_in) = (self.n, self.n_in);
        let tolerance = self.settings.feasibility_tolerance;
        let mut worst: Option<(Constraint, f64)> = None;
        let mut worst_violation = tolerance;
        let mut consider = |constraint: Constraint, slack: f64, norm: f64| {
            let violation = if norm > 0.0 { -slack / norm } else { -slack };
            if violation > worst_violation {
                worst_violation = violation;
                worst = Some((constraint, slack));
            }
        };
        for i in 0..n_in {
            if self.row_active[i] {
                continue;
            }
            let value = dot(&self.c_rows[i * n..(i + 1) * n], &self.x);
            let norm = self.c_norms[i];
            if problem.l[i].is_finite() {
                consider(
                    Constraint::Row {
                        index: i,
                        upper: false,
                    },
                    value - problem.l[i],
                    norm,
                );
            }
            if problem.u[i].is_finite() {
                consider(
                    Constraint::Row {
                        index: i,
                        upper: true,
                    },
                    problem.u[i] - value,
                    norm,
                );
            }
        }
        for i in 0..n {
            if self.bound_active[i] {
                continue;
            }
            if problem.x_lower[i].is_finite() {
                consider(
                    Constraint::Bound {
                        index: i,
                        upper: false,
                    },
                    self.x[i] - problem.x_lower[i],
                    1.0,
                );
            }
            if problem.x_upper[i].is_finite() {
                consider(
                    Constraint::Bound {
                        index: i,
                        upper: true,
                    },
                    problem.x_upper[i] - self.x[i],
                    1.0,
                );
            }
        }
        worst
    }
}
