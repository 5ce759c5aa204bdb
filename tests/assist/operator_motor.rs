//! The operator's motor model (DESIGN §7): noise-free reaches follow the minimum-jerk profile
//! timed by Fitts' law, and each noise source, measured over 1000 seeded reaches, has the
//! standard deviation the operator's parameters declare. Reaches are deterministic and
//! rebuilding one into its buffer allocates nothing.

use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use teleassist::operator::{
    MotorModel, MotorParams, ReachError, TRACKER_RATE_HZ, TrackedReach, TrackingParams,
};
use teleassist::pose::{Pose, pose_from_parts, so3_exp, so3_log};

use crate::support::counting_alloc;

const REACHES: usize = 1000;

/// An operator with every noise source off: a = 0.1 s, b = 0.15 s/bit.
fn quiet() -> MotorModel {
    MotorModel::new(
        MotorParams {
            fitts_intercept_s: 0.1,
            fitts_slope_s_per_bit: 0.15,
            constant_noise_m: 0.0,
            constant_noise_rad: 0.0,
            signal_dependent_noise_s: 0.0,
            noise_correlation_s: 0.1,
            tremor_frequency_hz: 10.0,
            tremor_amplitude_m: 0.0,
            // Far above any speed here: Fitts' law alone sets the durations.
            peak_speed_m_per_s: 1e3,
        },
        TrackingParams {
            jitter_m: 0.0,
            jitter_rad: 0.0,
        },
    )
}

fn start() -> Pose {
    pose_from_parts(Vector3::new(0.3, -0.2, 1.0), UnitQuaternion::identity())
}

/// 0.3 m from `start` with a 0.6 rad turn: with W = 0.02 m, `MT = 0.1 + 0.15·log₂(16) = 0.7 s`.
fn goal() -> Pose {
    pose_from_parts(
        Vector3::new(0.3 + 0.18, -0.2 + 0.24, 1.0),
        so3_exp(&Vector3::new(0.0, 0.0, 0.6)),
    )
}

const WIDTH: f64 = 0.02;
const DISTANCE: f64 = 0.3;
const TURN: f64 = 0.6;

fn position(reach: &TrackedReach, k: usize) -> Vector3<f64> {
    reach.samples()[k].pose.translation.vector
}

/// Speeds at the interior samples by central differences of the tracked positions.
fn sampled_speeds(reach: &TrackedReach) -> Vec<f64> {
    let n = reach.samples().len();
    (1..n - 1)
        .map(|k| (position(reach, k + 1) - position(reach, k - 1)).norm() * TRACKER_RATE_HZ / 2.0)
        .collect()
}

/// Pooled per-axis SD (about zero mean) of a set of 3-vectors.
fn per_axis_sd(deviations: &[Vector3<f64>]) -> f64 {
    let sum_sq: f64 = deviations.iter().map(|d| d.norm_squared()).sum();
    (sum_sq / (3 * deviations.len()) as f64).sqrt()
}

/// Deviation of sample `k` of each noisy reach from the noise-free one (position, rotation
/// vector), over [`REACHES`] reaches from one seeded stream.
fn deviations_at(model: &MotorModel, k: usize) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let reference = quiet()
        .reach(&start(), &goal(), WIDTH, &mut ChaCha8Rng::seed_from_u64(0))
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(20240601);
    let mut reach = TrackedReach::default();
    let (mut dp, mut dr) = (Vec::new(), Vec::new());
    for _ in 0..REACHES {
        model
            .reach_into(&start(), &goal(), WIDTH, &mut rng, &mut reach)
            .unwrap();
        let (a, b) = (&reach.samples()[k].pose, &reference.samples()[k].pose);
        dp.push(a.translation.vector - b.translation.vector);
        dr.push(so3_log(&(a.rotation * b.rotation.inverse())));
    }
    (dp, dr)
}

fn middle_index(reach: &TrackedReach) -> usize {
    (0.5 * reach.duration_s() * TRACKER_RATE_HZ).round() as usize
}

