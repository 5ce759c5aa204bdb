//! Every kind of bad user input is refused with its specific error, names the file and line or
//! field, does not panic, and (through the CLI) writes nothing.

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector};
use teleassist::pose::QuaternionError;
use teleassist::promp::io::{
    DemoLayout, SavedModel, load_body_part_set, load_model, read_demonstration_csv,
    read_demonstrations, save_body_part_set, save_model,
};
use teleassist::promp::{
    BodyPartSet, DataError, LearnOptions, PoseProMP, ProMP, PrompError, ValueLayout, ViaPoint,
};

use crate::support::teleassist;

fn write(dir: &Path, name: &str, contents: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

const POSE_ROWS: &str =
    "x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,1\n0.1,0,0,0,0,0,1\n0.2,0,0,0,0,0.0998334,0.9950042\n";

fn pose_model(dir: &Path) -> (PathBuf, SavedModel) {
    let demos: Vec<DMatrix<f64>> = (0..4)
        .map(|k| {
            DMatrix::from_fn(20, 7, |t, c| {
                let z = t as f64 / 19.0;
                let yaw = 0.3 * z + 0.05 * k as f64;
                match c {
                    0 => z,
                    1 => 0.1 * k as f64 * z,
                    2 => 0.0,
                    5 => (0.5 * yaw).sin(),
                    6 => (0.5 * yaw).cos(),
                    _ => 0.0,
                }
            })
        })
        .collect();
    let model = PoseProMP::learn(ValueLayout::Pose, &demos, &LearnOptions::default())
        .unwrap()
        .model;
    let saved = SavedModel {
        demo_layout: DemoLayout::Pose,
        model,
    };
    let path = dir.join("model.json");
    save_model(&path, &saved).unwrap();
    (path, saved)
}

#[test]
fn csv_with_wrong_column_count_names_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "a.csv", "0,0,0,0,0,0,1\n0,0,0,0,0,1\n");
    let err = read_demonstration_csv(&path, DemoLayout::Pose).unwrap_err();
    assert!(
        matches!(
            err,
            DataError::ColumnCount {
                line: 2,
                expected: 7,
                got: 6,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("a.csv"));
    // Plain layout: the first row fixes the count.
    let path = write(dir.path(), "b.csv", "1,2,3\n4,5\n");
    let err = read_demonstration_csv(&path, DemoLayout::Plain).unwrap_err();
    assert!(matches!(
        err,
        DataError::ColumnCount {
            line: 2,
            expected: 3,
            got: 2,
            ..
        }
    ));
}

#[test]
fn csv_with_non_numeric_cell_names_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "a.csv", "1,2\n3,abc\n5,6\n");
    let err = read_demonstration_csv(&path, DemoLayout::Plain).unwrap_err();
    assert!(
        matches!(&err, DataError::NonNumeric { line: 2, column: 2, cell, .. } if cell == "abc"),
        "{err}"
    );
}

#[test]
fn csv_with_nan_or_inf_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (name, cell) in [("nan.csv", "NaN"), ("inf.csv", "inf"), ("neg.csv", "-inf")] {
        let path = write(dir.path(), name, &format!("1,2\n3,{cell}\n"));
        let err = read_demonstration_csv(&path, DemoLayout::Plain).unwrap_err();
        assert!(
            matches!(
                err,
                DataError::NonFinite {
                    line: 2,
                    column: 2,
                    ..
                }
            ),
            "{name}: {err}"
        );
    }
}

#[test]
fn csv_with_fewer_than_two_rows_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "a.csv", "v0,v1\n1,2\n");
    let err = read_demonstration_csv(&path, DemoLayout::Plain).unwrap_err();
    assert!(
        matches!(err, DataError::TooFewRows { rows: 1, .. }),
        "{err}"
    );
    let path = write(dir.path(), "empty.csv", "");
    let err = read_demonstration_csv(&path, DemoLayout::Plain).unwrap_err();
    assert!(
        matches!(err, DataError::TooFewRows { rows: 0, .. }),
        "{err}"
    );
}

