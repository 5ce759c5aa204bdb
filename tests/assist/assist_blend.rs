//! Laws of the ProMP-to-template blending (paper eqs. 9–10, DESIGN §5.4).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use teleassist::assist::{BlendProfile, Normalization, Sigmoid, blend_pose, find_b};
use teleassist::pose::{geodesic_angle, so3_exp};

/// The paper's conditions checked independently of the library: eq. 10 written out, evaluated
/// on a fine grid of [0, 1].
fn meets_paper_conditions_on_a_grid(a: f64, b: f64, c: f64, normalization: Normalization) -> bool {
    let logistic = |x: f64| 1.0 / (1.0 + a * (-b * (x - c)).exp());
    let alpha = |x: f64| match normalization {
        Normalization::Raw => logistic(x),
        Normalization::Normalized => {
            (logistic(x) - logistic(0.0)) / (logistic(1.0) - logistic(0.0))
        }
    };
    let grid: Vec<f64> = (0..=2000).map(|i| alpha(i as f64 / 2000.0)).collect();
    let finite = grid.iter().all(|v| v.is_finite());
    let inside = grid.iter().all(|v| (0.0..=1.0).contains(v));
    let non_decreasing = grid.windows(2).all(|w| w[1] >= w[0]);
    let band = alpha(0.7) > 0.8 && alpha(0.7) < 0.9;
    finite && inside && non_decreasing && alpha(0.0) == 0.0 && alpha(1.0) == 1.0 && band
}

fn pose(position: [f64; 3], rotation_vector: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        so3_exp(&Vector3::from(rotation_vector)),
    )
}

fn coordinate() -> impl Strategy<Value = [f64; 3]> {
    [-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0]
}

fn rotation_vector() -> impl Strategy<Value = [f64; 3]> {
    // Below π in norm, so the slerp arc is unique.
    [-1.7f64..1.7, -1.7f64..1.7, -1.7f64..1.7]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn normalized_alpha_is_non_decreasing_and_exact_at_the_ends(
        log_a in -4.0f64..4.0,
        b in 0.01f64..60.0,
        c in -1.0f64..2.0,
    ) {
        let profile = BlendProfile {
            sigmoid: Sigmoid { a: log_a.exp(), b, c },
            normalization: Normalization::Normalized,
            samples: 25,
        };
        // A sigmoid far outside [0, 1] is flat in floating point and is refused, not blended.
        prop_assume!(profile.validate().is_ok());
        prop_assert_eq!(profile.alpha(0.0), 0.0);
        prop_assert_eq!(profile.alpha(1.0), 1.0);
        let mut previous = 0.0;
        for i in 0..=1000 {
            let value = profile.alpha(i as f64 / 1000.0);
            prop_assert!(value >= previous && value <= 1.0, "α({}) = {} after {}", i, value, previous);
            previous = value;
        }
    }

    #[test]
    fn validator_accepts_exactly_the_profiles_meeting_the_paper_conditions(
        a in -3.0f64..6.0,
        b in -40.0f64..40.0,
        c in -1.0f64..2.0,
        normalized in any::<bool>(),
    ) {
        let normalization = if normalized { Normalization::Normalized } else { Normalization::Raw };
        let profile = BlendProfile { sigmoid: Sigmoid { a, b, c }, normalization, samples: 25 };
        prop_assert_eq!(
            profile.meets_paper_conditions(),
            meets_paper_conditions_on_a_grid(a, b, c, normalization),
            "a = {}, b = {}, c = {}, {:?}: violations {:?}",
            a, b, c, normalization,
            profile.validate().map(|()| profile.paper_violations()),
        );
    }

    #[test]
    fn found_b_puts_alpha_07_on_the_target(
        log_a in -2.0f64..2.0,
        c in -0.5f64..0.6,
        target in 0.805f64..0.895,
    ) {
        let a = log_a.exp();
        let b = find_b(a, c, target).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let profile = BlendProfile {
            sigmoid: Sigmoid { a, b, c },
            normalization: Normalization::Normalized,
            samples: 25,
        };
        prop_assert!((profile.alpha(0.7) - target).abs() < 1e-9, "α(0.7) = {}", profile.alpha(0.7));
        prop_assert!(profile.meets_paper_conditions());
    }

    #[test]
    fn blended_pose_lies_on_the_segment_and_the_slerp_arc(
        p0 in coordinate(), p1 in coordinate(),
        r0 in rotation_vector(), r1 in rotation_vector(),
        alpha in 0.0f64..1.0,
    ) {
        let (promp, template) = (pose(p0, r0), pose(p1, r1));
        let blended = blend_pose(&promp, &template, alpha);
        let (a, b, y) = (
            promp.translation.vector,
            template.translation.vector,
            blended.translation.vector,
        );
        // On the segment: the distances to both ends add up to its length, split by α.
        let length = (b - a).norm();
        prop_assert!(((y - a).norm() + (b - y).norm() - length).abs() < 1e-12);
        prop_assert!(((y - a).norm() - alpha * length).abs() < 1e-12);
        // On the geodesic arc: the angles to both ends add up to the arc's, split by α.
        let arc = geodesic_angle(&promp.rotation, &template.rotation);
        let to_start = geodesic_angle(&promp.rotation, &blended.rotation);
        let to_end = geodesic_angle(&blended.rotation, &template.rotation);
        prop_assert!((to_start + to_end - arc).abs() < 1e-9, "{} + {} vs {}", to_start, to_end, arc);
        prop_assert!((to_start - alpha * arc).abs() < 1e-9);
    }

    #[test]
    fn blended_tail_starts_on_the_promp_and_ends_on_the_template(
        len in 1usize..80,
        samples in 1usize..40,
        start in coordinate(), end in coordinate(),
        r_start in rotation_vector(), r_end in rotation_vector(), r_template in rotation_vector(),
        template_position in coordinate(),
    ) {
        let (first, last) = (pose(start, r_start), pose(end, r_end));
        let reference: Vec<Isometry3<f64>> = (0..len)
            .map(|k| {
                let t = if len == 1 { 0.0 } else { k as f64 / (len - 1) as f64 };
                teleassist::pose::interpolate_pose(&first, &last, t)
            })
            .collect();
        let template = pose(template_position, r_template);
        let profile = BlendProfile { samples, ..BlendProfile::paper() };
        let mut blended = reference.clone();
        profile.blend_tail(&mut blended, &template);
        let span = samples.min(len - 1);
        let first_blended = len - 1 - span;
        // Untouched before the window, the ProMP at its first sample, the template at the last.
        for k in 0..first_blended {
            prop_assert_eq!(blended[k], reference[k]);
        }
        if span > 0 {
            let start = &blended[first_blended];
            prop_assert!((start.translation.vector - reference[first_blended].translation.vector).norm() < 1e-12);
            prop_assert!(geodesic_angle(&start.rotation, &reference[first_blended].rotation) < 1e-9);
        }
        let end = &blended[len - 1];
        prop_assert!((end.translation.vector - template.translation.vector).norm() < 1e-12);
        prop_assert!(geodesic_angle(&end.rotation, &template.rotation) < 1e-9);
    }
}