fn assert_ratio(label: &str, measured: f64, expected: f64) {
    let ratio = measured / expected;
    println!("{label}: measured {measured:.6}, expected {expected:.6}, ratio {ratio:.4}");
    assert!((ratio - 1.0).abs() < 0.1, "{label}: ratio {ratio}");
}

#[test]
fn noise_free_reach_peaks_at_1_875_amplitude_over_duration() {
    let reach = quiet()
        .reach(&start(), &goal(), WIDTH, &mut ChaCha8Rng::seed_from_u64(1))
        .unwrap();
    assert!(
        (reach.duration_s() - 0.7).abs() < 1e-12,
        "{}",
        reach.duration_s()
    );
    let peak = sampled_speeds(&reach).into_iter().fold(0.0, f64::max);
    let ratio = peak / (1.875 * DISTANCE / reach.duration_s());
    println!("peak speed / (1.875 A/D) = {ratio:.5}");
    assert!((ratio - 1.0).abs() < 0.05, "ratio {ratio}");
}

#[test]
fn durations_follow_the_fitts_law() {
    let model = quiet();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    // (D, W, MT) with log₂(D/W + 1) a whole number of bits.
    for (distance, width, expected) in [
        (0.3, 0.02, 0.7),
        (0.07, 0.01, 0.55),
        (0.0, 0.05, 0.1),
        (0.62, 0.02, 0.85),
    ] {
        let goal = pose_from_parts(
            start().translation.vector + Vector3::new(0.0, distance, 0.0),
            UnitQuaternion::identity(),
        );
        let reach = model.reach(&start(), &goal, width, &mut rng).unwrap();
        assert!(
            (reach.duration_s() - expected).abs() < 1e-12,
            "D = {distance}: {}",
            reach.duration_s()
        );
        let samples = reach.samples();
        let last = samples.last().unwrap();
        // The last sample is the first one at or after the end, at rest on the goal.
        assert!(last.time_s >= expected - 1e-12 && last.time_s < expected + 1.0 / TRACKER_RATE_HZ);
        if samples.len() > 1 {
            assert!(samples[samples.len() - 2].time_s < expected);
        }
        assert!((last.pose.translation.vector - goal.translation.vector).norm() < 1e-12);
        assert_eq!(samples[0].pose, start());
        // Arrival: the hand is within 1 % of the distance of the goal only in the final
        // 1/90 s-sampled stretch the minimum-jerk profile predicts (s(τ) ≥ 0.99 ⇔ τ ≥ 0.8 7…).
        if distance > 0.0 {
            let first_close = samples
                .iter()
                .position(|s| {
                    (s.pose.translation.vector - goal.translation.vector).norm() <= 0.01 * distance
                })
                .unwrap();
            let tau = samples[first_close].time_s / expected;
            let tau_before = samples[first_close - 1].time_s / expected;
            let s = |t: f64| t * t * t * (10.0 - 15.0 * t + 6.0 * t * t);
            assert!(s(tau) >= 0.99 - 1e-12 && s(tau_before) < 0.99, "τ = {tau}");
        }
    }
}

#[test]
fn constant_noise_gives_the_endpoint_scatter() {
    let mut model = quiet();
    model.motor.constant_noise_m = 0.004;
    model.motor.constant_noise_rad = 0.02;
    let last = quiet()
        .reach(&start(), &goal(), WIDTH, &mut ChaCha8Rng::seed_from_u64(0))
        .unwrap()
        .samples()
        .len()
        - 1;
    let (dp, dr) = deviations_at(&model, last);
    assert_ratio(
        "endpoint position SD / constant_noise_m",
        per_axis_sd(&dp),
        0.004,
    );
    assert_ratio(
        "endpoint orientation SD / constant_noise_rad",
        per_axis_sd(&dr),
        0.02,
    );
    // Still a reach from rest at the start.
    let (dp0, _) = deviations_at(&model, 0);
    assert!(dp0.iter().all(|d| d.norm() < 1e-12));
}

