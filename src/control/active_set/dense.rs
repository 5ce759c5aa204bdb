//! The dense kernels of [`super::ActiveSetQp`]: dot products with a fixed summation order,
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
