//! The dense kernels of the controllers' QP solvers ([`super::ActiveSetQp`] and the whole-body
//! QP's relaxed solve, `wbc/relaxed.rs`): dot products with a fixed summation order,
//! triangular and Cholesky solves on flat column-major buffers, Givens rotations.

use crate::control::qp::QpProblem;

/// `½ xᵀPx + qᵀx` from P's upper triangle.
pub(super) fn objective(problem: &QpProblem, x: &[f64]) -> f64 {
    let n = x.len();
    let mut quadratic = 0.0;
    for col in 0..n {
        let column: f64 = x[..col]
            .iter()
            .enumerate()
            .map(|(row, xr)| problem.p[(row, col)] * xr)
            .sum();
        quadratic += x[col] * (2.0 * column + problem.p[(col, col)] * x[col]);
    }
    0.5 * quadratic + dot(problem.q.as_slice(), x)
}

/// `aᵀb` with four independent partial sums: a single running sum is bound by the latency of
/// the floating-point add (the compiler may not reorder it), four chains keep the unit busy.
/// The summation order is fixed, so results stay bit-identical run to run.
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let len = a.len().min(b.len());
    let (a, b) = (&a[..len], &b[..len]);
    let mut sums = [0.0f64; 4];
    let (a_chunks, b_chunks) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a_chunks
        .remainder()
        .iter()
        .zip(b_chunks.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a_chunks.zip(b_chunks) {
        for k in 0..4 {
            sums[k] += x[k] * y[k];
        }
    }
    (sums[0] + sums[1]) + (sums[2] + sums[3]) + tail
}

/// `aᵀb` over `start..` when every product before `start` is zero (a column's skyline): the
/// same bits as [`dot`] over the whole length, because the range starts at a multiple of four
/// (each product stays in its partial sum) and adding a zero product leaves a sum unchanged.
pub(super) fn dot_from(a: &[f64], b: &[f64], start: usize) -> f64 {
    let len = a.len().min(b.len());
    let aligned = (start - start % 4).min(len);
    dot(&a[aligned..len], &b[aligned..len])
}

pub(super) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `y += alpha x`.
pub(super) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Solves `R v = b` in place for R's leading q × q upper triangle (column-major, stride n).
pub(super) fn back_substitute(r: &[f64], n: usize, q: usize, b: &mut [f64]) {
    for k in (0..q).rev() {
        b[k] /= r[k + k * n];
        let factor = b[k];
        for i in 0..k {
            b[i] -= factor * r[i + k * n];
        }
    }
}

/// Solves `UᵀU v = b` in place for the leading k × k upper triangle `U` (column-major, stride n).
pub(super) fn cholesky_solve(u: &[f64], n: usize, k: usize, b: &mut [f64]) {
    for i in 0..k {
        b[i] = (b[i] - dot(&u[i * n..i * n + i], &b[..i])) / u[i + i * n];
    }
    back_substitute(u, n, k, b);
}

/// The first row of each column of a symmetric matrix's upper triangle that is not zero (the
/// diagonal when none above it is): its skyline, which its Cholesky factor keeps (no fill
/// above it). `entry(row, col)` reads the upper triangle, `row ≤ col < skyline.len()`.
pub(super) fn skyline_of(entry: impl Fn(usize, usize) -> f64, skyline: &mut [usize]) {
    for (col, first) in skyline.iter_mut().enumerate() {
        *first = (0..col).find(|&row| entry(row, col) != 0.0).unwrap_or(col);
    }
}

/// Factors `P = UᵀU` into the leading k × k upper triangle of `u` (column-major, stride n)
/// over P's `skyline` ([`skyline_of`]), reading `P`'s upper triangle through `entry`, with
/// `shift` added to the diagonal. Only the products inside the skyline are formed; the
/// result has the bits of the dense column-oriented factorization. False at a pivot ≤
/// `pivot_floor` (or NaN): not positive definite.
pub(super) fn skyline_cholesky(
    entry: impl Fn(usize, usize) -> f64,
    skyline: &[usize],
    shift: f64,
    pivot_floor: f64,
    n: usize,
    u: &mut [f64],
) -> bool {
    for (col, &first) in skyline.iter().enumerate() {
        // Above the skyline P is zero, and so is U (dividing a zero keeps it).
        for row in 0..first {
            u[row + col * n] = entry(row, col) / u[row + row * n];
        }
        for row in first..col {
            let start = first.max(skyline[row]);
            let dot = dot_from(
                &u[row * n..row * n + row],
                &u[col * n..col * n + row],
                start,
            );
            u[row + col * n] = (entry(row, col) - dot) / u[row + row * n];
        }
        let column = &u[col * n..col * n + col];
        let pivot = entry(col, col) + shift - dot_from(column, column, first);
        if pivot.is_nan() || pivot <= pivot_floor {
            return false;
        }
        u[col + col * n] = pivot.sqrt();
    }
    true
}