#[test]
fn signal_dependent_noise_grows_with_speed() {
    let mut model = quiet();
    model.motor.signal_dependent_noise_s = 0.01;
    let reference = quiet()
        .reach(&start(), &goal(), WIDTH, &mut ChaCha8Rng::seed_from_u64(0))
        .unwrap();
    let mid = middle_index(&reference);
    let speed = sampled_speeds(&reference)[mid - 1];
    let angular_speed = so3_log(
        &(reference.samples()[mid + 1].pose.rotation
            * reference.samples()[mid - 1].pose.rotation.inverse()),
    )
    .norm()
        * TRACKER_RATE_HZ
        / 2.0;
    println!(
        "speed at the middle sample {speed:.4} m/s, {angular_speed:.4} rad/s (peak {:.4}, {:.4})",
        1.875 * DISTANCE / 0.7,
        1.875 * TURN / 0.7
    );
    let (dp, dr) = deviations_at(&model, mid);
    assert_ratio(
        "position deviation SD at peak speed / (k·|v|)",
        per_axis_sd(&dp),
        0.01 * speed,
    );
    assert_ratio(
        "orientation deviation SD at peak speed / (k·|ω|)",
        per_axis_sd(&dr),
        0.01 * angular_speed,
    );
    // At rest at both ends the signal-dependent noise vanishes.
    for k in [0, reference.samples().len() - 1] {
        let (dp, dr) = deviations_at(&model, k);
        assert!(dp.iter().chain(&dr).all(|d| d.norm() < 1e-12), "sample {k}");
    }
}

#[test]
fn tracking_jitter_is_white_with_the_declared_sd() {
    let mut model = quiet();
    model.tracking.jitter_m = 0.0005;
    model.tracking.jitter_rad = 0.001;
    let (dp, dr) = deviations_at(&model, 20);
    assert_ratio("position jitter SD / jitter_m", per_axis_sd(&dp), 0.0005);
    assert_ratio(
        "orientation jitter SD / jitter_rad",
        per_axis_sd(&dr),
        0.001,
    );
    // Consecutive samples are uncorrelated.
    let (next, _) = deviations_at(&model, 21);
    let lag1: f64 = dp.iter().zip(&next).map(|(a, b)| a.dot(b)).sum::<f64>()
        / (dp.iter().map(|a| a.norm_squared()).sum::<f64>());
    println!("lag-1 autocorrelation of the jitter: {lag1:.4}");
    assert!(lag1.abs() < 0.1, "{lag1}");
}

#[test]
fn tremor_has_the_declared_amplitude_and_frequency() {
    let mut model = quiet();
    model.motor.tremor_amplitude_m = 0.0003;
    model.motor.tremor_frequency_hz = 10.0;
    // A sinusoid of random phase has SD amplitude / √2.
    let (dp, dr) = deviations_at(&model, 31);
    assert_ratio(
        "tremor SD / (amplitude/√2)",
        per_axis_sd(&dp),
        0.0003 / 2f64.sqrt(),
    );
    assert!(dr.iter().all(|d| d.norm() < 1e-12), "tremor is positional");
    // Frequency: a 2 s hold (D = 0, MT = a) crosses zero twice per period on each axis.
    model.motor.fitts_intercept_s = 2.0;
    let hold = model
        .reach(&start(), &start(), WIDTH, &mut ChaCha8Rng::seed_from_u64(3))
        .unwrap();
    for axis in 0..3 {
        let x: Vec<f64> = hold
            .samples()
            .iter()
            .map(|s| s.pose.translation.vector[axis] - start().translation.vector[axis])
            .collect();
        let crossings = x
            .windows(2)
            .filter(|w| w[0].signum() != w[1].signum())
            .count();
        println!("axis {axis}: {crossings} zero crossings in 2 s (expected 40)");
        assert!((39..=41).contains(&crossings), "{crossings}");
    }
}