#[test]
fn ihmc_profile_runs_with_its_published_parameters() {
    let ihmc = BlendProfile::ihmc();
    assert!(ihmc.validate().is_ok());
    assert_eq!(ihmc.samples, 25);
    assert!(!ihmc.meets_paper_conditions());
    // Raw logistic: α(0) = 1 / (1 + 4 e^{3.6}).
    assert!((ihmc.alpha(0.0) - 1.0 / (1.0 + 4.0 * 3.6f64.exp())).abs() < 1e-15);
    let mut reference = vec![Isometry3::identity(); 30];
    let template =
        Isometry3::from_parts(Translation3::new(0.1, 0.0, 0.0), UnitQuaternion::identity());
    ihmc.blend_tail(&mut reference, &template);
    // The raw profile does not start exactly on the ProMP: 0.68 % of the way already.
    assert!(reference[4].translation.x > 0.0 && reference[4].translation.x < 1e-3);
}

#[test]
fn invalid_profiles_are_refused_with_the_field() {
    let mut profile = BlendProfile::paper();
    profile.sigmoid.b = 0.0;
    assert!(profile.validate().unwrap_err().to_string().contains("`b`"));
    profile.sigmoid.b = 5.0;
    profile.sigmoid.a = -2.0;
    profile.sigmoid.c = 0.3; // pole at 0.3 + ln 2 / 5 ≈ 0.44
    assert!(profile.validate().unwrap_err().to_string().contains("pole"));
    profile.sigmoid.a = f64::NAN;
    assert!(profile.validate().is_err());
    let flat = BlendProfile {
        sigmoid: Sigmoid {
            a: 1.0,
            b: 50.0,
            c: -20.0,
        },
        ..BlendProfile::paper()
    };
    assert!(flat.validate().unwrap_err().to_string().contains("flat"));
    assert!(find_b(1.0, 0.5, 1.5).is_err());
    assert!(find_b(f64::INFINITY, 0.5, 0.85).is_err());
}
