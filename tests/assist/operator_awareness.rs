//! The operator's awareness model (DESIGN §7, src/operator/awareness.rs): the belief's bias and
//! noise grow with viewing distance as configured, the error of the hand-to-object offset
//! shrinks to the contact residual as the hand reaches the object, and the belief improves
//! after a failed attempt.

use nalgebra::Vector3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use teleassist::operator::awareness::LATERAL_NOISE_RATIO;
use teleassist::operator::{Awareness, AwarenessParams};

const DRAWS: u64 = 4000;

fn params(noise_per_metre: f64, contact: f64) -> AwarenessParams {
    AwarenessParams {
        depth_bias_fraction: 0.74,
        noise_per_metre,
        near_hand_shrink_distance_m: 0.3,
        learning_rate: 0.5,
        contact_judgement_m: contact,
        align_tolerance_m: 0.01,
        unlatch_turn_fraction: 0.7,
    }
}

fn operator(p: AwarenessParams, seed: u64) -> Awareness {
    Awareness::new(p, &mut ChaCha8Rng::seed_from_u64(seed))
}

/// The eye at the origin looking along +X at a point `d` away; the hand far from it.
fn far_view(d: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    (
        Vector3::zeros(),
        Vector3::new(d, 0.0, 0.0),
        Vector3::new(0.0, -5.0, 0.0),
    )
}

/// Mean and SD of one component of an error over [`DRAWS`] operators.
fn moments(
    p: AwarenessParams,
    error: impl Fn(&Awareness) -> Vector3<f64>,
    axis: usize,
) -> (f64, f64) {
    let values: Vec<f64> = (0..DRAWS).map(|s| error(&operator(p, s))[axis]).collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn depth_bias_grows_in_proportion_to_viewing_distance() {
    // Noise off: the error is the bias alone, (1 − β)·d toward the eye.
    for d in [0.5, 1.0, 2.0, 4.0] {
        let (eye, truth, _) = far_view(d);
        let error = operator(params(0.0, 0.0), 1).far_error(&truth, &eye);
        assert!((error.x + 0.26 * d).abs() < 1e-12, "d {d}: {error}");
        assert!(
            error.y.abs() < 1e-12 && error.z.abs() < 1e-12,
            "d {d}: {error}"
        );
    }
}

#[test]
fn belief_noise_grows_with_distance_depth_dominant() {
    let p = params(0.04, 0.0);
    for d in [0.5, 1.0, 2.0] {
        let (eye, truth, _) = far_view(d);
        let far = |a: &Awareness| a.far_error(&truth, &eye);
        let (mean, sd_depth) = moments(p, far, 0);
        let (_, sd_across) = moments(p, far, 1);
        let expected = 0.04 * d;
        assert!(
            (mean + 0.26 * d).abs() < 4.0 * expected / (DRAWS as f64).sqrt(),
            "d {d}: mean {mean}"
        );
        assert!(
            (sd_depth / expected - 1.0).abs() < 0.1,
            "d {d}: depth SD {sd_depth} vs {expected}"
        );
        assert!(
            (sd_across / (expected * LATERAL_NOISE_RATIO) - 1.0).abs() < 0.1,
            "d {d}: lateral SD {sd_across}"
        );
    }
}

#[test]
fn near_the_hand_only_the_contact_residual_remains() {
    let p = params(0.04, 0.012);
    for d in [0.6, 1.5] {
        let (eye, truth, _) = far_view(d);
        // Hand on the object: no bias, SD = contact judgement whatever the distance.
        let (mean, sd) = moments(p, |a| a.error(&truth, &eye, &truth), 0);
        assert!(
            mean.abs() < 4.0 * 0.012 / (DRAWS as f64).sqrt(),
            "d {d}: mean {mean}"
        );
        assert!((sd / 0.012 - 1.0).abs() < 0.1, "d {d}: SD {sd}");
        // The hand 0.15 m in front of the object on the line of sight, halfway into the shrink
        // distance: half the bias of their 0.15 m depth difference.
        let hand = truth - Vector3::new(0.15, 0.0, 0.0);
        let error = operator(params(0.0, 0.0), 1).error(&truth, &eye, &hand);
        assert!(
            (error.x + 0.5 * 0.26 * 0.15).abs() < 1e-12,
            "d {d}: {error}"
        );
        // Far from the object, the offset's error is the difference of the two far errors.
        let hand = Vector3::new(0.3, -0.6, -0.4);
        let a = operator(p, 9);
        let expected = a.far_error(&truth, &eye) - a.far_error(&hand, &eye);
        assert!((a.error(&truth, &eye, &hand) - expected).norm() < 1e-15);
    }
}

#[test]
fn the_latch_belief_moves_toward_full_travel_after_a_latched_push() {
    let mut a = operator(params(0.04, 0.01), 3);
    let mut previous = a.turn_fraction();
    assert_eq!(previous, 0.7);
    for _ in 0..5 {
        a.learn_from_latched_push();
        assert!(a.turn_fraction() > previous && a.turn_fraction() <= 1.0);
        assert!((1.0 - a.turn_fraction() - 0.5 * (1.0 - previous)).abs() < 1e-12);
        previous = a.turn_fraction();
    }
}

fn point() -> impl Strategy<Value = Vector3<f64>> {
    (-2.0..2.0f64, -2.0..2.0f64, 0.0..2.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// After a missed grasp the whole misjudgement shrinks by `1 − learning_rate`, wherever
    /// the eye, the object and the hand are: `1 − β` and both noise scales are each multiplied
    /// by it.
    #[test]
    fn a_missed_grasp_scales_the_belief_error_by_one_minus_the_learning_rate(
        eye in point(), truth in point(), hand in point(), seed in 0u64..1000,
        rate in 0.05..1.0f64, bias in 0.5..0.95f64,
    ) {
        prop_assume!((truth - eye).norm() > 0.05);
        let p = AwarenessParams { learning_rate: rate, depth_bias_fraction: bias, ..params(0.04, 0.012) };
        let mut a = operator(p, seed);
        let before = a.error(&truth, &eye, &hand);
        a.learn_from_missed_grasp();
        let after = a.error(&truth, &eye, &hand);
        prop_assert!((after - before * (1.0 - rate)).norm() <= 1e-12 * (1.0 + before.norm()));
        prop_assert!(after.norm() <= before.norm());
    }

    /// The offset's error never exceeds the far-field errors of its two ends and the contact
    /// residual: the hand's distance only mixes them.
    #[test]
    fn the_error_is_bounded_by_the_bias_and_noise_of_the_view(
        eye in point(), truth in point(), hand in point(), seed in 0u64..1000,
    ) {
        let d = (truth - eye).norm();
        let d_hand = (hand - eye).norm();
        prop_assume!(d > 0.05);
        let a = operator(params(0.04, 0.012), seed);
        let e = a.error(&truth, &eye, &hand);
        // |draw| ≤ 8 for each of the 6 normals (a larger one has probability < 1e-14).
        let bound = 0.26 * (d + d_hand) + 8.0 * 3f64.sqrt() * (0.04 * (d + d_hand) + 0.012);
        prop_assert!(e.norm() <= bound, "{} > {bound}", e.norm());
    }
}
