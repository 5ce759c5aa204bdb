//! Operator profiles (DESIGN §7, §9): the shipped populations load, sampling an operator is a
//! pure function of the profile and the seed, draws follow the declared distributions, and
//! every broken file under `tests/data/bad-operators/` gets its specific problem with field
//! and line.

use std::path::PathBuf;

use teleassist::operator::{Distribution, OperatorProfile, Problem, load_profile};

use crate::support::root;

fn shipped(name: &str) -> OperatorProfile {
    let path = root().join("operators").join(format!("{name}.toml"));
    load_profile(&path).unwrap_or_else(|e| panic!("{e}"))
}

const SHIPPED: [&str; 3] = ["expert", "novice", "demonstrator"];

#[test]
fn shipped_profiles_load_and_their_draws_lie_in_every_domain() {
    for name in SHIPPED {
        let profile = shipped(name);
        assert_eq!(profile.name, name);
        for seed in 0..200 {
            let operator = profile.sample(seed);
            assert!(operator.in_domain(), "{name} seed {seed}: {operator:?}");
        }
    }
}

#[test]
fn sampling_is_a_pure_function_of_profile_and_seed() {
    let profile = shipped("novice");
    for seed in [0, 1, 7, u64::MAX] {
        assert_eq!(profile.sample(seed), profile.sample(seed));
    }
    let a = profile.sample(1);
    let b = profile.sample(2);
    // Every non-fixed parameter differs between two seeds (continuous draws).
    assert_ne!(a.motor.fitts_intercept_s, b.motor.fitts_intercept_s);
    assert_ne!(a.motor.fitts_slope_s_per_bit, b.motor.fitts_slope_s_per_bit);
    assert_ne!(a.timing.reaction_time_s, b.timing.reaction_time_s);
    assert_ne!(a.awareness.learning_rate, b.awareness.learning_rate);
    // Fixed parameters do not.
    assert_eq!(a.tracking.jitter_m, b.tracking.jitter_m);
    // Bit-identical across runs of the same seed, field by field.
    let c = profile.sample(1);
    assert_eq!(
        a.motor.constant_noise_m.to_bits(),
        c.motor.constant_noise_m.to_bits()
    );
}

/// Sample mean and SD of one parameter over `n` operators.
fn moments(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = values.collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn operator_draws_match_the_population_mean_and_sd() {
    let n = 4000;
    for name in ["expert", "novice"] {
        let p = shipped(name);
        let draws: Vec<_> = (0..n).map(|seed| p.sample(seed)).collect();
        let cases: [(&str, Distribution, Vec<f64>); 4] = [
            (
                "fitts_slope_s_per_bit (normal)",
                p.motor.fitts_slope_s_per_bit,
                draws
                    .iter()
                    .map(|o| o.motor.fitts_slope_s_per_bit)
                    .collect(),
            ),
            (
                "constant_noise_m (lognormal)",
                p.motor.constant_noise_m,
                draws.iter().map(|o| o.motor.constant_noise_m).collect(),
            ),
            (
                "learning_rate (uniform)",
                p.awareness.learning_rate,
                draws.iter().map(|o| o.awareness.learning_rate).collect(),
            ),
            (
                "reaction_time_s (normal)",
                p.timing.reaction_time_s,
                draws.iter().map(|o| o.timing.reaction_time_s).collect(),
            ),
        ];
        for (label, distribution, values) in cases {
            let (mean, sd) = moments(values.into_iter());
            let sd_ratio = sd / distribution.sd();
            println!(
                "{name} {label}: mean {mean:.5} (population {:.5}), SD ratio {sd_ratio:.4}",
                distribution.mean()
            );
            assert!(
                (mean / distribution.mean() - 1.0).abs() < 0.02,
                "{name} {label}: mean {mean}"
            );
            assert!(
                (sd_ratio - 1.0).abs() < 0.1,
                "{name} {label}: SD ratio {sd_ratio}"
            );
        }
    }
}

#[test]
fn novices_are_slower_and_more_variable_than_experts() {
    let (e, n) = (shipped("expert"), shipped("novice"));
    assert!(n.motor.fitts_slope_s_per_bit.mean() > e.motor.fitts_slope_s_per_bit.mean());
    assert!(n.motor.fitts_intercept_s.mean() > e.motor.fitts_intercept_s.mean());
    assert!(n.timing.reaction_time_s.mean() > e.timing.reaction_time_s.mean());
    assert!(n.timing.reaction_time_s.sd() > e.timing.reaction_time_s.sd());
    assert!(n.motor.constant_noise_m.mean() > e.motor.constant_noise_m.mean());
    assert!(n.timing.trial_variability_cv.mean() > e.timing.trial_variability_cv.mean());
}

/// One committed broken file and the one problem it must give.
struct BadFile {
    file: &'static str,
    /// Field path (semantic errors) or enclosing TOML table (syntax and schema errors).
    field: &'static str,
    /// A text on the line the problem must name.
    line_with: &'static str,
    /// Every one of these must appear in the problem's expectation text.
    expected: &'static [&'static str],
}

