//! Laws of the study statistics (src/studies/statistics.rs) as properties: the bootstrap interval
//! of a mean stays within the data and is ordered, and the paired sign-flip test is a
//! probability that does not care about the sign convention or the unit of the differences.

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use teleassist::studies::statistics::{
    EXACT_SIGN_FLIP_MAX_PAIRS, bootstrap_mean_ci, mean_sd, paired_sign_flip_p,
};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn bootstrap_interval_is_ordered_and_inside_the_data(
        values in prop::collection::vec(-100.0f64..100.0, 1..30),
        seed in any::<u64>(),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = bootstrap_mean_ci(&values, 500, &mut rng);
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        prop_assert!(lo <= hi);
        prop_assert!(lo >= min - 1e-9 && hi <= max + 1e-9, "[{lo}, {hi}] outside [{min}, {max}]");
        // Same seed, same interval.
        let again = bootstrap_mean_ci(&values, 500, &mut ChaCha8Rng::seed_from_u64(seed));
        prop_assert_eq!((lo, hi), again);
    }

    #[test]
    fn constant_data_has_a_point_interval(c in -50.0f64..50.0, n in 1usize..20, seed in any::<u64>()) {
        let values = vec![c; n];
        let (lo, hi) = bootstrap_mean_ci(&values, 200, &mut ChaCha8Rng::seed_from_u64(seed));
        prop_assert!((lo - c).abs() <= 1e-12 * c.abs().max(1.0) && (hi - c).abs() <= 1e-12 * c.abs().max(1.0));
        let (mean, sd) = mean_sd(&values);
        prop_assert!((mean - c).abs() <= 1e-12 * c.abs().max(1.0));
        prop_assert!(sd <= 1e-9 * c.abs().max(1.0));
    }

    #[test]
    fn sign_flip_p_is_a_probability_blind_to_sign_and_unit(
        differences in prop::collection::vec(-10.0f64..10.0, 1..=EXACT_SIGN_FLIP_MAX_PAIRS),
        scale in 0.01f64..100.0,
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let p = paired_sign_flip_p(&differences, 100, &mut rng).expect("pairs");
        let n = differences.len() as i32;
        prop_assert!(p > 0.0 && p <= 1.0);
        // At least the observed pattern and its mirror image are as extreme.
        prop_assert!(p >= 2.0 / 2f64.powi(n) - 1e-15);
        let negated: Vec<f64> = differences.iter().map(|d| -d).collect();
        prop_assert_eq!(paired_sign_flip_p(&negated, 100, &mut rng), Some(p));
        let scaled: Vec<f64> = differences.iter().map(|d| d * scale).collect();
        prop_assert_eq!(paired_sign_flip_p(&scaled, 100, &mut rng), Some(p));
    }

    #[test]
    fn sd_ignores_a_shift_and_scales_with_the_unit(
        values in prop::collection::vec(-10.0f64..10.0, 2..30),
        shift in -100.0f64..100.0,
        scale in 0.1f64..10.0,
    ) {
        let (mean, sd) = mean_sd(&values);
        let moved: Vec<f64> = values.iter().map(|v| scale * v + shift).collect();
        let (moved_mean, moved_sd) = mean_sd(&moved);
        prop_assert!((moved_mean - (scale * mean + shift)).abs() < 1e-9);
        prop_assert!((moved_sd - scale * sd).abs() < 1e-9);
    }
}