/// [`cholesky_solve`] for a factor from [`skyline_cholesky`]: the products outside the
/// skyline are zero and are not formed.
pub(super) fn skyline_cholesky_solve(u: &[f64], n: usize, skyline: &[usize], b: &mut [f64]) {
    skyline_forward(u, n, skyline, b);
    skyline_backward(u, n, skyline, b);
}

/// Solves `Uᵀ v = b` in place, the first half of [`skyline_cholesky_solve`].
pub(super) fn skyline_forward(u: &[f64], n: usize, skyline: &[usize], b: &mut [f64]) {
    for i in 0..skyline.len() {
        b[i] = (b[i] - dot_from(&u[i * n..i * n + i], &b[..i], skyline[i])) / u[i + i * n];
    }
}

/// Solves `U v = b` in place, the second half of [`skyline_cholesky_solve`].
pub(super) fn skyline_backward(u: &[f64], n: usize, skyline: &[usize], b: &mut [f64]) {
    let k = skyline.len();
    for col in (0..k).rev() {
        b[col] /= u[col + col * n];
        let factor = b[col];
        for i in skyline[col]..col {
            b[i] -= factor * u[i + col * n];
        }
    }
}

/// Columns `a`, `b` of the n-row column-major `m` become `c·a + s·b`, `−s·a + c·b`.
pub(super) fn rotate_columns(m: &mut [f64], n: usize, a: usize, b: usize, c: f64, s: f64) {
    let (left, right) = m.split_at_mut(b * n);
    let column_a = &mut left[a * n..(a + 1) * n];
    let column_b = &mut right[..n];
    for (x, y) in column_a.iter_mut().zip(column_b.iter_mut()) {
        let (xa, xb) = (*x, *y);
        *x = c * xa + s * xb;
        *y = -s * xa + c * xb;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A symmetric, diagonally dominant (so positive definite) n × n matrix, column-major,
    /// zero above a random skyline and at random places below it.
    fn skyline_matrix(n: usize, firsts: &[usize], values: &[f64], holes: &[bool]) -> Vec<f64> {
        let mut p = vec![0.0; n * n];
        for col in 0..n {
            let first = firsts[col] % (col + 1);
            for row in first..col {
                let k = row + col * n;
                if !holes[k] {
                    p[k] = values[k];
                    p[col + row * n] = values[k];
                }
            }
        }
        for col in 0..n {
            let off: f64 = (0..n)
                .filter(|&r| r != col)
                .map(|r| p[r + col * n].abs())
                .sum();
            p[col + col * n] = 1.0 + off + values[col + col * n].abs();
        }
        p
    }

    /// The dense column-oriented Cholesky the skyline version must reproduce bit for bit.
    fn dense_cholesky(p: &[f64], n: usize) -> Vec<f64> {
        let mut u = vec![0.0; n * n];
        for col in 0..n {
            for row in 0..col {
                let dot = dot(&u[row * n..row * n + row], &u[col * n..col * n + row]);
                u[row + col * n] = (p[row + col * n] - dot) / u[row + row * n];
            }
            let column = &u[col * n..col * n + col];
            u[col + col * n] = (p[col + col * n] - dot(column, column)).sqrt();
        }
        u
    }

    proptest! {
        #[test]
        fn skyline_factor_and_solve_equal_the_dense_ones(
            n in 1usize..24,
            firsts in prop::collection::vec(0usize..24, 24),
            values in prop::collection::vec(-3.0f64..3.0, 24 * 24),
            holes in prop::collection::vec(prop::bool::weighted(0.3), 24 * 24),
            rhs in prop::collection::vec(-5.0f64..5.0, 24),
        ) {
            let p = skyline_matrix(n, &firsts, &values, &holes);
            let entry = |row: usize, col: usize| p[row + col * n];
            let mut skyline = vec![0; n];
            skyline_of(entry, &mut skyline);
            let mut u = vec![0.0; n * n];
            prop_assert!(skyline_cholesky(entry, &skyline, 0.0, 0.0, n, &mut u));
            let dense = dense_cholesky(&p, n);
            for col in 0..n {
                for row in 0..=col {
                    let k = row + col * n;
                    prop_assert_eq!(u[k].to_bits(), dense[k].to_bits(), "U[{}, {}]", row, col);
                }
            }
            let mut by_skyline = rhs[..n].to_vec();
            let mut by_dense = rhs[..n].to_vec();
            skyline_cholesky_solve(&u, n, &skyline, &mut by_skyline);
            cholesky_solve(&dense, n, n, &mut by_dense);
            prop_assert_eq!(by_skyline, by_dense);
        }
    }
}
