//! The warm fast path of [`ActiveSetQp`]: the remembered active set held as equalities and
//! solved directly on the free variables (the module docs of [`super`], "Warm start").

use super::{ActiveSetQp, Constraint};
use crate::control::dense::{
    cholesky_solve, dot, skyline_cholesky, skyline_cholesky_solve, skyline_of,
};
use crate::control::qp::QpProblem;

impl ActiveSetQp {
    /// The warm fast path: holds the remembered active set as equalities and solves that
    /// equality-constrained QP directly, with the active bounds' variables fixed and only the
    /// free ones factored (`P_FF`, then the Schur complement `A_F P_FF⁻¹ A_Fᵀ` of the active
    /// rows). Accepts the point when it is the optimum — every inequality multiplier ≥ 0 and no
    /// other row violated — and leaves the active set and multipliers as a full solve would;
    /// false (nothing accepted) when it is not, or when the set is degenerate (a pivot ≤
    /// 1e-12 of its diagonal), and the Goldfarb–Idnani iterations take over.
    pub(super) fn solve_on_remembered_set(&mut self, problem: &QpProblem) -> bool {
        let (n, n_eq) = (self.n, self.n_eq);
        let p = |i: usize, j: usize| problem.p[(i.min(j), i.max(j))];
        self.row_active.fill(false);
        self.bound_active.fill(false);
        self.x.fill(0.0);
        let mut n_rows = 0;
        for &constraint in &self.warm {
            match constraint {
                Constraint::Equality(_) => return false,
                Constraint::Row { index, upper } => {
                    let side = if upper {
                        problem.u[index]
                    } else {
                        problem.l[index]
                    };
                    if !side.is_finite() || self.row_active[index] {
                        return false;
                    }
                    self.row_active[index] = true;
                    n_rows += 1;
                }
                Constraint::Bound { index, upper } => {
                    let side = if upper {
                        problem.x_upper[index]
                    } else {
                        problem.x_lower[index]
                    };
                    if !side.is_finite() || self.bound_active[index] {
                        return false;
                    }
                    self.bound_active[index] = true;
                    self.x[index] = side;
                }
            }
        }
        self.free.clear();
        for i in 0..n {
            if !self.bound_active[i] {
                self.free.push(i);
            }
        }
        let n_free = self.free.len();
        let m = n_eq + n_rows;
        if m > n_free {
            return false;
        }
        // P_FF = UᵀU over its skyline.
        let max_diagonal = (0..n).map(|i| problem.p[(i, i)]).fold(1.0f64, f64::max);
        let free = &self.free;
        let entry = |row: usize, col: usize| p(free[row], free[col]);
        self.free_skyline.resize(n_free, 0);
        skyline_of(entry, &mut self.free_skyline);
        if !skyline_cholesky(
            entry,
            &self.free_skyline,
            self.settings.regularization,
            1e-14 * max_diagonal,
            n,
            &mut self.free_factor,
        ) {
            return false;
        }
        // Active rows on the free variables, right-hand sides moved by the fixed variables:
        // equalities first, then the remembered rows in order.
        let mut k = 0;
        for i in 0..n_eq {
            let row = &self.a_eq_rows[i * n..(i + 1) * n];
            let mut rhs = problem.b_eq[i];
            for ((&a, &fixed), &x) in row.iter().zip(&self.bound_active).zip(&self.x) {
                if fixed {
                    rhs -= a * x;
                }
            }
            for (a, &j) in self.free.iter().enumerate() {
                self.free_rows[k * n + a] = row[j];
            }
            self.schur_rhs[k] = rhs;
            k += 1;
        }
        for w in 0..self.warm.len() {
            let Constraint::Row { index, upper } = self.warm[w] else {
                continue;
            };
            let (sign, side) = if upper {
                (-1.0, -problem.u[index])
            } else {
                (1.0, problem.l[index])
            };
            let row = &self.c_rows[index * n..(index + 1) * n];
            let mut rhs = side;
            for ((&a, &fixed), &x) in row.iter().zip(&self.bound_active).zip(&self.x) {
                if fixed {
                    rhs -= sign * a * x;
                }
            }
            for (a, &j) in self.free.iter().enumerate() {
                self.free_rows[k * n + a] = sign * row[j];
            }
            self.schur_rhs[k] = rhs;
            k += 1;
        }
        // x_F0 = −P_FF⁻¹ (q_F + P_FB x_B), in `work`.
        for (a, &i) in self.free.iter().enumerate() {
            let mut g = problem.q[i];
            for j in 0..n {
                if self.bound_active[j] {
                    g += p(i, j) * self.x[j];
                }
            }
            self.work[a] = -g;
        }
        skyline_cholesky_solve(
            &self.free_factor,
            n,
            &self.free_skyline,
            &mut self.work[..n_free],
        );
        // Y = P_FF⁻¹ A_Fᵀ and the Schur complement S = A_F Y.
        for k in 0..m {
            let (rows, solves) = (&self.free_rows, &mut self.free_solves);
            solves[k * n..k * n + n_free].copy_from_slice(&rows[k * n..k * n + n_free]);
            skyline_cholesky_solve(
                &self.free_factor,
                n,
                &self.free_skyline,
                &mut solves[k * n..k * n + n_free],
            );
        }
        for col in 0..m {
            for row in 0..=col {
                self.schur[row + col * m] = dot(
                    &self.free_rows[row * n..row * n + n_free],
                    &self.free_solves[col * n..col * n + n_free],
                );
            }
            let rhs = dot(
                &self.free_rows[col * n..col * n + n_free],
                &self.work[..n_free],
            );
            self.schur_rhs[col] -= rhs;
        }
        // S = VᵀV in place (upper triangle), then λ = S⁻¹ (b − A_F x_F0).
        let v = &mut self.schur;
        for col in 0..m {
            let diagonal = v[col + col * m];
            for row in 0..col {
                let dot = dot(&v[row * m..row * m + row], &v[col * m..col * m + row]);
                v[row + col * m] = (v[row + col * m] - dot) / v[row + row * m];
            }
            let column = &v[col * m..col * m + col];
            let pivot = diagonal - dot(column, column);
            if pivot.is_nan() || pivot <= 1e-12 * diagonal || diagonal <= 0.0 {
                return false;
            }
            v[col + col * m] = pivot.sqrt();
        }
        cholesky_solve(&self.schur, m, m, &mut self.schur_rhs[..m]);
        let lambda = &self.schur_rhs[..m];
        if lambda[n_eq..].iter().any(|&l| l < 0.0) {
            return false;
        }
        // x_F = x_F0 + Y λ.
        for (a, &i) in self.free.iter().enumerate() {
            self.x[i] = self.work[a];
        }
        for (k, &l) in lambda.iter().enumerate() {
            for (a, &i) in self.free.iter().enumerate() {
                self.x[i] += l * self.free_solves[k * n + a];
            }
        }
        // The bounds' multipliers close the stationarity condition on the fixed variables:
        // (P x + q − Σ λ n)ᵢ = ±μᵢ, μ ≥ 0.
        self.active.clear();
        self.multipliers.clear();
        for (i, &l) in lambda[..n_eq].iter().enumerate() {
            self.active.push(Constraint::Equality(i));
            self.multipliers.push(l);
        }
        let mut k = n_eq;
        for w in 0..self.warm.len() {
            if let constraint @ Constraint::Row { .. } = self.warm[w] {
                self.active.push(constraint);
                self.multipliers.push(lambda[k]);
                k += 1;
            }
        }
        for w in 0..self.warm.len() {
            let Constraint::Bound { index, upper } = self.warm[w] else {
                continue;
            };
            let mut residual = problem.q[index];
            for j in 0..n {
                residual += p(index, j) * self.x[j];
            }
            for i in 0..n_eq {
                residual -= self.schur_rhs[i] * self.a_eq_rows[i * n + index];
            }
            let mut k = n_eq;
            for &constraint in &self.warm {
                if let Constraint::Row { index: row, upper } = constraint {
                    let sign = if upper { -1.0 } else { 1.0 };
                    residual -= self.schur_rhs[k] * sign * self.c_rows[row * n + index];
                    k += 1;
                }
            }
            let mu = if upper { -residual } else { residual };
            if mu < 0.0 {
                return false;
            }
            self.active.push(Constraint::Bound { index, upper });
            self.multipliers.push(mu);
        }
        self.redundant_equalities.clear();
        self.most_violated(problem).is_none()
    }
}
