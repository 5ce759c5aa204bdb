//! Affordance templates: the shipped files, placement in the world through the door's joints,
//! save/load round trips and the errors of bad files (DESIGN §5.3).

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use teleassist::assist::{
    AffordanceTemplate, BindError, DoorKinematics, GripperAction, Waypoint, WaypointFrame,
    load_template, load_templates_in, parse_template,
};
use teleassist::pose::{geodesic_angle, so3_exp};
use teleassist::scenario::Opening;

use crate::support::root;

fn affordances() -> PathBuf {
    root().join("scenarios/affordances")
}

/// A right-hinged push door 0.9 m wide, 44 mm thick, lever 0.97 m up and 7 cm from the latch
/// edge, laid out as the module documentation of `sim::door` describes.
fn push_door() -> DoorKinematics {
    let (w, t) = (0.9, 0.044);
    DoorKinematics {
        opening: Opening::Push,
        hinge_point: Point3::new(-0.5 * t, 0.5 * w, 0.0),
        hinge_axis: -Vector3::z(),
        handle_in_leaf: Isometry3::translation(0.5 * t + 0.06, -0.5 * w + 0.07, 0.97),
        handle_axis: -Vector3::x(),
        grasp_in_handle: Isometry3::from_parts(
            Translation3::new(0.0, 0.08, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        ),
        handle_range_rad: 0.785,
        unlatch_angle_rad: 0.52,
    }
}

fn door_in_world() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(2.0, 0.1, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 3.0),
    )
}

#[test]
fn shipped_templates_load_and_open_their_doors() {
    let templates = load_templates_in(&affordances()).expect("the shipped templates are valid");
    let names: Vec<&str> = templates.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["pull-lever-door", "push-lever-door"]);
    let push = &templates[1];
    let world = push.to_world(&push_door(), &door_in_world()).unwrap();
    assert_eq!(world.len(), push.waypoints.len());
    let grippers: Vec<_> = world.iter().filter_map(|w| w.gripper).collect();
    assert_eq!(
        grippers,
        [
            GripperAction::Open,
            GripperAction::Close,
            GripperAction::Open
        ]
    );
    // The pull template does not fit a push door.
    assert!(matches!(
        templates[0].to_world(&push_door(), &door_in_world()),
        Err(BindError::WrongSwing { .. })
    ));
}

#[test]
fn grasp_waypoints_follow_the_hinge_and_the_lever() {
    let door = push_door();
    let t_world_door = door_in_world();
    let push = load_template(&affordances().join("push-lever-door.toml")).unwrap();
    let world = push.to_world(&door, &t_world_door).unwrap();
    let find = |name: &str| {
        let i = push.waypoints.iter().position(|w| w.name == name).unwrap();
        world[i].pose
    };
    let (grasp, turn, opened) = (find("grasp"), find("turn"), find("push"));
    // At rest the grasp waypoint is the door's grasp frame (turned about the lever by the
    // file's grip orientation; its offset has no translation).
    let offset = push
        .waypoints
        .iter()
        .find(|w| w.name == "grasp")
        .unwrap()
        .offset;
    assert_eq!(offset.translation.vector, Vector3::zeros());
    let expected = t_world_door * door.handle_in_leaf * door.grasp_in_handle * offset;
    assert!((grasp.translation.vector - expected.translation.vector).norm() < 1e-12);
    assert!(geodesic_angle(&grasp.rotation, &expected.rotation) < 1e-12);
    // The turn is a rotation about the lever's spindle by 90 % of its range.
    let spindle = t_world_door * Point3::from(door.handle_in_leaf.translation.vector);
    let radius = |p: &Isometry3<f64>| (Point3::from(p.translation.vector) - spindle).norm();
    assert!((radius(&grasp) - radius(&turn)).abs() < 1e-12);
    assert!((geodesic_angle(&grasp.rotation, &turn.rotation) - 0.9 * 0.785).abs() < 1e-9);
    assert!(
        turn.translation.z < grasp.translation.z,
        "the grip end goes down"
    );
    // Opening moves the hand on a horizontal circle about the hinge, away from the approach
    // side (door −X) for a push door, by the leaf angle.
    let hinge = t_world_door * door.hinge_point;
    let horizontal = |p: &Isometry3<f64>| {
        let d = Point3::from(p.translation.vector) - hinge;
        Vector3::new(d.x, d.y, 0.0)
    };
    let (before, after) = (horizontal(&turn), horizontal(&opened));
    assert!((before.norm() - after.norm()).abs() < 1e-12);
    assert!((before.angle(&after) - 0.5).abs() < 1e-9);
    assert!((opened.translation.z - turn.translation.z).abs() < 1e-12);
    let in_door = t_world_door.inverse() * opened;
    let turned_in_door = t_world_door.inverse() * turn;
    assert!(in_door.translation.x < turned_in_door.translation.x);
}

