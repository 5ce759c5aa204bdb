//! The punch RMS study (paper Table I) on the shipped scenario's cached models, and the files
//! `teleassist punch` writes.

use std::path::{Path, PathBuf};

use teleassist::promp::evaluation::Candidate;
use teleassist::studies::punch::{PAPER_TABLE_I, run_punch, run_punch_study};
use teleassist::studies::punch_choice::choose_settings;
use teleassist::studies::punch_data::{
    IHMC_SETTING, IHMC_SETTINGS, PARTS, PunchData, PunchStudyOptions, cached_punch_files,
    load_or_train_punches,
};
use teleassist::training::PunchSplit;

use crate::support::root;

fn scenario() -> PathBuf {
    root().join("scenarios/punch-rms.toml")
}

/// The models the repository caches (trained into a temporary directory if they are absent,
/// so the test never writes into the repository).
fn data(scratch: &Path) -> PunchData {
    let cached = root().join("results/models");
    let models = if cached_punch_files(&scenario(), &cached)
        .expect("stem")
        .iter()
        .all(|f| f.is_file())
    {
        cached
    } else {
        scratch.to_path_buf()
    };
    load_or_train_punches(&scenario(), &models).expect("punch models")
}

#[test]
fn conditioning_on_the_first_third_beats_the_prior() {
    let scratch = tempfile::tempdir().expect("tempdir");
    let data = data(scratch.path());
    assert_eq!(data.training().count(), 27);
    assert_eq!(data.tests().count(), 10);
    let in_sample = data.training_as_tests();
    assert_eq!(in_sample.training().count(), 27);
    assert!(
        in_sample
            .tests()
            .zip(data.training())
            .all(|(t, r)| t.parts == r.parts && t.index == r.index),
        "the in-sample tests are the training punches, in order"
    );
    let results = run_punch_study(&data, &PunchStudyOptions::default()).expect("study");
    assert_eq!(results.len(), 10);
    for r in &results {
        // About a third observed, never the whole punch.
        assert!(3 * r.observed >= r.samples - 1 && 3 * r.observed <= r.samples + 1);
        for part in PARTS {
            let p = &r.parts[part];
            // Every observed orientation pins the part's turn: lower error for every test.
            assert!(
                p.estimated_speed.orientation_rms < p.prior.orientation_rms,
                "{} {part}: {:?} vs prior {:?}",
                r.name(),
                p.estimated_speed,
                p.prior
            );
        }
    }
    // The hand's position too, test by test: with the demonstrator fitted to real punches no
    // test is predicted worse than by the prior (before the fit, 3 of 10 were).
    for r in &results {
        let p = &r.parts[PARTS[0]];
        assert!(
            p.estimated_speed.position_rms < p.prior.position_rms
                && p.own_timing.position_rms < p.prior.position_rms,
            "{}: {:?} vs prior {:?}",
            r.name(),
            p.estimated_speed,
            p.prior
        );
    }
}

#[test]
fn punch_writes_the_table_beside_the_papers_and_the_same_bytes_twice() {
    let scratch = tempfile::tempdir().expect("tempdir");
    let models = root().join("results/models");
    let models = if cached_punch_files(&scenario(), &models)
        .expect("stem")
        .iter()
        .all(|f| f.is_file())
    {
        models
    } else {
        scratch.path().join("models")
    };
    let out = |k: usize| scratch.path().join(format!("out{k}"));
    let first = run_punch(&scenario(), &models, &out(1)).expect("punch");
    run_punch(&scenario(), &models, &out(2)).expect("punch again");
    for (name, m, sd) in PAPER_TABLE_I {
        let row = first
            .table
            .lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("row {name}"));
        assert!(row.contains(&format!("{m:.2} ({sd:.2})")), "{row}");
    }
    for file in ["table.md", "tests.csv", "fig6-punch.png", "fig6-punch.svg"] {
        let a = std::fs::read(out(1).join(file)).expect(file);
        let b = std::fs::read(out(2).join(file)).expect(file);
        assert!(a.len() > 100, "{file} is nearly empty");
        assert!(a == b, "{file} differs between two runs");
    }
    let csv = std::fs::read_to_string(out(1).join("tests.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1 + 10 * PARTS.len());
    let png = std::fs::read(out(1).join("fig6-punch.png")).expect("png");
    assert!(png.starts_with(b"\x89PNG"));
}

#[test]
fn relearning_at_ihmcs_settings_reproduces_the_cached_models() {
    let scratch = tempfile::tempdir().expect("tempdir");
    let data = data(scratch.path());
    assert_eq!(data.settings, IHMC_SETTINGS);
    let relearned = data.with_settings(IHMC_SETTINGS).expect("relearn");
    let options = PunchStudyOptions::default();
    let cached = run_punch_study(&data, &options).expect("cached");
    let again = run_punch_study(&relearned, &options).expect("relearned");
    for (a, b) in cached.iter().zip(&again) {
        for part in PARTS {
            let (x, y) = (a.parts[part].estimated_speed, b.parts[part].estimated_speed);
            // Not bit-identical: the cached quaternions are renormalized when read back, and
            // conditioning on an unregularized Σ_w amplifies that last digit (measured: 2e-8
            // relative, where any other setting moves a row by percents).
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * a.abs().max(b.abs());
            assert!(
                close(x.position_rms, y.position_rms)
                    && close(x.orientation_rms, y.orientation_rms),
                "{} {part}: {x:?} vs {y:?}",
                a.name()
            );
        }
    }
}

#[test]
fn the_settings_are_chosen_on_the_training_punches_alone() {
    let scratch = tempfile::tempdir().expect("tempdir");
    let data = data(scratch.path());
    let candidates = [
        IHMC_SETTING,
        Candidate {
            basis_count: 7,
            added_weight_variance: 1e-3,
        },
    ];
    let options = PunchStudyOptions::default();
    let choice = choose_settings(&data, &candidates, &options).expect("choice");
    // Every test punch replaced by a training punch's rows: the choice must not move.
    let mut altered = data.clone();
    let stand_in = altered
        .training()
        .next()
        .expect("a training punch")
        .parts
        .clone();
    for r in altered
        .records
        .iter_mut()
        .filter(|r| r.split == PunchSplit::Test)
    {
        r.parts = stand_in.clone();
    }
    let again = choose_settings(&altered, &candidates, &options).expect("choice again");
    assert_eq!(choice, again);
    // And the training punches do move it: one held out less changes every score.
    let mut fewer = data.clone();
    let first = fewer
        .records
        .iter()
        .position(|r| r.split == PunchSplit::Training)
        .expect("a training punch");
    fewer.records.remove(first);
    let other = choose_settings(&fewer, &candidates, &options).expect("choice on 26");
    for (a, b) in choice.parts.iter().zip(&other.parts) {
        assert!(
            a.scores.iter().zip(&b.scores).all(|(x, y)| x.1 != y.1),
            "{a:?} vs {b:?}"
        );
    }
}