#[test]
fn directory_without_demonstrations_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "notes.txt", "not a csv");
    let err = read_demonstrations(&[dir.path().to_owned()], DemoLayout::Plain).unwrap_err();
    assert!(matches!(err, DataError::NoDemonstrations { .. }), "{err}");
    let err = read_demonstrations(&[], DemoLayout::Plain).unwrap_err();
    assert!(matches!(err, DataError::NoDemonstrations { .. }), "{err}");
}

#[test]
fn demonstrations_with_mismatched_layouts_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.csv", "1,2,3\n4,5,6\n");
    let b = write(dir.path(), "b.csv", "1,2\n4,5\n");
    let err = read_demonstrations(&[a, b], DemoLayout::Plain).unwrap_err();
    assert!(
        matches!(
            err,
            DataError::MismatchedLayouts {
                expected: 3,
                got: 2,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn non_unit_or_zero_quaternion_in_csv_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let zero = write(dir.path(), "zero.csv", "0,0,0,0,0,0,1\n0,0,0,0,0,0,0\n");
    let err = read_demonstration_csv(&zero, DemoLayout::Pose).unwrap_err();
    assert!(
        matches!(
            err,
            DataError::Quaternion {
                line: 2,
                column: 4,
                source: QuaternionError::NotUnit { .. },
                ..
            }
        ),
        "{err}"
    );
    let long = write(dir.path(), "long.csv", "0,0,0,0,0,0,1\n0,0,0,0,0,0.5,1\n");
    let err = read_demonstration_csv(&long, DemoLayout::Pose).unwrap_err();
    assert!(
        matches!(err, DataError::Quaternion { line: 2, .. }),
        "{err}"
    );
    // IHMC layout: the right-hand quaternion is columns 8–11.
    let ihmc = write(
        dir.path(),
        "ihmc.csv",
        "0,0,0,1,0,0,0,0,0,0,1,0,0,0\n0,0,0,1,0,0,0,0,0,0,2,0,0,0\n",
    );
    let err = read_demonstration_csv(&ihmc, DemoLayout::IhmcRight).unwrap_err();
    assert!(
        matches!(
            err,
            DataError::Quaternion {
                line: 2,
                column: 8,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn non_unit_quaternion_in_a_value_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, saved) = pose_model(dir.path());
    let err = saved
        .model
        .via_point(0.5, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-5)
        .unwrap_err();
    assert!(matches!(err, PrompError::InvalidQuaternion { .. }), "{err}");
}

#[test]
fn model_with_wrong_dimensions_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = pose_model(dir.path());
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    json["mean_weights"].as_array_mut().unwrap().pop();
    let bad = dir.path().join("short.json");
    std::fs::write(&bad, json.to_string()).unwrap();
    let err = load_model(&bad).unwrap_err();
    assert!(
        matches!(&err, DataError::ModelField { field, .. } if field == "mean_weights"),
        "{err}"
    );
    assert!(err.to_string().contains("short.json"));

    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    json["dims"] = 5.into();
    let bad = dir.path().join("dims.json");
    std::fs::write(&bad, json.to_string()).unwrap();
    let err = load_model(&bad).unwrap_err();
    assert!(
        matches!(&err, DataError::ModelField { field, .. } if field == "dims"),
        "{err}"
    );
}

#[test]
fn model_with_non_psd_covariance_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = pose_model(dir.path());
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    json["weight_covariance"][0][0] = (-1.0).into();
    let bad = dir.path().join("cov.json");
    std::fs::write(&bad, json.to_string()).unwrap();
    let err = load_model(&bad).unwrap_err();
    assert!(
        matches!(&err, DataError::ModelField { field, reason, .. }
            if field == "weight_covariance" && reason.contains("positive semi-definite")),
        "{err}"
    );
}

#[test]
fn model_round_trips_through_json() {
    let dir = tempfile::tempdir().unwrap();
    let (path, saved) = pose_model(dir.path());
    let loaded = load_model(&path).unwrap();
    assert_eq!(loaded.demo_layout, saved.demo_layout);
    assert_eq!(loaded.model.layout(), saved.model.layout());
    // Bit-exact: serde_json is built with `float_roundtrip`.
    assert!(
        loaded.model.promp() == saved.model.promp(),
        "model changed in the round trip"
    );
    assert_eq!(loaded.model.reference(), saved.model.reference());
}

#[test]
fn body_part_set_round_trips_and_names_the_bad_part() {
    let dir = tempfile::tempdir().unwrap();
    let (_, saved) = pose_model(dir.path());
    let mut set = BodyPartSet::default();
    set.parts.insert("left_hand".into(), saved.model.clone());
    set.parts.insert("right_hand".into(), saved.model);
    let path = dir.path().join("set.json");
    save_body_part_set(&path, &set, DemoLayout::Pose).unwrap();
    assert!(load_body_part_set(&path).unwrap() == set);

    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    json["parts"]["right_hand"]["reference_xyzw"] = serde_json::json!([0.0, 0.0, 0.0, 0.0]);
    std::fs::write(&path, json.to_string()).unwrap();
    let err = load_body_part_set(&path).unwrap_err();
    assert!(
        matches!(&err, DataError::ModelField { field, .. } if field == "parts.right_hand.reference_xyzw"),
        "{err}"
    );
}

#[test]
fn phase_outside_unit_interval_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, saved) = pose_model(dir.path());
    for phase in [-0.1, 1.0 + 1e-9, f64::NAN] {
        let via = saved
            .model
            .via_point(phase, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], 1e-5)
            .unwrap();
        let err = saved.model.condition_on_via_points(&[via]).unwrap_err();
        assert!(matches!(err, PrompError::PhaseOutOfRange { .. }), "{err}");
    }
}

