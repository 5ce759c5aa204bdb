//! The punch demonstrator's fit to IHMC's LeftPunch models (`teleassist fit-punch`); the
//! models live in ../shared, so the tests that read them skip, with a message, without it.
//! `.ci/run` regenerates `results/punch/fit.md` from them and compares it byte for byte.

use std::path::PathBuf;

use teleassist::promp::condition::DEFAULT_VIA_POINT_VARIANCE;
use teleassist::promp::model::linspace_phases;
use teleassist::promp::spread::{quaternion_prediction_rms, quaternion_spread};
use teleassist::studies::punch_fit::{IHMC_SAMPLE_PERIOD_S, PunchReference};

use crate::support::{root, teleassist};

fn left_punch() -> Option<PathBuf> {
    let dir = root().join("../shared/data/ihmc-promp-demos/LeftPunch");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipping: {} not found (IHMC data lives in ../shared)",
            dir.display()
        );
        None
    }
}

#[test]
fn ihmc_punch_models_read_as_quaternion_promps_that_their_first_third_predicts() {
    let Some(dir) = left_punch() else { return };
    let reference = PunchReference::read(&dir).expect("the IHMC models read");
    for (name, promp, samples) in [
        ("chest", &reference.chest, 44),
        ("forearm", &reference.forearm, 42),
    ] {
        assert_eq!(promp.dims(), 4, "{name}");
        assert_eq!(promp.basis().count(), 20, "{name}");
        assert_eq!(promp.mean_length(), samples, "{name}");
        assert_eq!(promp.sample_period(), IHMC_SAMPLE_PERIOD_S);
        // Unit quaternions, to the ridge fit's few per cent.
        for z in linspace_phases(11) {
            let norm = promp.mean_at(z).norm();
            assert!((norm - 1.0).abs() < 0.1, "{name} at {z}: |q| = {norm}");
        }
        let spread = quaternion_spread(promp, &linspace_phases(samples)).expect("spread");
        let prior = (spread.spread_rad.iter().map(|s| s * s).sum::<f64>() / samples as f64).sqrt();
        let none = quaternion_prediction_rms(promp, 0, DEFAULT_VIA_POINT_VARIANCE).expect("prior");
        let third = quaternion_prediction_rms(promp, samples / 3, DEFAULT_VIA_POINT_VARIANCE)
            .expect("conditioned");
        assert!(
            (none - prior).abs() < 1e-9 * prior,
            "{name}: {none} vs {prior}"
        );
        assert!(third < 0.25 * prior, "{name}: {third} of {prior}");
    }
}

#[test]
fn a_missing_reference_is_an_error_naming_the_file_and_writes_nothing() {
    let out = tempfile::tempdir().expect("temporary directory");
    let missing = out.path().join("no-such-dir");
    let output = teleassist(&[
        "fit-punch",
        "scenarios/punch-rms.toml",
        "--reference",
        missing.to_str().expect("utf-8"),
        "--out",
        out.path().join("fit").to_str().expect("utf-8"),
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("chest.json"), "{stderr}");
    assert!(!out.path().join("fit").exists(), "nothing written");
}