const BAD_FILES: &[BadFile] = &[
    BadFile {
        file: "missing-field.toml",
        field: "[tracking]",
        line_with: "[tracking]",
        expected: &["missing field", "jitter_rad"],
    },
    BadFile {
        file: "unknown-field.toml",
        field: "[motor]",
        line_with: "tremor_colour",
        expected: &["unknown field", "tremor_colour"],
    },
    BadFile {
        file: "wrong-type.toml",
        field: "[timing]",
        line_with: "\"fast\"",
        expected: &["invalid type", "\"fast\"", "f64"],
    },
    BadFile {
        file: "negative-sd.toml",
        field: "motor.fitts_slope_s_per_bit.normal.sd",
        line_with: "fitts_slope_s_per_bit",
        expected: &["-0.015", "positive"],
    },
    BadFile {
        file: "sd-on-fixed.toml",
        field: "[tracking]",
        line_with: "jitter_m",
        expected: &["unknown field", "`sd`", "fixed"],
    },
    BadFile {
        file: "two-distributions.toml",
        field: "motor.noise_correlation_s",
        line_with: "noise_correlation_s",
        expected: &["exactly one of", "found 2"],
    },
    BadFile {
        file: "normal-reaches-below-zero.toml",
        field: "timing.reaction_time_s.normal.sd",
        line_with: "reaction_time_s",
        expected: &["mean ± 3 sd", "(0, ∞)"],
    },
    BadFile {
        file: "learning-rate-above-one.toml",
        field: "awareness.learning_rate.uniform.high",
        line_with: "learning_rate",
        expected: &["1.5", "(0, 1]"],
    },
    BadFile {
        file: "lognormal-zero-sigma.toml",
        field: "motor.fitts_intercept_s.lognormal.sigma",
        line_with: "fitts_intercept_s",
        expected: &["0 is not a positive", "fixed"],
    },
];

fn bad_dir() -> PathBuf {
    root().join("tests/data/bad-operators")
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle) && !l.trim_start().starts_with('#'))
        .unwrap_or_else(|| panic!("{needle:?} not in the file"))
        + 1
}

fn assert_is_the_expected_problem(case: &BadFile, text: &str, p: &Problem) {
    assert_eq!(p.field, case.field, "{}: {p}", case.file);
    assert_eq!(
        p.line,
        Some(line_of(text, case.line_with)),
        "{}: {p}",
        case.file
    );
    for needle in case.expected {
        assert!(
            p.expected.contains(needle),
            "{}: {needle:?} not in {p}",
            case.file
        );
    }
}

#[test]
fn every_bad_operator_file_is_checked() {
    let mut on_disk: Vec<String> = std::fs::read_dir(bad_dir())
        .expect("tests/data/bad-operators")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = BAD_FILES.iter().map(|c| c.file.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed);
}

#[test]
fn each_bad_operator_file_gets_its_specific_problem() {
    for case in BAD_FILES {
        let path = bad_dir().join(case.file);
        let text = std::fs::read_to_string(&path).expect("committed file");
        let error = load_profile(&path).expect_err(case.file);
        let message = error.to_string();
        println!("{message}");
        assert!(
            message.contains(case.file),
            "error does not name the file: {message}"
        );
        let problems = error.problems();
        assert_eq!(problems.len(), 1, "{}: {message}", case.file);
        assert_is_the_expected_problem(case, &text, &problems[0]);
    }
}

#[test]
fn every_problem_of_a_file_is_reported() {
    let path = root().join("operators/expert.toml");
    let text = std::fs::read_to_string(&path)
        .expect("shipped profile")
        .replace("sd = 0.02 }", "sd = -0.02 }")
        .replace("{ fixed = 0.15 }", "{ fixed = -0.15 }")
        .replace("{ low = 0.4, high = 0.8 }", "{ low = 0.8, high = 0.4 }");
    let error = teleassist::operator::parse_profile(&text, &path).expect_err("three problems");
    let fields: Vec<&str> = error.problems().iter().map(|p| p.field.as_str()).collect();
    assert_eq!(
        fields,
        [
            "motor.fitts_intercept_s.normal.sd",
            "timing.trial_variability_cv.fixed",
            "awareness.learning_rate.uniform.high",
        ],
        "{error}"
    );
    assert!(error.problems().iter().all(|p| p.line.is_some()), "{error}");
}

#[test]
fn unreadable_file_is_a_read_error() {
    let error = load_profile(&root().join("operators/no-such-profile.toml")).expect_err("absent");
    assert!(
        error.to_string().contains("no-such-profile.toml"),
        "{error}"
    );
    assert!(error.problems().is_empty());
}

