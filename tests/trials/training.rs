//! The training phase: the demonstrator's punches and the cached task models of
//! `teleassist train-tasks`.

use std::path::Path;
use std::sync::OnceLock;

use nalgebra::{DMatrix, Vector3};

use teleassist::assist::predict::pose_rows;
use teleassist::pose::{geodesic_angle, quaternion_to_xyzw};
use teleassist::promp::io::{DemoLayout, load_body_part_set, load_model};
use teleassist::promp::model::{linspace_phases, resample_linear};
use teleassist::promp::{PoseProMP, ValueLayout};
use teleassist::robot::nadia_urdf_path;
use teleassist::runtime::{TrialSettings, TrialSetup};
use teleassist::training::{
    CHEST_PART, LEFT_FOREARM_PART, LEFT_HAND_PART, PunchDemonstration, PunchLibrary, PunchSpec,
    PunchSplit, PunchTechnique, TrainOptions, TrainingError, demonstrator_profile_path,
    learn_scenario_punches, train_tasks,
};

use crate::support::root;

/// The punch scenario trained once into a temporary directory (the directory is kept for
/// the test process's lifetime).
fn punch() -> &'static (tempfile::TempDir, PunchLibrary) {
    static PUNCH: OnceLock<(tempfile::TempDir, PunchLibrary)> = OnceLock::new();
    PUNCH.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temporary directory");
        let outcome = train_tasks(
            &root().join("scenarios/punch-rms.toml"),
            dir.path(),
            &TrainOptions::default(),
        )
        .expect("the punch scenario trains");
        assert!(outcome.door.is_none(), "the punch scenario has no door");
        let library = outcome.punch.expect("punch models");
        (dir, library)
    })
}

/// The same punches with the robot at the start pose's heading every time (no heading
/// spread), so that the target frame's axes are the robot's and a technique's shape can be
/// measured along them.
fn punch_square_on() -> &'static PunchLibrary {
    static PUNCH: OnceLock<PunchLibrary> = OnceLock::new();
    PUNCH.get_or_init(|| {
        let spec = PunchSpec {
            heading_sd_rad: 0.0,
            ..PunchSpec::default()
        };
        learn_scenario_punches(
            &root().join("scenarios/punch-rms.toml"),
            &demonstrator_profile_path(),
            &spec,
        )
        .expect("the punch scenario trains")
    })
}

fn of(library: &PunchLibrary, technique: PunchTechnique) -> Vec<&PunchDemonstration> {
    library
        .training()
        .filter(|d| d.technique == technique)
        .collect()
}

#[test]
fn punches_are_nine_per_technique_and_ten_held_out() {
    let (_, library) = punch();
    for technique in PunchTechnique::ALL {
        assert_eq!(of(library, technique).len(), 9, "{}", technique.name());
    }
    assert_eq!(library.training().count(), 27);
    assert_eq!(library.tests().count(), 10);
    for d in &library.demonstrations {
        assert!(
            d.left_palm.len() >= 15,
            "{} {} {} has {} samples",
            d.technique.name(),
            d.split.name(),
            d.index,
            d.left_palm.len()
        );
        assert_eq!(d.ik_holds, 0, "the IK never failed");
        assert_eq!(d.left_forearm.len(), d.left_palm.len());
        assert_eq!(d.chest.len(), d.left_palm.len());
    }
}

#[test]
fn every_punch_ends_on_the_pad_face_near_its_aim() {
    let (_, library) = punch();
    // The pad of scenarios/punch-rms.toml: 0.2 × 0.25 × 0.35 m, struck on its face toward
    // the robot (−X of the target frame).
    assert_eq!(library.face_normal, Vector3::new(-1.0, 0.0, 0.0));
    let half = Vector3::new(0.1, 0.125, 0.175);
    let mut worst_plane: f64 = 0.0;
    let mut worst_aim: f64 = 0.0;
    for d in &library.demonstrations {
        let end = d.left_palm.last().expect("samples").translation.vector;
        let off_plane = (end - library.face_centre).dot(&library.face_normal).abs();
        let off_aim = (end - d.strike_point).norm();
        worst_plane = worst_plane.max(off_plane);
        worst_aim = worst_aim.max(off_aim);
        // On the face, within 5 cm of the aimed point (the demonstrator's aim noise is 1 cm
        // per axis, and the ghost lags along the approach, which a robot turned away from the
        // pad makes oblique) and so of the face's plane.
        assert!(
            end.y.abs() < half.y && end.z.abs() < half.z && off_aim < 0.05,
            "{} {} {} ends at {end:?}: {off_plane:.3} m off the face, {off_aim:.3} m off its aim",
            d.technique.name(),
            d.split.name(),
            d.index
        );
    }
    eprintln!(
        "ends: worst {:.1} mm off the face plane, {:.1} mm off the aimed point",
        worst_plane * 1e3,
        worst_aim * 1e3
    );
}

