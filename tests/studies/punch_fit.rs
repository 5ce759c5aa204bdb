//! The punch demonstrator's fit to IHMC's LeftPunch models (`teleassist fit-punch`); the
//! models live in ../shared, so the tests that read them skip, with a message, without it.
//! `.ci/run` regenerates `results/punch/fit.md` from them and compares it byte for byte.

use std::path::PathBuf;

use nalgebra::{DMatrix, UnitQuaternion};
use teleassist::promp::condition::DEFAULT_VIA_POINT_VARIANCE;
use teleassist::promp::model::linspace_phases;
use teleassist::promp::spread::{quaternion_prediction_rms, quaternion_spread};
use teleassist::promp::{LearnOptions, ProMP};
use teleassist::studies::punch_fit::{
    IHMC_SAMPLE_PERIOD_S, PunchReference, fit_punch_demonstrator,
};
use teleassist::training::{
    PunchFit, PunchSpec, demonstrator_profile_path, learn_scenario_punches, orientation_rows,
};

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

/// An IHMC-format model (the `promp` library's JSON) of orientations, learned as that library
/// does: raw quaternions, made to share one hemisphere, 20 basis functions.
fn ihmc_json(orientations: &[&[UnitQuaternion<f64>]]) -> String {
    let first = orientations[0][0];
    let rows: Vec<DMatrix<f64>> = orientations
        .iter()
        .map(|qs| {
            let same_side: Vec<UnitQuaternion<f64>> = qs
                .iter()
                .map(|q| {
                    if q.coords.dot(&first.coords) < 0.0 {
                        UnitQuaternion::new_unchecked(-q.into_inner())
                    } else {
                        *q
                    }
                })
                .collect();
            orientation_rows(&same_side)
        })
        .collect();
    let options = LearnOptions {
        sample_period: IHMC_SAMPLE_PERIOD_S,
        ..LearnOptions::default()
    };
    let promp: ProMP = ProMP::learn(&rows, &options).expect("learns").promp;
    let covariance = promp.weight_covariance();
    let n = covariance.nrows();
    serde_json::json!({
        "weights": promp.mean_weights().as_slice(),
        "covariance": (0..n)
            .map(|r| (0..n).map(|c| covariance[(r, c)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>(),
        "stdBasisFunction": promp.basis().width(),
        "numSamples": promp.mean_length(),
        "dims": promp.dims(),
    })
    .to_string()
}

#[test]
fn the_fit_recovers_the_parameters_of_punches_it_did_not_see() {
    // A reference recorded by our own demonstrator with known parameters and another seed,
    // written in IHMC's format: the fit, on its own seed's punches, must find them again
    // within the spread of one draw of 27 punches (seeds 1–4 of the shipped fit move the
    // heading spread by 13 %, the chest turn by 6 %, the pace by 2 %).
    let truth = PunchFit {
        pace: 6.0,
        heading_sd_rad: 0.2,
        chest_turn_gain: 1.5,
    };
    let scenario = root().join("scenarios/punch-rms.toml");
    let spec = PunchSpec {
        seed: 7,
        tests: 0,
        ..PunchSpec::default()
    }
    .with_fit(&truth);
    let library =
        learn_scenario_punches(&scenario, &demonstrator_profile_path(), &spec).expect("punches");
    let chest: Vec<&[UnitQuaternion<f64>]> =
        library.training().map(|d| d.chest.as_slice()).collect();
    let forearm: Vec<&[UnitQuaternion<f64>]> = library
        .training()
        .map(|d| d.left_forearm.as_slice())
        .collect();
    let dir = tempfile::tempdir().expect("temporary directory");
    std::fs::write(dir.path().join("chest.json"), ihmc_json(&chest)).expect("write");
    std::fs::write(dir.path().join("leftForeArm.json"), ihmc_json(&forearm)).expect("write");

    let outcome =
        fit_punch_demonstrator(&scenario, dir.path(), &demonstrator_profile_path(), |_| {})
            .expect("fits");
    assert!(outcome.converged, "{:?}", outcome.steps);
    let fit = outcome.fit();
    eprintln!("recovered {fit:?} of {truth:?}");
    let off = |got: f64, want: f64| (got / want - 1.0).abs();
    assert!(off(fit.pace, truth.pace) < 0.05, "{fit:?}");
    assert!(
        off(fit.heading_sd_rad, truth.heading_sd_rad) < 0.25,
        "{fit:?}"
    );
    assert!(
        off(fit.chest_turn_gain, truth.chest_turn_gain) < 0.15,
        "{fit:?}"
    );
}

#[test]
fn a_reference_without_spread_is_refused_before_any_punch_and_writes_nothing() {
    // A valid model of a chest that never varies: its spread at the start, the heading's
    // target, is 0, which no heading spread can be scaled to.
    let dir = tempfile::tempdir().expect("temporary directory");
    let still = |m: usize| {
        let mut weights = vec![0.0; 3 * m];
        weights.extend(std::iter::repeat_n(1.0, m));
        serde_json::json!({
            "weights": weights,
            "covariance": vec![vec![0.0; 4 * m]; 4 * m],
            "stdBasisFunction": 1.0 / (m * m) as f64,
            "numSamples": 40,
            "dims": 4,
        })
        .to_string()
    };
    std::fs::write(dir.path().join("chest.json"), still(5)).expect("write");
    std::fs::write(dir.path().join("leftForeArm.json"), still(5)).expect("write");
    let out = dir.path().join("fit");
    let output = teleassist(&[
        "fit-punch",
        "scenarios/punch-rms.toml",
        "--reference",
        dir.path().to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("IHMC's chest spread at the start is 0"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing written");
}