#[test]
fn draws_beyond_a_physical_bound_are_redrawn_not_clamped() {
    // mean − 3 sd = 1 ms > 0: valid, and about 0.1 % of raw normal draws fall below zero.
    let path = root().join("operators/expert.toml");
    let text = std::fs::read_to_string(&path)
        .expect("shipped profile")
        .replace(
            "reaction_time_s = { normal = { mean = 0.25, sd = 0.03 } }",
            "reaction_time_s = { normal = { mean = 0.031, sd = 0.01 } }",
        );
    let profile =
        teleassist::operator::parse_profile(&text, &path).unwrap_or_else(|e| panic!("{e}"));
    let draws: Vec<f64> = (0..20_000)
        .map(|seed| profile.sample(seed).timing.reaction_time_s)
        .collect();
    assert!(
        draws.iter().all(|&t| t > 0.0),
        "a non-positive reaction time was drawn"
    );
    // No mass piled on the bound or the mean (what clamping or a fallback would leave).
    assert!(draws.iter().all(|&t| t != 0.031));
    // Below mean − 2 sd the truncated normal keeps Φ(−2) − Φ(−3.1) of the mass, over
    // 1 − Φ(−3.1): 2.18 %.
    let below = draws.iter().filter(|&&t| t < 0.011).count() as f64 / draws.len() as f64;
    println!("fraction below mean − 2 sd: {below:.5} (truncated normal: 0.02180)");
    assert!((below / 0.02180 - 1.0).abs() < 0.15, "{below}");
}

/// A population that reaches beyond what a simulation can mean is refused naming the
/// parameter and its line; one centred outside what people do is a warning `validate` lists.
#[test]
fn profile_parameters_have_physical_ranges() {
    let path = root().join("operators/expert.toml");
    let text = std::fs::read_to_string(&path).expect("expert.toml");
    let edited = |from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        text.replacen(from, to, 1)
    };
    let e = teleassist::operator::parse_profile(
        &edited(
            "reaction_time_s = { normal = { mean = 0.25, sd = 0.03 } }",
            "reaction_time_s = { fixed = 1e300 }",
        ),
        &path,
    )
    .expect_err("a 1e300 s reaction time");
    let [p] = e.problems() else {
        panic!("{e}");
    };
    assert_eq!(p.field, "timing.reaction_time_s");
    assert!(p.line.is_some());
    assert!(
        p.expected
            .contains("the population reaches: 1e300 s is outside [0, 60] s"),
        "{p}"
    );
    let (_, warnings) = teleassist::operator::parse_profile_with_warnings(
        &edited(
            "reaction_time_s = { normal = { mean = 0.25, sd = 0.03 } }",
            "reaction_time_s = { lognormal = { median = 3.0, sigma = 0.2 } }",
        ),
        &path,
    )
    .expect("usable");
    let [w] = warnings.as_slice() else {
        panic!("{warnings:?}");
    };
    assert_eq!(w.field, "timing.reaction_time_s");
    assert!(
        w.expected.contains(
            "its centre: 3 s is outside [0.1, 1] s, what real ones span (Card, Moran & Newell 1983"
        ),
        "{w}"
    );
    for shipped in ["expert", "novice", "demonstrator"] {
        let path = root().join(format!("operators/{shipped}.toml"));
        let text = std::fs::read_to_string(&path).expect("profile");
        let (_, warnings) =
            teleassist::operator::parse_profile_with_warnings(&text, &path).expect("valid");
        assert!(warnings.is_empty(), "{shipped}: {warnings:?}");
    }
}

/// The expert profile with a `[cognition]` section appended.
fn with_cognition(section: &str) -> String {
    let path = root().join("operators/expert.toml");
    let text = std::fs::read_to_string(path).expect("expert.toml");
    format!("{text}\n[cognition]\n{section}\n")
}

#[test]
fn the_cognition_section_is_optional_and_drawn_after_the_others() {
    let path = root().join("operators/expert.toml");
    let without = shipped("expert");
    assert!(without.cognition.is_none());
    assert_eq!(
        without.sample(5).cognition,
        teleassist::operator::CognitionParams::NONE
    );
    let text = with_cognition(
        "mental_preparation_s = { normal = { mean = 1.35, sd = 0.2 } }\n\
         orientation_s = { lognormal = { median = 3.0, sigma = 0.4 } }",
    );
    let with = teleassist::operator::parse_profile(&text, &path).expect("valid");
    for seed in [1, 2, 99] {
        let (a, b) = (without.sample(seed), with.sample(seed));
        // The other sections draw as they did without it.
        assert_eq!(
            (a.motor, a.tracking, a.timing, a.awareness),
            (b.motor, b.tracking, b.timing, b.awareness)
        );
        assert!(b.cognition.mental_preparation_s > 0.0 && b.cognition.orientation_s > 0.0);
        assert!(b.in_domain());
    }
}

#[test]
fn a_bad_cognition_parameter_is_named_with_its_line() {
    let path = root().join("operators/expert.toml");
    let text =
        with_cognition("mental_preparation_s = { fixed = -1.0 }\norientation_s = { fixed = 2.0 }");
    let error = teleassist::operator::parse_profile(&text, &path).expect_err("negative");
    let p = error.problems();
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].field, "cognition.mental_preparation_s.fixed");
    assert_eq!(p[0].line, Some(line_of(&text, "mental_preparation_s")));
    // A section given must be whole.
    let text = with_cognition("orientation_s = { fixed = 2.0 }");
    let error = teleassist::operator::parse_profile(&text, &path).expect_err("incomplete");
    assert!(
        error.to_string().contains("mental_preparation_s"),
        "{error}"
    );
}
