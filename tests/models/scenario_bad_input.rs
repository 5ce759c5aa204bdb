//! Broken scenario files: each yields its specific problem, with field path or line, and a
//! file with several problems reports all of them.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use teleassist::scenario::{Problem, ScenarioError, parse_scenario};

use crate::support::{root, teleassist};

/// The committed feasibility scenario, parsed as if it lived in `scenarios/`.
fn good() -> (String, PathBuf) {
    let path = root().join("scenarios/door-feasibility.toml");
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
        "position_m = [1.70, 0.10]",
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
    let out = teleassist(&[
        OsStr::new("validate"),
        good_path.as_os_str(),
        bad.as_os_str(),
    ]);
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

/// One committed broken file under `tests/data/bad-scenarios/` and the one problem it must give.
struct BadFile {
    file: &'static str,
    /// Field path (semantic errors) or enclosing TOML table (syntax and schema errors).
    field: &'static str,
    /// 1-based line for schema errors, which TOML locates; `None` for semantic errors.
    line: Option<usize>,
    /// Every one of these must appear in the problem's expectation text.
    expected: &'static [&'static str],
}

const BAD_FILES: &[BadFile] = &[
    BadFile {
        file: "missing-field.toml",
        field: "[objects.door]",
        line: Some(56),
        expected: &["missing field", "height_m"],
    },
    BadFile {
        file: "unknown-field.toml",
        field: "[objects.door]",
        line: Some(65),
        expected: &["unknown field", "leaf_colour"],
    },
    BadFile {
        file: "wrong-type.toml",
        field: "[objects.door]",
        line: Some(59),
        expected: &["invalid type", "\"wide\"", "f64"],
    },
    BadFile {
        file: "negative-size.toml",
        field: "objects[0].door.marker.size_m",
        line: None,
        expected: &["-0.15", "positive"],
    },
    BadFile {
        file: "unlatch-beyond-handle-range.toml",
        field: "objects[0].door.unlatch_angle_rad",
        line: None,
        expected: &[
            "0.9 rad",
            "outside the handle range",
            "handle_range_rad = 0.785",
        ],
    },
    BadFile {
        file: "unknown-urdf.toml",
        field: "robot.urdf",
        line: None,
        expected: &["missing.urdf", "does not exist"],
    },
    BadFile {
        file: "start-inside-door.toml",
        field: "robot.start_poses[1].position_m",
        line: None,
        expected: &[
            "clear of the door of objects[0].door",
            "0.25 m",
            "inside the leaf",
        ],
    },
    BadFile {
        file: "start-too-close-to-door.toml",
        field: "robot.start_poses[1].position_m",
        line: None,
        expected: &[
            "clear of the door of objects[0].door",
            "0.25 m",
            "0.128 m away",
        ],
    },
    BadFile {
        file: "huge-leaf-mass.toml",
        field: "objects[0].door.leaf_mass_kg",
        line: None,
        expected: &[
            "1e300 kg is outside [0.5, 1000] kg",
            "the range a simulation of it can mean",
        ],
    },
    BadFile {
        file: "tiny-time-step.toml",
        field: "time.step_us",
        line: None,
        expected: &["10 µs is outside [100, 10000] µs"],
    },
];

fn bad_dir() -> PathBuf {
    root().join("tests/data/bad-scenarios")
}

fn assert_is_the_expected_problem(case: &BadFile, p: &Problem) {
    assert_eq!(p.field, case.field, "{}: {p}", case.file);
    assert_eq!(p.line, case.line, "{}: {p}", case.file);
    for needle in case.expected {
        assert!(
            p.expected.contains(needle),
            "{}: {needle:?} not in {p}",
            case.file
        );
    }
}

#[test]
fn every_bad_scenario_file_is_checked() {
    let mut on_disk: Vec<String> = std::fs::read_dir(bad_dir())
        .expect("tests/data/bad-scenarios")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = BAD_FILES.iter().map(|c| c.file.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed);
}

