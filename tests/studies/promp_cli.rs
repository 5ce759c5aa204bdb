//! The ProMP command-line forms end to end: `train`, `condition`, `recognize`.

use std::path::Path;
use std::process::Output;

use crate::support::teleassist;

fn ok(output: Output) -> String {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).unwrap()
}

/// Plain 2-D demonstrations of a reach from `start` to `goal`, with per-file variations of
/// the path and of the end point (in two independent directions).
fn write_task(dir: &Path, start: [f64; 2], goal: [f64; 2]) {
    std::fs::create_dir_all(dir).unwrap();
    for k in 0..5 {
        let samples = 30 + 3 * k;
        let mut text = String::from("x,y\n");
        for t in 0..samples {
            let s = t as f64 / (samples - 1) as f64;
            let s = s * s * (3.0 - 2.0 * s);
            let wobble = 0.01 * k as f64 * (std::f64::consts::PI * s).sin();
            let end = [goal[0] + 0.05 * k as f64, goal[1] + 0.03 * (k % 2) as f64];
            let x = start[0] + (end[0] - start[0]) * s + wobble;
            let y = start[1] + (end[1] - start[1]) * s - wobble;
            text.push_str(&format!("{x},{y}\n"));
        }
        std::fs::write(dir.join(format!("{k}.csv")), text).unwrap();
    }
}

#[test]
fn train_condition_recognize_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    write_task(&root.join("left"), [0.0, 0.0], [-1.0, 1.0]);
    write_task(&root.join("right"), [0.0, 0.0], [1.0, 1.0]);
    let path = |name: &str| root.join(name).to_str().unwrap().to_string();

    for task in ["left", "right"] {
        let out = ok(teleassist(&[
            "train",
            "--demos",
            &path(task),
            "--layout",
            "plain",
            "--out",
            &path(&format!("{task}.json")),
            "--basis",
            "dfki",
            "--basis-count",
            "12",
        ]));
        assert!(out.contains("5 demonstrations"), "{out}");
    }

    // Condition the right reach on a via-point and a shifted goal.
    ok(teleassist(&[
        "condition",
        &path("right.json"),
        "--via",
        "0,0,0",
        "--goal",
        "1.05,1.02",
        "--via-noise",
        "1e-8",
        "--samples",
        "21",
        "--out",
        &path("traj.csv"),
    ]));
    let traj = std::fs::read_to_string(path("traj.csv")).unwrap();
    let lines: Vec<&str> = traj.lines().collect();
    assert_eq!(lines[0], "z,v0,v1,std_v0,std_v1");
    assert_eq!(lines.len(), 22);
    let last: Vec<f64> = lines[21].split(',').map(|c| c.parse().unwrap()).collect();
    assert_eq!(last[0], 1.0);
    // The demonstrated end points vary in both coordinates, so the goal is reachable.
    assert!(
        (last[1] - 1.05).abs() < 1e-3 && (last[2] - 1.02).abs() < 1e-3,
        "{}",
        lines[21]
    );

    // A prefix of a left reach is recognized as left.
    let left = std::fs::read_to_string(root.join("left/2.csv")).unwrap();
    let prefix: String = left.lines().take(12).map(|l| format!("{l}\n")).collect();
    std::fs::write(path("prefix.csv"), prefix).unwrap();
    let out = ok(teleassist(&[
        "recognize",
        &path("left.json"),
        &path("right.json"),
        "--obs",
        &path("prefix.csv"),
    ]));
    let decision = out.lines().last().unwrap();
    assert!(
        decision.starts_with("decision: ") && decision.ends_with("left.json"),
        "{out}"
    );
    assert_eq!(
        out.lines().filter(|l| l.contains(".json ")).count(),
        2,
        "{out}"
    );

    // The same model twice is ambiguous.
    let out = ok(teleassist(&[
        "recognize",
        &path("left.json"),
        &path("left.json"),
        "--obs",
        &path("prefix.csv"),
    ]));
    assert!(out.contains("decision: ambiguous"), "{out}");
}

#[test]
fn recognize_with_motion_start_on_pose_models() {
    use rand::SeedableRng;
    use teleassist::promp::synthetic::{ReachSpec, reach_demonstrations};

    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let demos = reach_demonstrations(
        &ReachSpec::default(),
        &mut rand_chacha::ChaCha8Rng::seed_from_u64(11),
    );
    let row = |d: &nalgebra::DMatrix<f64>, t: usize| {
        (0..7)
            .map(|c| d[(t, c)].to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    std::fs::create_dir_all(root.join("reach")).unwrap();
    for (i, d) in demos.iter().enumerate() {
        let text: String = (0..d.nrows()).map(|t| row(d, t) + "\n").collect();
        std::fs::write(root.join(format!("reach/{i:02}.csv")), text).unwrap();
    }
    let path = |name: &str| root.join(name).to_str().unwrap().to_string();
    ok(teleassist(&[
        "train",
        "--demos",
        &path("reach"),
        "--layout",
        "pose",
        "--sample-period",
        "0.05",
        "--out",
        &path("reach.json"),
    ]));

    // Five still samples, then the first third of a reach.
    let d = &demos[3];
    let mut prefix: String = (0..5).map(|_| row(d, 0) + "\n").collect();
    prefix.extend((0..d.nrows() / 3).map(|t| row(d, t) + "\n"));
    std::fs::write(path("prefix.csv"), &prefix).unwrap();
    let out = ok(teleassist(&[
        "recognize",
        &path("reach.json"),
        "--obs",
        &path("prefix.csv"),
        "--detect-start",
    ]));
    assert!(out.lines().last().unwrap().ends_with("reach.json"), "{out}");

    // A hand that never moves has no motion start: one error line, non-zero exit.
    let still: String = (0..10).map(|_| row(d, 0) + "\n").collect();
    std::fs::write(path("still.csv"), still).unwrap();
    let output = teleassist(&[
        "recognize",
        &path("reach.json"),
        "--obs",
        &path("still.csv"),
        "--detect-start",
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1);
    assert!(stderr.contains("never moves"), "{stderr}");
}