/// Outward (+Y, the punching side) excursion beyond both ends, and the drop below both ends.
fn excursions(d: &PunchDemonstration) -> (f64, f64) {
    let p: Vec<Vector3<f64>> = d.left_palm.iter().map(|p| p.translation.vector).collect();
    let (first, last) = (p[0], p[p.len() - 1]);
    let max_y = p.iter().map(|v| v.y).fold(f64::MIN, f64::max);
    let min_z = p.iter().map(|v| v.z).fold(f64::MAX, f64::min);
    (max_y - first.y.max(last.y), first.z.min(last.z) - min_z)
}

#[test]
fn hooks_come_around_the_side_and_uppercuts_from_below() {
    let library = punch_square_on();
    let stats = |technique| {
        let e: Vec<(f64, f64)> = of(library, technique)
            .iter()
            .map(|d| excursions(d))
            .collect();
        let lateral = e.iter().map(|x| x.0);
        let drop = e.iter().map(|x| x.1);
        (
            lateral.clone().fold(f64::MAX, f64::min),
            lateral.fold(f64::MIN, f64::max),
            drop.clone().fold(f64::MAX, f64::min),
            drop.fold(f64::MIN, f64::max),
        )
    };
    let [jab, hook, uppercut] = PunchTechnique::ALL.map(stats);
    for (t, s) in PunchTechnique::ALL.iter().zip([jab, hook, uppercut]) {
        eprintln!(
            "{:<8} lateral {:.3}–{:.3} m, drop {:.3}–{:.3} m",
            t.name(),
            s.0,
            s.1,
            s.2,
            s.3
        );
    }
    // Every hook swings out at least 8 cm more than any jab; every uppercut dips at least
    // 8 cm more than any jab or hook.
    assert!(hook.0 > jab.1 + 0.08, "hook {hook:?} vs jab {jab:?}");
    assert!(
        uppercut.2 > jab.3 + 0.08,
        "uppercut {uppercut:?} vs jab {jab:?}"
    );
    assert!(
        uppercut.2 > hook.3 + 0.08,
        "uppercut {uppercut:?} vs hook {hook:?}"
    );
}

/// A part's demonstrations as rows of its layout.
fn rows(part: &str, d: &PunchDemonstration) -> DMatrix<f64> {
    let orientations = |qs: &[nalgebra::UnitQuaternion<f64>]| {
        let r: Vec<[f64; 4]> = qs.iter().map(quaternion_to_xyzw).collect();
        DMatrix::from_fn(r.len(), 4, |i, c| r[i][c])
    };
    match part {
        LEFT_HAND_PART => pose_rows(d.left_palm.iter().copied()),
        LEFT_FOREARM_PART => orientations(&d.left_forearm),
        _ => orientations(&d.chest),
    }
}

/// RMS over samples and demonstrations of the distance between each demonstration
/// (resampled to the model's length, in its learned space) and the model's mean:
/// (position m, orientation rad) — position only for a pose layout.
fn rms_to_mean(model: &PoseProMP, part: &str, demos: &[&PunchDemonstration]) -> (f64, f64) {
    let len = model.promp().mean_length();
    let mean = model.promp().mean_trajectory(&linspace_phases(len));
    let (mut position, mut orientation, mut n) = (0.0, 0.0, 0usize);
    for d in demos {
        let learned = resample_linear(&model.to_learned_rows(&rows(part, d)).expect("rows"), len);
        for t in 0..len {
            let e = learned.row(t) - mean.row(t);
            match model.layout() {
                ValueLayout::Pose => {
                    position += e.columns(0, 3).norm_squared();
                    orientation += e.columns(3, 3).norm_squared();
                }
                _ => orientation += e.norm_squared(),
            }
            n += 1;
        }
    }
    (
        (position / n as f64).sqrt(),
        (orientation / n as f64).sqrt(),
    )
}

