//! Broken scenario files: each yields its specific problem, with field path or line, and a
//! file with several problems reports all of them.

use std::path::{Path, PathBuf};

use teleassist::scenario::{Problem, ScenarioError, parse_scenario};

/// The committed feasibility scenario, parsed as if it lived in `scenarios/`.
fn good() -> (String, PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/door-feasibility.toml");
    (
        std::fs::read_to_string(&path).expect("committed scenario"),
        path,
    )
}

fn problems_of(text: &str) -> Vec<Problem> {
    let (_, path) = good();
    match parse_scenario(text, &path) {
        Ok(_) => panic!("accepted a broken scenario:\n{text}"),
        Err(e) => {
            let message = e.to_string();
            assert!(
                message.contains("door-feasibility.toml"),
                "error does not name the file: {message}"
            );
            e.problems().to_vec()
        }
    }
}

fn replaced(from: &str, to: &str) -> String {
    let (text, _) = good();
    assert!(text.contains(from), "fixture lost {from:?}");
    text.replacen(from, to, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

#[test]
fn good_file_is_accepted() {
    let (text, path) = good();
    parse_scenario(&text, &path).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn unknown_field_is_named_with_its_line() {
    let text = replaced(
        "leaf_mass_kg = 30.0",
        "leaf_mass_kg = 30.0\nleaf_colour = \"red\"",
    );
    let p = problems_of(&text);
    assert_eq!(p.len(), 1);
    assert!(p[0].expected.contains("leaf_colour"), "{}", p[0]);
    assert_eq!(p[0].line, Some(line_of(&text, "leaf_colour")));
    assert_eq!(p[0].field, "[objects.door]");
}

#[test]
fn wrong_type_reports_the_line() {
    let text = replaced("width_m = 0.91", "width_m = \"wide\"");
    let p = problems_of(&text);
    assert_eq!(p.len(), 1);
    assert_eq!(
        p[0].line,
        Some(line_of(&text, "width_m = \"wide\"")),
        "{}",
        p[0]
    );
    assert!(
        p[0].expected.contains("float") || p[0].expected.contains("f64"),
        "{}",
        p[0]
    );
}

#[test]
fn syntax_error_reports_the_line() {
    let text = replaced("limit_s = 120.0", "limit_s = = 120.0");
    let p = problems_of(&text);
    assert_eq!(p[0].line, Some(line_of(&text, "limit_s = =")), "{}", p[0]);
}

#[test]
fn negative_mass_is_refused() {
    let p = problems_of(&replaced("leaf_mass_kg = 30.0", "leaf_mass_kg = -30.0"));
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].field, "objects[0].door.leaf_mass_kg");
    assert!(p[0].expected.contains("positive"));
}

#[test]
fn unlatch_angle_outside_handle_range_is_refused() {
    let p = problems_of(&replaced(
        "unlatch_angle_rad = 0.52",
        "unlatch_angle_rad = 0.9",
    ));
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].field, "objects[0].door.unlatch_angle_rad");
    assert!(p[0].expected.contains("handle range"), "{}", p[0]);
}

#[test]
fn non_unit_quaternion_is_refused() {
    let text = replaced(
        "orientation_xyzw = [0.0, 0.0, 1.0, 0.0]",
        "orientation_xyzw = [0.0, 0.0, 1.0, 0.5]",
    );
    let p = problems_of(&text);
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].field, "objects[0].door.pose.orientation_xyzw");
    assert!(p[0].expected.contains("norm"), "{}", p[0]);
}

#[test]
fn camera_rate_that_does_not_divide_the_tick_rate_is_refused() {
    let p = problems_of(&replaced("rate_hz = 31.25", "rate_hz = 30.0"));
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].field, "head_camera.rate_hz");
    assert!(p[0].expected.contains("divide"), "{}", p[0]);
}

#[test]
fn missing_urdf_is_refused() {
    let p = problems_of(&replaced(
        "../robots/nadia/nadia.urdf",
        "../robots/nadia/missing.urdf",
    ));
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].field, "robot.urdf");
    assert!(p[0].expected.contains("missing.urdf") && p[0].expected.contains("does not exist"));
}

#[test]
fn missing_field_is_named() {
    let p = problems_of(&replaced("height_m = 2.03", ""));
    assert!(p[0].expected.contains("height_m"), "{}", p[0]);
}

#[test]
fn start_pose_inside_the_door_is_refused() {
    let p = problems_of(&replaced(
        "position_m = [0.9, 0.0]",
        "position_m = [2.0, 0.0]",
    ));
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].field, "robot.start_poses[1].position_m");
}

#[test]
fn every_problem_of_a_file_is_reported() {
    let text = replaced("leaf_mass_kg = 30.0", "leaf_mass_kg = -1.0")
        .replacen("unlatch_angle_rad = 0.52", "unlatch_angle_rad = 1.0", 1)
        .replacen("rate_hz = 31.25", "rate_hz = 30.0", 1)
        .replacen("limit_s = 120.0", "limit_s = 120.0005", 1)
        .replacen("../robots/nadia/nadia.urdf", "nowhere.urdf", 1);
    let fields: Vec<String> = problems_of(&text).into_iter().map(|p| p.field).collect();
    assert_eq!(
        fields,
        [
            "robot.urdf",
            "time.limit_s",
            "head_camera.rate_hz",
            "objects[0].door.leaf_mass_kg",
            "objects[0].door.unlatch_angle_rad",
        ]
    );
}

#[test]
fn unreadable_file_is_a_read_error() {
    let err = teleassist::scenario::load_scenario(Path::new("no/such/scenario.toml")).unwrap_err();
    assert!(matches!(err, ScenarioError::Read { .. }));
    assert!(err.to_string().contains("no/such/scenario.toml"));
}

#[test]
fn validate_command_reports_every_file_and_fails_on_any_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, replaced("leaf_mass_kg = 30.0", "leaf_mass_kg = -1.0")).expect("write");
    let (_, good_path) = good();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_teleassist"))
        .arg("validate")
        .arg(&good_path)
        .arg(&bad)
        .output()
        .expect("run teleassist");
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stdout.contains(&format!("ok: {}", good_path.display())),
        "{stdout}"
    );
    assert!(
        stderr.contains("bad.toml")
            && stderr.contains("robot.urdf")
            && stderr.contains("leaf_mass_kg"),
        "{stderr}"
    );
}