#[test]
fn all_noise_sources_add_in_variance() {
    let mut model = quiet();
    model.motor.constant_noise_m = 0.004;
    model.motor.signal_dependent_noise_s = 0.01;
    model.motor.tremor_amplitude_m = 0.0003;
    model.tracking.jitter_m = 0.0005;
    let reference = quiet()
        .reach(&start(), &goal(), WIDTH, &mut ChaCha8Rng::seed_from_u64(0))
        .unwrap();
    let mid = middle_index(&reference);
    let tau = reference.samples()[mid].time_s / reference.duration_s();
    let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    // Planned speed of the aimed move: the aim offset changes it by under 2 % at these sizes.
    let speed = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) * DISTANCE / reference.duration_s();
    let expected = ((s * 0.004f64).powi(2)
        + (0.01 * speed).powi(2)
        + 0.0003f64.powi(2) / 2.0
        + 0.0005f64.powi(2))
    .sqrt();
    let (dp, _) = deviations_at(&model, mid);
    assert_ratio(
        "combined deviation SD at peak speed / predicted",
        per_axis_sd(&dp),
        expected,
    );
}

#[test]
fn reaches_are_deterministic_in_the_seed() {
    let mut model = quiet();
    model.motor.constant_noise_m = 0.004;
    model.motor.signal_dependent_noise_s = 0.01;
    model.motor.tremor_amplitude_m = 0.0003;
    model.tracking.jitter_m = 0.0005;
    let run = |seed| {
        model
            .reach(
                &start(),
                &goal(),
                WIDTH,
                &mut ChaCha8Rng::seed_from_u64(seed),
            )
            .unwrap()
    };
    let (a, b, c) = (run(5), run(5), run(6));
    assert_eq!(a, b);
    assert_ne!(a.samples()[10].pose, c.samples()[10].pose);
}

#[test]
fn rebuilding_a_reach_into_its_buffer_allocates_nothing() {
    let mut model = quiet();
    model.motor.signal_dependent_noise_s = 0.01;
    model.tracking.jitter_m = 0.0005;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut reach = TrackedReach::default();
    model
        .reach_into(&start(), &goal(), WIDTH, &mut rng, &mut reach)
        .unwrap();
    let allocations = counting_alloc::allocations_during(|| {
        for _ in 0..10 {
            model
                .reach_into(&start(), &goal(), WIDTH, &mut rng, &mut reach)
                .unwrap();
            std::hint::black_box(reach.pose_at(0.35));
        }
    });
    assert_eq!(allocations, 0);
}

#[test]
fn pose_at_holds_the_latest_tracker_sample() {
    let reach = quiet()
        .reach(&start(), &goal(), WIDTH, &mut ChaCha8Rng::seed_from_u64(8))
        .unwrap();
    let s = reach.samples();
    assert_eq!(reach.pose_at(-1.0), s[0].pose);
    assert_eq!(reach.pose_at(10.0 / 90.0), s[10].pose);
    assert_eq!(reach.pose_at(10.5 / 90.0), s[10].pose);
    assert_eq!(reach.pose_at(5.0), s[s.len() - 1].pose);
    assert_eq!(TrackedReach::default().pose_at(0.5), Pose::identity());
}