#[test]
fn learned_means_reproduce_the_demonstrations_mean() {
    let (_, library) = punch();
    let training: Vec<&PunchDemonstration> = library.training().collect();
    for (part, model) in &library.models.parts {
        let len = model.promp().mean_length();
        let mean = model.promp().mean_trajectory(&linspace_phases(len));
        let mut average = DMatrix::zeros(len, mean.ncols());
        for d in &training {
            average += resample_linear(&model.to_learned_rows(&rows(part, d)).expect("rows"), len);
        }
        average /= training.len() as f64;
        let dims = mean.ncols();
        let (mut position, mut orientation): (f64, f64) = (0.0, 0.0);
        for t in 0..len {
            let e = mean.row(t) - average.row(t);
            if dims == 6 {
                position = position.max(e.columns(0, 3).norm());
                orientation = orientation.max(e.columns(3, 3).norm());
            } else {
                orientation = orientation.max(e.norm());
            }
        }
        eprintln!(
            "{part}: mean length {len}, max |ProMP mean − demonstration mean| {:.2} mm, {:.4} rad",
            position * 1e3,
            orientation
        );
        // 20 basis functions over ~40 samples: the mean is reproduced to a few mm / 0.02 rad.
        assert!(position < 0.005 && orientation < 0.02, "{part}");
        // Fig. 6-like: the spread of each technique around the one model.
        for technique in PunchTechnique::ALL {
            let (p, o) = rms_to_mean(model, part, &of(library, technique));
            let position = match model.layout() {
                ValueLayout::Pose => format!("{:.1} cm, ", p * 100.0),
                _ => String::new(),
            };
            eprintln!(
                "  {:<8} RMS to the ProMP mean: {position}{o:.3} rad",
                technique.name()
            );
        }
    }
}

#[test]
fn chest_turns_into_the_punch() {
    let (_, library) = punch();
    for d in library.training() {
        let turn = geodesic_angle(&d.chest[0], d.chest.last().expect("samples"));
        assert!(
            turn > 0.05,
            "{} {}: chest turned {turn:.3} rad",
            d.technique.name(),
            d.index
        );
    }
}

#[test]
fn cached_files_load_back_as_the_learned_models() {
    let (dir, library) = punch();
    let set = load_body_part_set(&dir.path().join("punch-rms/punch.json")).expect("loads");
    let names: Vec<&str> = set.parts.keys().map(String::as_str).collect();
    assert_eq!(names, [CHEST_PART, LEFT_FOREARM_PART, LEFT_HAND_PART]);
    for (name, model) in &set.parts {
        let learned = &library.models.parts[name];
        assert_eq!(model.layout(), learned.layout());
        assert_eq!(model.promp().mean_weights(), learned.promp().mean_weights());
    }
    let csv = std::fs::read_to_string(dir.path().join("punch-rms/punch-demonstrations.csv"))
        .expect("csv");
    let samples: usize = library
        .demonstrations
        .iter()
        .map(|d| d.left_palm.len())
        .sum();
    assert_eq!(csv.lines().count(), samples + 1);
    assert_eq!(
        csv.lines().filter(|l| l.contains(",test,")).count(),
        library
            .demonstrations
            .iter()
            .filter(|d| d.split == PunchSplit::Test)
            .map(|d| d.left_palm.len())
            .sum::<usize>()
    );
}

fn read_dir_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("directory")
        .map(|e| {
            let e = e.expect("entry");
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).expect("file"),
            )
        })
        .collect();
    files.sort();
    files
}

#[test]
fn training_twice_writes_identical_bytes_and_door_models_are_the_assisted_runs() {
    let scenario = root().join("scenarios/door-feasibility.toml");
    let [a, b] = [(); 2].map(|_| tempfile::tempdir().expect("temporary directory"));
    for dir in [&a, &b] {
        train_tasks(&scenario, dir.path(), &TrainOptions::default()).expect("trains");
    }
    let (fa, fb) = (
        read_dir_bytes(&a.path().join("door-feasibility")),
        read_dir_bytes(&b.path().join("door-feasibility")),
    );
    let names: Vec<&str> = fa.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "door-demonstrations.csv",
            "open-lever.json",
            "push-leaf.json"
        ]
    );
    assert!(fa == fb, "two runs differ");

    // The cached door models are the library the assisted runs learn.
    let setup = TrialSetup::door_assistance(&scenario, TrialSettings::default()).expect("setup");
    let assistance = setup.assistance.as_ref().expect("assistance");
    for task in &assistance.library.tasks {
        let saved = load_model(
            &a.path()
                .join("door-feasibility")
                .join(format!("{}.json", task.task.name)),
        )
        .expect("loads");
        assert_eq!(saved.demo_layout, DemoLayout::Pose);
        assert_eq!(
            saved.model.promp().mean_weights(),
            task.task.hand.promp().mean_weights()
        );
    }

    let punch_scenario = root().join("scenarios/punch-rms.toml");
    let c = tempfile::tempdir().expect("temporary directory");
    train_tasks(&punch_scenario, c.path(), &TrainOptions::default()).expect("trains");
    let (dir, _) = punch();
    assert!(
        read_dir_bytes(&c.path().join("punch-rms"))
            == read_dir_bytes(&dir.path().join("punch-rms")),
        "two punch runs differ"
    );
}

