//! Every committed scenario validates, and survives a TOML round trip unchanged.

use std::path::PathBuf;

use teleassist::scenario::{Scenario, WorldObject, load_scenario, parse_scenario};

use crate::support::root;

fn committed_scenarios() -> Vec<PathBuf> {
    let root = root().join("scenarios");
    let mut files = Vec::new();
    for dir in [root.clone(), root.join("doors")] {
        for entry in std::fs::read_dir(&dir).expect("scenarios directory") {
            let path = entry.expect("directory entry").path();
            if path.extension().is_some_and(|e| e == "toml") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_committed_scenario_validates() {
    let files = committed_scenarios();
    assert!(
        files.len() >= 6,
        "expected at least 6 scenarios, found {files:?}"
    );
    for path in files {
        if let Err(e) = load_scenario(&path) {
            panic!("{e}");
        }
    }
}

#[test]
fn serialized_scenario_parses_back_to_the_same_value() {
    for path in committed_scenarios() {
        let scenario = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
        let text = toml::to_string(&scenario).expect("serializable");
        let back: Scenario = parse_scenario(&text, &path).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, scenario, "{}", path.display());
    }
}

#[test]
fn feasibility_scenario_has_the_papers_setup() {
    let path = root().join("scenarios/door-feasibility.toml");
    let s = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    let names = s.robot.start_pose_names();
    assert_eq!(names, ["left", "centre", "right"]);
    assert_eq!(s.time.limit_s, 120.0);
    assert!(matches!(s.objects.as_slice(), [WorldObject::Door(_)]));
}

#[test]
fn door_variants_differ_from_the_feasibility_door_as_named() {
    let root = root().join("scenarios");
    let door = |file: &str| match load_scenario(&root.join(file))
        .unwrap_or_else(|e| panic!("{e}"))
        .objects
        .remove(0)
    {
        WorldObject::Door(d) => d,
        other => panic!("{file}: expected a door, found {other:?}"),
    };
    let base = door("door-feasibility.toml");
    assert_ne!(door("doors/pull.toml").opening, base.opening);
    assert_ne!(door("doors/left-hinge.toml").hinge_side, base.hinge_side);
    assert!(door("doors/high-handle.toml").handle_height_m > base.handle_height_m);
    let heavy = door("doors/heavy-stiff.toml");
    assert!(heavy.leaf_mass_kg > base.leaf_mass_kg);
    assert!(heavy.handle_spring_stiffness_n_m_per_rad > base.handle_spring_stiffness_n_m_per_rad);
}