#[test]
fn a_template_that_never_unlatches_is_refused() {
    let push = load_template(&affordances().join("push-lever-door.toml")).unwrap();
    let mut door = push_door();
    door.unlatch_angle_rad = 0.75; // beyond 90 % of 0.785
    assert!(matches!(
        push.to_world(&door, &door_in_world()),
        Err(BindError::NeverUnlatches { .. })
    ));
}

#[test]
fn save_then_load_returns_the_same_template_and_a_failed_save_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let push = load_template(&affordances().join("push-lever-door.toml")).unwrap();
    let path = dir.path().join("edited.toml");
    push.save(&path).unwrap();
    assert_eq!(load_template(&path).unwrap(), push);
    let missing_dir = dir.path().join("no/such/dir/t.toml");
    assert!(push.save(&missing_dir).is_err());
    assert!(!missing_dir.exists());
}

fn waypoint() -> impl Strategy<Value = Waypoint> {
    (
        "[a-z][a-z-]{0,12}",
        any::<bool>(),
        [-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0],
        [-3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0],
        0.01f64..10.0,
        proptest::option::of(prop_oneof![
            Just(GripperAction::Open),
            Just(GripperAction::Close)
        ]),
        0.0f64..1.0,
        0.0f64..3.0,
    )
        .prop_map(
            |(name, grasp, p, r, duration_s, gripper, handle, leaf)| Waypoint {
                name,
                frame: if grasp {
                    WaypointFrame::Grasp
                } else {
                    WaypointFrame::Object
                },
                offset: Isometry3::from_parts(
                    Translation3::new(p[0], p[1], p[2]),
                    so3_exp(&Vector3::from(r)),
                ),
                duration_s,
                gripper,
                handle_turn_fraction: if grasp { handle } else { 0.0 },
                leaf_opening_rad: if grasp { leaf } else { 0.0 },
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// The paper's editing, saving and loading: text → template → text is lossless.
    #[test]
    fn templates_round_trip_through_their_file_text(
        name in "[a-z][a-z0-9-]{0,20}",
        pull in any::<bool>(),
        waypoints in proptest::collection::vec(waypoint(), 1..8),
    ) {
        let template = AffordanceTemplate {
            name,
            opening: if pull { Opening::Pull } else { Opening::Push },
            waypoints,
        };
        let text = template.to_toml();
        let back = parse_template(&text, Path::new("generated.toml"))
            .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        // Positions and every scalar come back to the last bit (shortest round-trip float
        // text); a quaternion is renormalized on reading, which may move its last bit.
        prop_assert_eq!(&back.name, &template.name);
        prop_assert_eq!(back.opening, template.opening);
        prop_assert_eq!(back.waypoints.len(), template.waypoints.len());
        for (a, b) in back.waypoints.iter().zip(&template.waypoints) {
            prop_assert_eq!(a.offset.translation, b.offset.translation);
            prop_assert!(geodesic_angle(&a.offset.rotation, &b.offset.rotation) < 1e-15);
            let same_rest = Waypoint { offset: b.offset, ..a.clone() };
            prop_assert_eq!(&same_rest, b);
        }
    }
}

/// A valid template with one line replaced, and the problem its error must name.
fn broken(replace: &str, with: &str) -> String {
    let text = std::fs::read_to_string(affordances().join("push-lever-door.toml")).unwrap();
    assert!(text.contains(replace), "{replace}");
    text.replacen(replace, with, 1)
}

#[test]
fn bad_template_files_get_specific_errors() {
    let cases: [(&str, String, &str, &str); 9] = [
        (
            "missing field",
            broken("duration_s = 1.5\n", ""),
            "[[waypoints]]",
            "missing field `duration_s`",
        ),
        (
            "unknown field",
            broken("duration_s = 1.5", "duration_s = 1.5\nspeed = 2.0"),
            "[[waypoints]]",
            "unknown field `speed`",
        ),
        (
            "wrong type",
            broken("duration_s = 1.5", "duration_s = \"slow\""),
            "[[waypoints]]",
            "invalid type",
        ),
        (
            "unknown swing",
            broken("opening = \"push\"", "opening = \"sideways\""),
            "(top level)",
            "unknown variant `sideways`, expected `push` or `pull`",
        ),
        (
            "negative duration",
            broken("duration_s = 1.5", "duration_s = -1.5"),
            "waypoints[0].duration_s",
            "-1.5 is not a positive finite number",
        ),
        (
            "handle beyond its range",
            broken("handle_turn_fraction = 0.9", "handle_turn_fraction = 1.2"),
            "waypoints[3].handle_turn_fraction",
            "1.2 is outside [0, 1]",
        ),
        (
            "not a unit quaternion",
            broken(
                "orientation_xyzw = [-0.7071068, 0.0, 0.0, 0.7071068]",
                "orientation_xyzw = [-0.7071068, 0.0, 0.5, 0.7071068]",
            ),
            "waypoints[0].orientation_xyzw",
            "a unit quaternion",
        ),
        (
            "object frame carried by the leaf",
            broken(
                "frame = \"grasp\"              # whose",
                "frame = \"object\"              # whose",
            ),
            "waypoints[3].frame",
            "\"grasp\" for a waypoint carried",
        ),
        (
            "negative leaf opening",
            broken(
                "leaf_opening_rad = 0.5       # 29°",
                "leaf_opening_rad = -0.5       # 29°",
            ),
            "waypoints[5].leaf_opening_rad",
            "not a non-negative",
        ),
    ];
    for (what, text, field, expected) in cases {
        let error = parse_template(&text, Path::new("bad.toml")).expect_err(what);
        let message = error.to_string();
        assert!(message.starts_with("bad.toml: "), "{what}: {message}");
        let problem = error
            .problems()
            .iter()
            .find(|p| p.field.contains(field))
            .unwrap_or_else(|| panic!("{what}: no problem at {field}: {message}"));
        assert!(
            problem.expected.contains(expected),
            "{what}: {problem} does not say {expected:?}"
        );
        if [
            "missing field",
            "unknown field",
            "wrong type",
            "unknown swing",
        ]
        .contains(&what)
        {
            assert!(problem.line.is_some(), "{what}: {problem} has no line");
        }
    }
    assert!(
        parse_template(
            "name = \"x\"\nopening = \"push\"\nwaypoints = []\n",
            Path::new("e.toml")
        )
        .unwrap_err()
        .problems()
        .iter()
        .any(|p| p.field == "waypoints")
    );
    assert!(load_template(Path::new("/no/such/template.toml")).is_err());
}

/// A waypoint beyond what a simulation can mean is refused; merely unusual is a warning that
/// `validate` lists for a template as for a scenario.
#[test]
fn template_quantities_have_physical_ranges() {
    let path = affordances().join("push-lever-door.toml");
    for (replace, with, field, expected) in [
        (
            "duration_s = 1.5",
            "duration_s = 1e300",
            "waypoints[0].duration_s",
            "1e300 s is outside [0.001, 600] s",
        ),
        (
            "position_m = [0.0, 0.0, -0.10]",
            "position_m = [0.0, 0.0, -40.0]",
            "waypoints[0].position_m",
            "its distance from the frame: 40 m is outside [0, 5] m",
        ),
    ] {
        let e = teleassist::assist::parse_template(&broken(replace, with), &path)
            .expect_err("out of range");
        let [p] = e.problems() else {
            panic!("{with}: {e}");
        };
        assert_eq!(p.field, field);
        assert!(p.expected.contains(expected), "{p}");
    }
    let (_, warnings) = teleassist::assist::parse_template_with_warnings(
        &broken("duration_s = 1.5", "duration_s = 30.0"),
        &path,
    )
    .expect("usable");
    let [w] = warnings.as_slice() else {
        panic!("{warnings:?}");
    };
    assert_eq!(w.field, "waypoints[0].duration_s");
    assert!(w.expected.contains("30 s is outside [0.1, 10] s"), "{w}");
    let dir = tempfile::tempdir().expect("tempdir");
    let slow = dir.path().join("slow.toml");
    std::fs::write(&slow, broken("duration_s = 1.5", "duration_s = 30.0")).expect("write");
    let out = crate::support::teleassist(&[std::ffi::OsStr::new("validate"), slow.as_os_str()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("slow.toml (1 warning(s))")
            && stdout.contains("waypoints[0].duration_s: 30 s"),
        "{stdout}"
    );
}