#[test]
fn bad_scenarios_are_errors_naming_the_file_and_write_nothing() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = dir.path().join("models");

    let missing = dir.path().join("no-such-scenario.toml");
    let e = train_tasks(&missing, &out, &TrainOptions::default()).expect_err("missing file");
    assert!(e.to_string().contains("no-such-scenario.toml"), "{e}");

    // The punch scenario without its target: neither a door nor a punch target.
    let text = std::fs::read_to_string(root().join("scenarios/punch-rms.toml")).expect("scenario");
    let cut = text.find("[[objects]]").expect("objects");
    let urdf = nadia_urdf_path();
    let empty = "objects = []\n".to_string()
        + &text[..cut].replace(
            "urdf = \"../robots/nadia/nadia.urdf\"",
            &format!("urdf = {:?}", urdf.display().to_string()),
        );
    let empty_path = dir.path().join("empty-room.toml");
    std::fs::write(&empty_path, empty).expect("write");
    let e = train_tasks(&empty_path, &out, &TrainOptions::default()).expect_err("no objects");
    let message = e.to_string();
    eprintln!("{message}");
    assert!(
        message.contains("empty-room.toml") && message.contains("door or punch target"),
        "{message}"
    );

    // A demonstrator profile that does not exist: the punch scenario fails, naming it.
    let options = TrainOptions {
        demonstrator: dir.path().join("nobody.toml"),
        ..TrainOptions::default()
    };
    let e =
        train_tasks(&root().join("scenarios/punch-rms.toml"), &out, &options).expect_err("profile");
    assert!(matches!(e, TrainingError::Punch { .. }), "{e}");
    assert!(e.to_string().contains("nobody.toml"), "{e}");

    // The pad moved 1 m farther away: out of reach, an error rather than models of misses.
    let far = text
        .replace(
            "position_m = [0.6, 0.15, 1.3]",
            "position_m = [1.6, 0.15, 1.3]",
        )
        .replace(
            "urdf = \"../robots/nadia/nadia.urdf\"",
            &format!("urdf = {:?}", urdf.display().to_string()),
        );
    assert_ne!(far, text);
    let far_path = dir.path().join("far-pad.toml");
    std::fs::write(&far_path, far).expect("write");
    let e = train_tasks(&far_path, &out, &TrainOptions::default()).expect_err("out of reach");
    let message = e.to_string();
    eprintln!("{message}");
    assert!(
        message.contains("far-pad.toml") && message.contains("reach"),
        "{message}"
    );

    assert!(!out.exists(), "nothing is written on error");
}

#[test]
fn a_scenario_with_a_door_and_a_target_trains_both() {
    // The feasibility door with a pad placed within the left arm's reach of its start poses.
    let text =
        std::fs::read_to_string(root().join("scenarios/door-feasibility.toml")).expect("scenario");
    let urdf = nadia_urdf_path();
    let both = text
        .replace(
            "urdf = \"../robots/nadia/nadia.urdf\"",
            &format!("urdf = {:?}", urdf.display().to_string()),
        )
        .replace("[success]\n", "[success]\ntargets_hit = 1\n")
        + "[[objects]]\n[objects.punch_target]\nname = \"pad\"\n\
           pose = { position_m = [2.3, 0.25, 1.3], orientation_xyzw = [0.0, 0.0, 0.0, 1.0] }\n\
           size_m = [0.2, 0.25, 0.35]\nhit_speed_threshold_m_per_s = 2.0\n";
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("door-and-pad.toml");
    std::fs::write(&path, both).expect("write");
    let outcome = train_tasks(&path, dir.path(), &TrainOptions::default()).expect("trains");
    assert!(outcome.door.is_some() && outcome.punch.is_some());
    let files = read_dir_bytes(&dir.path().join("door-and-pad"));
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "door-demonstrations.csv",
            "open-lever.json",
            "punch-demonstrations.csv",
            "punch.json",
            "push-leaf.json"
        ]
    );
    // The door's models do not depend on the pad: they are the committed door-feasibility cache
    // (which `.ci/run` also regenerates).
    for name in [
        "open-lever.json",
        "push-leaf.json",
        "door-demonstrations.csv",
    ] {
        let committed = std::fs::read(root().join("results/models/door-feasibility").join(name))
            .expect("committed");
        let trained = &files.iter().find(|(n, _)| n == name).expect("trained").1;
        assert!(
            *trained == committed,
            "{name} differs from the committed cache"
        );
    }
}