#[test]
fn via_point_of_wrong_length_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, saved) = pose_model(dir.path());
    let err = saved
        .model
        .via_point(0.5, &[0.0, 0.0, 1.0], 1e-5)
        .unwrap_err();
    assert!(
        matches!(
            err,
            PrompError::ViaPointLength {
                expected: 7,
                got: 3,
                ..
            }
        ),
        "{err}"
    );
    let promp: &ProMP = saved.model.promp();
    let err = promp
        .condition_on_via_point(&ViaPoint::new(0.5, DVector::zeros(2), 1e-5))
        .unwrap_err();
    assert!(
        matches!(
            err,
            PrompError::ViaPointLength {
                expected: 6,
                got: 2,
                ..
            }
        ),
        "{err}"
    );
}

// ---- through the command line: one error line, non-zero exit, nothing written ----

fn assert_fails_cleanly(output: &std::process::Output, mention: &str, out: &Path) {
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains(mention),
        "{stderr} should mention {mention}"
    );
    assert!(!stderr.contains("panicked"));
    assert!(!out.exists(), "{} was written", out.display());
}

#[test]
fn cli_train_on_bad_csv_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(dir.path(), "good.csv", POSE_ROWS);
    let bad = write(dir.path(), "bad.csv", "0,0,0,0,0,0,1\n0,0,x,0,0,0,1\n");
    let out = dir.path().join("model.json");
    let output = teleassist(&[
        "train",
        "--demos",
        good.to_str().unwrap(),
        bad.to_str().unwrap(),
        "--layout",
        "pose",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_fails_cleanly(&output, "bad.csv: line 2, column 3", &out);
}

#[test]
fn cli_condition_with_bad_via_point_fails_cleanly_and_keeps_old_output() {
    let dir = tempfile::tempdir().unwrap();
    let (model, _) = pose_model(dir.path());
    let out = dir.path().join("traj.csv");
    let m = model.to_str().unwrap();
    let o = out.to_str().unwrap();
    let output = teleassist(&["condition", m, "--via", "0.5,0,0,0", "--out", o]);
    assert_fails_cleanly(&output, "--via", &out);
    let output = teleassist(&["condition", m, "--via", "1.5,0,0,0,0,0,0,1", "--out", o]);
    assert_fails_cleanly(&output, "outside [0, 1]", &out);
    let output = teleassist(&["condition", m, "--goal", "0,0,0,0,0,0,0", "--out", o]);
    assert_fails_cleanly(&output, "quaternion", &out);

    // A good run writes; a failing run afterwards leaves that file as it was.
    let output = teleassist(&[
        "condition",
        m,
        "--goal",
        "1,0,0,0,0,0.1,0.995",
        "--samples",
        "11",
        "--out",
        o,
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let written = std::fs::read_to_string(&out).unwrap();
    assert_eq!(written.lines().count(), 12);
    assert!(written.starts_with("z,px,py,pz,qx,qy,qz,qw,std_px,"));
    let output = teleassist(&["condition", m, "--via", "nope", "--out", o]);
    assert!(!output.status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), written);
}

#[test]
fn cli_recognize_with_bad_model_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(
        dir.path(),
        "broken.json",
        "{\"format\": \"teleassist-promp\"",
    );
    let obs = write(dir.path(), "obs.csv", POSE_ROWS);
    let output = teleassist(&[
        "recognize",
        bad.to_str().unwrap(),
        "--obs",
        obs.to_str().unwrap(),
    ]);
    assert_fails_cleanly(&output, "broken.json", &dir.path().join("nothing"));
}

#[test]
fn model_with_inconsistent_covariance_factor_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (path, saved) = pose_model(dir.path());
    assert!(saved.model.promp().weight_covariance_factor().is_some());
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let entry = json["weight_covariance_factor"][0][0].as_f64().unwrap();
    json["weight_covariance_factor"][0][0] = (entry + 0.1).into();
    let bad = dir.path().join("factor.json");
    std::fs::write(&bad, json.to_string()).unwrap();
    let err = load_model(&bad).unwrap_err();
    assert!(
        matches!(&err, DataError::ModelField { field, reason, .. }
            if field == "weight_covariance_factor" && reason.contains("differs")),
        "{err}"
    );
}

