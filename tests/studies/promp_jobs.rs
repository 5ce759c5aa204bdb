//! The two report jobs: `promp-real-data` on IHMC's ReachHandle demonstrations (skipped, with
//! a message, when ../shared is absent) and the seeded synthetic `promp-demo`.

use std::path::PathBuf;

use nalgebra::DMatrix;
use teleassist::promp::evaluation::{LeaveOneOutOptions, leave_one_out, mean_errors};
use teleassist::promp::io::{DemoLayout, read_demonstrations};

use crate::support::root;
use crate::support::teleassist;

fn data_dir() -> PathBuf {
    root().join("../shared/data/ihmc-promp-demos")
}

#[test]
fn real_data_conditioning_beats_the_prior() {
    let dir = data_dir().join("ReachHandle");
    if !dir.is_dir() {
        eprintln!(
            "skipping: {} not found (IHMC data lives in ../shared)",
            dir.display()
        );
        return;
    }
    let demos = read_demonstrations(&[dir], DemoLayout::IhmcRight).unwrap();
    assert_eq!(demos.len(), 6);
    let named: Vec<(String, DMatrix<f64>)> = demos
        .into_iter()
        .map(|d| (d.path.display().to_string(), d.values))
        .collect();
    let folds = leave_one_out(&named, &LeaveOneOutOptions::default(), |_| {}).unwrap();
    assert_eq!(folds.len(), 6);
    let prior = mean_errors(&folds, |f| f.prior);
    let conditioned = mean_errors(&folds, |f| f.conditioned);
    assert!(conditioned.position_rms.is_finite() && conditioned.orientation_rms.is_finite());
    assert!(conditioned.position_rms < prior.position_rms);
    assert!(conditioned.orientation_rms < prior.orientation_rms);
}

#[test]
fn real_data_job_writes_a_deterministic_report_or_skips() {
    let out_dir = tempfile::tempdir().unwrap();
    let out = out_dir.path().join("real.md");
    let data = data_dir();
    let args = [
        "promp-real-data",
        "--data",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let first = teleassist(&args);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    if !data.join("ReachHandle").is_dir() {
        eprintln!("skipping: {} not found", data.display());
        assert!(String::from_utf8_lossy(&first.stdout).contains("skipping"));
        assert!(!out.exists());
        return;
    }
    let report = std::fs::read_to_string(&out).unwrap();
    assert!(report.contains("| **mean** |"));
    // Six ReachHandle folds, plain and nested; three PushDoorWorldFrame folds.
    assert_eq!(report.matches(".csv |").count(), 6 + 6 + 3);
    assert!(report.contains("## Nested leave-one-out"));
    let second = teleassist(&args);
    assert!(second.status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), report);
}

#[test]
fn real_data_job_skips_cleanly_without_data() {
    let out_dir = tempfile::tempdir().unwrap();
    let out = out_dir.path().join("real.md");
    let missing = out_dir.path().join("no-such-data");
    let output = teleassist(&[
        "promp-real-data",
        "--data",
        missing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(output.status.success());
    assert!(String::from_utf8_lossy(&output.stdout).contains("skipping"));
    assert!(!out.exists());
}

#[test]
fn demo_job_is_deterministic_per_seed() {
    let dir = tempfile::tempdir().unwrap();
    let run = |seed: &str, name: &str| {
        let out = dir.path().join(name);
        let output = teleassist(&["promp-demo", "--seed", seed, "--out", out.to_str().unwrap()]);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        std::fs::read(out).unwrap()
    };
    let a = run("3", "a.md");
    let b = run("3", "b.md");
    let c = run("4", "c.md");
    assert_eq!(a, b);
    assert_ne!(a, c);
    let text = String::from_utf8(a).unwrap();
    assert_eq!(text.matches("| synthetic-").count(), 12);
}

/// The nested choice never sees the demonstration it is scored on: changing the held-out
/// demonstration changes its score but not what its inner folds chose; fewer than four
/// demonstrations (an inner leave-one-out of two) are refused.
#[test]
fn the_nested_choice_is_blind_to_the_held_out_demonstration() {
    use rand::SeedableRng;
    use teleassist::promp::evaluation::{Candidate, nested_leave_one_out};
    use teleassist::promp::synthetic::{ReachSpec, reach_demonstrations};

    let spec = ReachSpec {
        count: 5,
        ..ReachSpec::default()
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let named: Vec<(String, DMatrix<f64>)> = reach_demonstrations(&spec, &mut rng)
        .into_iter()
        .enumerate()
        .map(|(i, d)| (format!("d{i}"), d))
        .collect();
    let candidates = [
        Candidate {
            basis_count: 7,
            added_weight_variance: 0.0,
        },
        Candidate {
            basis_count: 7,
            added_weight_variance: 1e-3,
        },
        Candidate {
            basis_count: 15,
            added_weight_variance: 1e-4,
        },
    ];
    let options = LeaveOneOutOptions {
        learn: teleassist::promp::LearnOptions {
            sample_period: spec.sample_period,
            ..Default::default()
        },
        ..LeaveOneOutOptions::default()
    };
    let folds = nested_leave_one_out(&named, &options, &candidates, |_| {}).expect("nested");
    assert_eq!(folds.len(), 5);
    let mut moved = named.clone();
    for mut row in moved[0].1.row_iter_mut() {
        row[0] += 0.05; // the held-out reach 5 cm off
    }
    let again = nested_leave_one_out(&moved, &options, &candidates, |_| {}).expect("nested");
    assert_eq!(again[0].choice, folds[0].choice);
    assert_eq!(again[0].inner_score, folds[0].inner_score);
    assert_ne!(again[0].outer.prior, folds[0].outer.prior);
    let e = nested_leave_one_out(&named[..3], &options, &candidates, |_| {}).unwrap_err();
    assert!(e.to_string().contains("at least 4"), "{e}");
}