#[test]
fn impossible_reaches_are_errors() {
    let model = quiet();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut out = TrackedReach::default();
    assert_eq!(
        model.reach_into(&start(), &goal(), 0.0, &mut rng, &mut out),
        Err(ReachError::TargetWidth(0.0))
    );
    assert!(matches!(
        model.reach(&start(), &goal(), f64::NAN, &mut rng),
        Err(ReachError::TargetWidth(_))
    ));
    let bad = pose_from_parts(Vector3::new(f64::NAN, 0.0, 0.0), UnitQuaternion::identity());
    assert_eq!(
        model.reach(&start(), &bad, WIDTH, &mut rng),
        Err(ReachError::NonFinitePose)
    );
    // A degenerate width: 995 bits at 1 s/bit is no movement.
    let mut slow = model;
    slow.motor.fitts_slope_s_per_bit = 1.0;
    assert!(matches!(
        slow.reach(&start(), &goal(), 1e-300, &mut rng),
        Err(ReachError::TooLong(_))
    ));
    assert_eq!(
        out,
        TrackedReach::default(),
        "a failed reach leaves its buffer untouched"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn noise_free_reaches_start_and_end_at_rest_for_any_move(
        dx in -1.0..1.0f64, dy in -1.0..1.0f64, dz in -1.0..1.0f64,
        rx in -2.0..2.0f64, ry in -2.0..2.0f64, rz in -2.0..2.0f64,
        a in 0.1..0.3f64, b in 0.05..0.25f64, width in 0.005..0.05f64,
    ) {
        let mut model = quiet();
        model.motor.fitts_intercept_s = a;
        model.motor.fitts_slope_s_per_bit = b;
        let delta = Vector3::new(dx, dy, dz);
        let goal = pose_from_parts(start().translation.vector + delta, so3_exp(&Vector3::new(rx, ry, rz)));
        let reach = model.reach(&start(), &goal, width, &mut ChaCha8Rng::seed_from_u64(0)).unwrap();
        let n = reach.samples().len();
        let duration = reach.duration_s();
        prop_assert!((duration - (a + b * (delta.norm() / width + 1.0).log2())).abs() < 1e-12);
        prop_assert_eq!(reach.samples()[0].pose, start());
        let end = &reach.samples()[n - 1].pose;
        prop_assert!((end.translation.vector - goal.translation.vector).norm() < 1e-12);
        prop_assert!(end.rotation.angle_to(&goal.rotation) < 1e-9);
        // At rest at both ends: s(τ) ≤ 10τ³ and 1 − s(1 − τ) ≤ 10τ³, so the first and the last
        // step move at most 10 (Δt/MT)³ of the distance.
        let bound = 10.0 * (1.0 / (TRACKER_RATE_HZ * duration)).powi(3) * delta.norm() + 1e-12;
        prop_assert!((position(&reach, 1) - position(&reach, 0)).norm() <= bound);
        let tau_before_end = reach.samples()[n - 2].time_s / duration;
        let last_step_bound = 10.0 * (1.0 - tau_before_end).powi(3) * delta.norm() + 1e-12;
        prop_assert!((position(&reach, n - 1) - position(&reach, n - 2)).norm() <= last_step_bound);
        // Peak speed 1.875 A / MT.
        if delta.norm() > 0.1 {
            let peak = sampled_speeds(&reach).into_iter().fold(0.0, f64::max);
            let ratio = peak / (1.875 * delta.norm() / duration);
            prop_assert!((ratio - 1.0).abs() < 0.05, "ratio {}", ratio);
        }
    }
}

#[test]
fn reaches_are_paced_by_the_operators_peak_speed_when_fitts_would_be_faster() {
    let mut model = quiet();
    model.motor.peak_speed_m_per_s = 0.3;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // 0.3 m and 0.6 rad: paced 1.875·(0.3 + 0.1·0.6)/0.3 = 2.25 s, Fitts 0.7 s.
    let reach = model.reach(&start(), &goal(), WIDTH, &mut rng).unwrap();
    assert!(
        (reach.duration_s() - 2.25).abs() < 1e-12,
        "{}",
        reach.duration_s()
    );
    let peak = sampled_speeds(&reach).into_iter().fold(0.0, f64::max);
    assert!(peak <= 0.3 * 1.001, "peak speed {peak} m/s");
    assert!(
        peak >= 0.3 * 0.95 * DISTANCE / (DISTANCE + 0.06),
        "peak speed {peak} m/s"
    );
    // A 2 cm nudge: Fitts' law (0.1 + 0.15·log₂2 = 0.25 s) is slower than the pace (0.125 s).
    let near = pose_from_parts(
        start().translation.vector + Vector3::new(0.02, 0.0, 0.0),
        start().rotation,
    );
    let nudge = model.reach(&start(), &near, WIDTH, &mut rng).unwrap();
    assert!(
        (nudge.duration_s() - 0.25).abs() < 1e-12,
        "{}",
        nudge.duration_s()
    );
}