#[test]
fn each_bad_scenario_file_yields_its_specific_problem_when_loaded() {
    for case in BAD_FILES {
        let path = bad_dir().join(case.file);
        let err = match teleassist::scenario::load_scenario(&path) {
            Ok(_) => panic!("{} was accepted", case.file),
            Err(e) => e,
        };
        assert!(err.to_string().contains(case.file), "{err}");
        let [problem] = err.problems() else {
            panic!("{}: expected exactly one problem, got {err}", case.file);
        };
        assert_is_the_expected_problem(case, problem);
    }
}

#[test]
fn each_bad_scenario_file_yields_its_specific_problem_from_validate() {
    for case in BAD_FILES {
        let path = bad_dir().join(case.file);
        let out = teleassist(&[OsStr::new("validate"), path.as_os_str()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{}: validate succeeded", case.file);
        assert!(
            out.stdout.is_empty(),
            "{}: {}",
            case.file,
            String::from_utf8_lossy(&out.stdout)
        );
        // The CLI prints the library's message: file, problem count, then one line per problem.
        let p = teleassist::scenario::load_scenario(&path).expect_err("broken");
        assert_eq!(stderr.trim_end(), format!("error: {p}"), "{}", case.file);
        assert!(stderr.contains(&path.display().to_string()), "{stderr}");
        assert!(stderr.contains("1 problem(s)"), "{stderr}");
        assert!(stderr.contains(case.field), "{stderr}");
        if let Some(line) = case.line {
            assert!(stderr.contains(&format!("line {line}: ")), "{stderr}");
        }
        for needle in case.expected {
            assert!(
                stderr.contains(needle),
                "{}: {needle:?} not in {stderr}",
                case.file
            );
        }
    }
}

/// Serde stops at the first schema error, so a file whose TOML does not fit the schema reports
/// that one error and none of its semantic problems (validation needs a parsed scenario).
#[test]
fn a_schema_error_hides_the_semantic_problems_of_the_same_file() {
    let text = replaced("width_m = 0.91", "width_m = \"wide\"")
        .replacen("leaf_mass_kg = 30.0", "leaf_mass_kg = -1.0", 1)
        .replacen("height_m = 2.03", "", 1);
    let p = problems_of(&text);
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(p[0].expected.contains("invalid type") || p[0].expected.contains("missing field"));
}

#[test]
fn start_pose_clearance_is_measured_to_leaf_and_swing() {
    use teleassist::scenario::{START_POSE_DOOR_CLEARANCE_M, WorldObject, start_distance_to_door};
    let (text, path) = good();
    let s = parse_scenario(&text, &path).expect("good");
    let WorldObject::Door(door) = &s.objects[0] else {
        panic!("a door")
    };
    let t_world_door = teleassist::scenario::pose_of(&door.pose).expect("pose");
    // Door frame at world (2, 0) turned 180°: world x = 2 − door x, world y = −door y.
    let at = |x: f64, y: f64| start_distance_to_door(&[2.0 - x, -y], &t_world_door, door);
    let half_t = 0.5 * door.thickness_m;
    // In front of the leaf face, along the normal.
    assert!((at(half_t + 0.2, 0.0) - 0.2).abs() < 1e-12);
    // Inside the leaf.
    assert_eq!(at(0.0, 0.1), 0.0);
    // Behind a push door (the swing side), within the leaf's radius of the hinge (right, y = w/2).
    assert_eq!(at(-0.5, 0.0), 0.0);
    // Behind, beyond the swing radius: distance to the arc.
    let hinge_y = 0.5 * door.width_m;
    let d = at(-1.2, hinge_y);
    assert!((d - (1.2 - door.width_m)).abs() < 1e-12, "{d}");
    // Beside the door on the approach side: distance to the leaf corner...
    let d = at(0.1, -hinge_y - 0.3);
    assert!((d - (0.1 - half_t).hypot(0.3)).abs() < 1e-12, "{d}");
    // ...or, past the hinge, to the end of the half-disc's diameter (a leaf opened 180°).
    let d = at(0.1, hinge_y + door.width_m + 0.3);
    assert!((d - 0.1_f64.hypot(0.3)).abs() < 1e-12, "{d}");
    // The committed start poses clear it.
    for start in &s.robot.start_poses {
        assert!(
            start_distance_to_door(&start.position_m, &t_world_door, door)
                >= START_POSE_DOOR_CLEARANCE_M
        );
    }
}

#[test]
fn camera_tick_divisor_is_whole_base_ticks_per_frame() {
    use teleassist::scenario::camera_tick_divisor;
    assert_eq!(camera_tick_divisor(31.25, 1000), Some(32));
    assert_eq!(camera_tick_divisor(1000.0, 1000), Some(1));
    assert_eq!(camera_tick_divisor(30.0, 1000), None); // 33.3 ticks
    assert_eq!(camera_tick_divisor(2000.0, 1000), None); // faster than the base tick
    assert_eq!(camera_tick_divisor(0.0, 1000), None);
    assert_eq!(camera_tick_divisor(f64::NAN, 1000), None);
    assert_eq!(camera_tick_divisor(30.0, 0), None);
}

#[test]
fn marker_inside_the_leaf_is_refused() {
    let p = problems_of(&replaced(
        "position_m = [0.023, -0.33, 1.25]",
        "position_m = [0.0, -0.33, 1.25]",
    ));
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].field, "objects[0].door.marker.pose.position_m");
    assert!(p[0].expected.contains("inside"), "{}", p[0]);
    // Flush with the face (x = thickness / 2) is fine.
    let (text, path) = good();
    let flush = text.replacen(
        "position_m = [0.023, -0.33, 1.25]",
        "position_m = [0.022, -0.33, 1.25]",
        1,
    );
    assert_ne!(flush, text);
    parse_scenario(&flush, &path).unwrap_or_else(|e| panic!("{e}"));
}