#[test]
fn version_1_model_file_without_factor_loads_as_a_dense_model() {
    let dir = tempfile::tempdir().unwrap();
    let (path, saved) = pose_model(dir.path());
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    json["version"] = 1.into();
    json.as_object_mut()
        .unwrap()
        .remove("weight_covariance_factor");
    let old = dir.path().join("v1.json");
    std::fs::write(&old, json.to_string()).unwrap();
    let loaded = load_model(&old).unwrap();
    let (dense, factored) = (loaded.model.promp(), saved.model.promp());
    assert!(dense.weight_covariance_factor().is_none());
    assert_eq!(dense.weight_covariance(), factored.weight_covariance());
    // Same posterior through the dense and the factored update.
    let via = [ViaPoint::new(
        0.5,
        factored.mean_at(0.5).add_scalar(0.01),
        1e-5,
    )];
    let (a, b) = (
        dense.condition_on_via_points(&via).unwrap(),
        factored.condition_on_via_points(&via).unwrap(),
    );
    assert!((a.mean_weights() - b.mean_weights()).amax() < 1e-9);
    assert!((a.weight_covariance() - b.weight_covariance()).amax() < 1e-12);

    // A factor in a version 1 file is refused.
    json["weight_covariance_factor"] = serde_json::json!([[0.0]]);
    std::fs::write(&old, json.to_string()).unwrap();
    let err = load_model(&old).unwrap_err();
    assert!(
        matches!(&err, DataError::ModelField { field, .. } if field == "weight_covariance_factor"),
        "{err}"
    );
}
