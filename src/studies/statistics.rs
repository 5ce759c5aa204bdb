//! Descriptive statistics and the two inferential tools of the studies (DESIGN §8): a
//! percentile bootstrap confidence interval of a mean, and a paired sign-flip permutation test
//! of DC against DC-AA. Both take the caller's seeded RNG, so a report is the same bytes for a
//! seed.
//!
//! The unit is the operator, as in the paper's Table II, whose mean (SD) are over the operators'
//! own means (experts' DC completion 75.0 (16.7) % is the sample SD of 2/3, 2/3, 1, 2/3): each
//! operator does both methods, so the comparison is paired.

use rand::Rng;

/// Resamples of [`bootstrap_mean_ci`] in the studies.
pub const BOOTSTRAP_RESAMPLES: usize = 4000;
/// Paired tests enumerate every sign pattern up to this many pairs (2¹⁶ patterns), and draw
/// [`SIGN_FLIP_DRAWS`] random patterns beyond.
pub const EXACT_SIGN_FLIP_MAX_PAIRS: usize = 16;
pub const SIGN_FLIP_DRAWS: usize = 20_000;

/// Mean and sample standard deviation (n − 1; 0 for one value, NaN for none).
pub fn mean_sd(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// The `q`-quantile (0 ≤ q ≤ 1) of sorted values, linearly interpolated between order
/// statistics (type 7 of Hyndman & Fan 1996, R's default).
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// A 95 % percentile bootstrap interval of the mean of `values` from `resamples` resamples
/// with replacement (Efron & Tibshirani 1993, ch. 13). NaN bounds for no values.
pub fn bootstrap_mean_ci(values: &[f64], resamples: usize, rng: &mut impl Rng) -> (f64, f64) {
    if values.is_empty() || resamples == 0 {
        return (f64::NAN, f64::NAN);
    }
    let n = values.len();
    let mut means: Vec<f64> = (0..resamples)
        .map(|_| (0..n).map(|_| values[uniform_index(rng, n)]).sum::<f64>() / n as f64)
        .collect();
    means.sort_by(f64::total_cmp);
    (
        quantile_sorted(&means, 0.025),
        quantile_sorted(&means, 0.975),
    )
}

/// A uniform index in `0..n` by rejection (no modulo bias; a fixed stream for a seed).
fn uniform_index(rng: &mut impl Rng, n: usize) -> usize {
    let n = n as u64;
    let zone = u64::MAX - u64::MAX % n;
    loop {
        let x = rng.next_u64();
        if x < zone {
            return (x % n) as usize;
        }
    }
}

/// Two-sided p-value of a paired sign-flip permutation test of "the mean difference is 0":
/// under the null each difference is as likely negated, so the observed |mean| is ranked among
/// the |means| of sign-flipped copies (Good 2005, §3.6). Every pattern is enumerated for up to
/// [`EXACT_SIGN_FLIP_MAX_PAIRS`] pairs (then p is exact; with n pairs it is at least 2/2ⁿ
/// unless all differences are 0); beyond that `draws` random patterns give
/// `(1 + hits) / (1 + draws)`. `None` for no pairs.
pub fn paired_sign_flip_p(differences: &[f64], draws: usize, rng: &mut impl Rng) -> Option<f64> {
    let n = differences.len();
    if n == 0 {
        return None;
    }
    let observed = differences.iter().sum::<f64>().abs();
    // Ties within rounding count as "at least as extreme".
    let tolerance = 1e-12 * differences.iter().map(|d| d.abs()).sum::<f64>().max(1e-300);
    let extreme = |signs: u64| {
        let sum: f64 = differences
            .iter()
            .enumerate()
            .map(|(i, d)| if signs >> i & 1 == 1 { -d } else { *d })
            .sum();
        sum.abs() >= observed - tolerance
    };
    if n <= EXACT_SIGN_FLIP_MAX_PAIRS {
        let patterns = 1u64 << n;
        let hits = (0..patterns).filter(|&s| extreme(s)).count();
        Some(hits as f64 / patterns as f64)
    } else {
        let hits = (0..draws)
            .filter(|_| {
                let sum: f64 = differences
                    .iter()
                    .map(|d| if rng.next_u64() >> 63 == 1 { -d } else { *d })
                    .sum();
                sum.abs() >= observed - tolerance
            })
            .count();
        Some((1 + hits) as f64 / (1 + draws) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_papers_completion_sd_is_over_operators() {
        // Table II, experts by DC: 75.0 (16.7) %.
        let (mean, sd) = mean_sd(&[2.0 / 3.0, 2.0 / 3.0, 1.0, 2.0 / 3.0]);
        assert!((mean - 0.75).abs() < 1e-12);
        assert!((sd - 0.1667).abs() < 1e-4);
        // Novices: 58.3 (31.9) %.
        let (mean, sd) = mean_sd(&[1.0 / 3.0, 1.0 / 3.0, 1.0, 2.0 / 3.0]);
        assert!((mean - 0.5833).abs() < 1e-4);
        assert!((sd - 0.3191).abs() < 1e-4);
    }

    #[test]
    fn quantiles_interpolate_like_r_type_7() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&v, 0.0), 1.0);
        assert_eq!(quantile_sorted(&v, 1.0), 4.0);
        assert!((quantile_sorted(&v, 0.5) - 2.5).abs() < 1e-15);
        assert!((quantile_sorted(&v, 0.25) - 1.75).abs() < 1e-15);
    }

    #[test]
    fn four_operators_all_better_give_p_one_eighth() {
        // 16 sign patterns; only all-plus and all-minus are as extreme as the observed.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let p = paired_sign_flip_p(&[1.0, 2.0, 1.5, 0.5], SIGN_FLIP_DRAWS, &mut rng);
        assert_eq!(p, Some(2.0 / 16.0));
        assert_eq!(paired_sign_flip_p(&[], 10, &mut rng), None);
        assert_eq!(paired_sign_flip_p(&[0.0; 3], 10, &mut rng), Some(1.0));
    }

    #[test]
    fn many_pairs_use_random_patterns() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let shifted: Vec<f64> = (0..40).map(|i| 1.0 + 0.1 * f64::from(i % 7)).collect();
        let p = paired_sign_flip_p(&shifted, 2000, &mut rng).expect("pairs");
        assert!((p - 1.0 / 2001.0).abs() < 1e-15, "p = {p}");
        let centred: Vec<f64> = (0..40).map(|i| f64::from(i % 5) - 2.0).collect();
        let p = paired_sign_flip_p(&centred, 2000, &mut rng).expect("pairs");
        assert!(p > 0.9, "p = {p}");
    }

    #[test]
    fn bootstrap_interval_of_spread_values_is_near_the_normal_one() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let values: Vec<f64> = (0..200).map(|i| f64::from(i % 10)).collect();
        let (mean, sd) = mean_sd(&values);
        let (lo, hi) = bootstrap_mean_ci(&values, BOOTSTRAP_RESAMPLES, &mut rng);
        let half = 1.96 * sd / (values.len() as f64).sqrt();
        assert!(lo < mean && mean < hi);
        assert!(
            ((hi - lo) / 2.0 - half).abs() < 0.1 * half,
            "[{lo}, {hi}] vs ±{half}"
        );
    }
}