/// Out-of-range quantities: beyond what a simulation can mean is an error naming the field,
/// the unit and the range; merely unusual is a warning, and the file is still usable.
#[test]
fn physical_ranges_refuse_the_meaningless_and_warn_on_the_implausible() {
    for (from, to, field, expected) in [
        (
            "leaf_mass_kg = 30.0",
            "leaf_mass_kg = 1e300",
            "objects[0].door.leaf_mass_kg",
            "1e300 kg is outside [0.5, 1000] kg",
        ),
        (
            "lever_length_m = 0.12",
            "lever_length_m = 50.0",
            "objects[0].door.lever_length_m",
            "50 m is outside [0.02, 0.5] m",
        ),
        (
            "max_range_m = 4.0",
            "max_range_m = 1e9",
            "head_camera.max_range_m",
            "1e9 m is outside [0.01, 1000] m",
        ),
        (
            "hinge_friction_n_m = 0.5",
            "hinge_friction_n_m = 5000.0",
            "objects[0].door.hinge_friction_n_m",
            "5000 N·m is outside [0, 1000] N·m",
        ),
    ] {
        let p = problems_of(&replaced(from, to));
        let [p] = p.as_slice() else {
            panic!("{to}: expected one problem, got {p:?}");
        };
        assert_eq!(p.field, field);
        assert!(p.expected.contains(expected), "{p}");
    }
    let (_, path) = good();
    let (text, _) = good();
    let (_, warnings) = teleassist::scenario::parse_scenario_with_warnings(&text, &path)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(warnings.is_empty(), "{warnings:?}");
    for (from, to, field, expected) in [
        (
            "leaf_mass_kg = 30.0",
            "leaf_mass_kg = 200.0",
            "objects[0].door.leaf_mass_kg",
            "200 kg is outside [10, 100] kg, what real ones span",
        ),
        (
            "handle_height_m = 0.97",
            "handle_height_m = 1.5",
            "objects[0].door.handle_height_m",
            "ADA 2010 §404.2.7",
        ),
        (
            "handle_spring_stiffness_n_m_per_rad = 2.5",
            "handle_spring_stiffness_n_m_per_rad = 9.0",
            "objects[0].door.handle_spring_stiffness_n_m_per_rad",
            "the force at the grip that unlatches the door",
        ),
    ] {
        let (_, warnings) =
            teleassist::scenario::parse_scenario_with_warnings(&replaced(from, to), &path)
                .unwrap_or_else(|e| panic!("{to}: a warning, not an error: {e}"));
        let [w] = warnings.as_slice() else {
            panic!("{to}: expected one warning, got {warnings:?}");
        };
        assert_eq!(w.field, field);
        assert!(w.expected.contains(expected), "{w}");
    }
    // `validate` lists the warnings and succeeds.
    let dir = tempfile::tempdir().expect("tempdir");
    let heavy = dir.path().join("heavy.toml");
    let text = replaced("leaf_mass_kg = 30.0", "leaf_mass_kg = 200.0").replace(
        "urdf = \"../robots/nadia/nadia.urdf\"",
        &format!(
            "urdf = {:?}",
            root().join("robots/nadia/nadia.urdf").display().to_string()
        ),
    );
    std::fs::write(&heavy, text).expect("write");
    let out = teleassist(&[OsStr::new("validate"), heavy.as_os_str()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("heavy.toml (1 warning(s))"), "{stdout}");
    assert!(
        stdout.contains("warning: objects[0].door.leaf_mass_kg: 200 kg"),
        "{stdout}"
    );
}

/// The README's table of ranges is the code's.
#[test]
fn the_readme_lists_every_physical_range() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let profiles = teleassist::operator::profile_ranges();
    let ranges = teleassist::scenario::ranges::SCENARIO_RANGES
        .iter()
        .chain(teleassist::scenario::ranges::TEMPLATE_RANGES)
        .chain(&profiles);
    for range in ranges {
        let row = range.markdown_row();
        assert!(readme.contains(&row), "README.md lacks the row\n{row}");
    }
}

/// A scenario with `[link]` inserted before its objects.
fn with_link(table: &str) -> String {
    replaced("[[objects]]", &format!("[link]\n{table}\n\n[[objects]]"))
}

#[test]
fn a_link_is_optional_field_by_field_and_read_as_written() {
    let (_, path) = good();
    let absent = parse_scenario(&good().0, &path).expect("no [link]");
    assert!(absent.link.is_instant());
    let empty = parse_scenario(&with_link(""), &path).expect("empty [link]");
    assert!(empty.link.is_instant());
    let text = with_link("video_latency_s = 0.14\ncommand_rate_hz = 10.0");
    let link = parse_scenario(&text, &path).expect("a link").link;
    assert_eq!(
        (
            link.video_latency_s,
            link.command_latency_s,
            link.command_rate_hz
        ),
        (0.14, 0.0, Some(10.0))
    );
}

#[test]
fn a_bad_link_names_each_field_and_what_it_expects() {
    let text = with_link("video_latency_s = -0.1\ncommand_latency_s = 1e9\ncommand_rate_hz = 0.0");
    let p = problems_of(&text);
    let fields: Vec<&str> = p.iter().map(|p| p.field.as_str()).collect();
    assert_eq!(
        fields,
        [
            "link.video_latency_s",
            "link.command_latency_s",
            "link.command_rate_hz"
        ],
        "{p:?}"
    );
    let text = with_link("video_lag_s = 0.1");
    let p = problems_of(&text);
    assert_eq!(p.len(), 1);
    assert!(p[0].expected.contains("video_lag_s"), "{}", p[0]);
    assert_eq!(p[0].line, Some(line_of(&text, "video_lag_s")));
}

#[test]
fn an_assistance_table_sets_the_interface_and_a_bad_one_names_its_line() {
    let (_, path) = good();
    let absent = parse_scenario(&good().0, &path).expect("no [assistance]");
    assert!(absent.assistance.is_default());
    let text = replaced(
        "[[objects]]",
        "[assistance]\njoystick = \"play_pause\"\npreview_plays_first = true\n\n[[objects]]",
    );
    let assistance = parse_scenario(&text, &path).expect("valid").assistance;
    assert_eq!(
        assistance.joystick,
        teleassist::scenario::Joystick::PlayPause
    );
    assert!(assistance.preview_plays_first);
    let text = replaced(
        "[[objects]]",
        "[assistance]\njoystick = \"throttle\"\n\n[[objects]]",
    );
    let p = problems_of(&text);
    assert_eq!(p.len(), 1);
    assert!(
        p[0].expected.contains("proportional") && p[0].expected.contains("play_pause"),
        "{}",
        p[0]
    );
    assert_eq!(p[0].line, Some(line_of(&text, "throttle")));
}
