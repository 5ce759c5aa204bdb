//! `trial --from-study`: one trial of a study rerun as the study ran it, from the plan in its
//! trials file's header, checked against the study's row; a trial the file does not hold is
//! named with what it does hold.

use crate::support::teleassist;

fn text(out: &std::process::Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_study_trial_reruns_as_its_row_says_and_a_changed_row_is_reported() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = dir.path().to_str().expect("utf-8 path");
    // One trial of the 12 (expert 1, left, DC): shard 1 of 12.
    let study = teleassist(&[
        "study",
        "scenarios/door-feasibility.toml",
        "--operators",
        "1",
        "--time-limit",
        "3",
        "--shard",
        "1/12",
        "--out",
        out,
    ]);
    assert!(study.status.success(), "{:?}", text(&study));
    let shard = dir.path().join("trials-shard-1-of-12.csv");
    let shard_arg = shard.to_str().expect("utf-8 path");
    let history = dir.path().join("history.csv");
    let rerun = |shard: &str, population: &str, operator: &str| {
        teleassist(&[
            "trial",
            "--from-study",
            shard,
            "--population",
            population,
            "--operator-index",
            operator,
            "--start",
            "left",
            "--method",
            "dc",
            "--history",
            history.to_str().expect("utf-8 path"),
        ])
    };
    let same = rerun(shard_arg, "expert", "1");
    let (stdout, stderr) = text(&same);
    assert!(same.status.success(), "{stdout}{stderr}");
    assert!(
        stdout.contains("study row                   the same as the rerun"),
        "{stdout}"
    );
    let rows = std::fs::read_to_string(&history).expect("history written");
    assert_eq!(rows.lines().count(), 1 + 150, "a header and 3 s at 50 Hz");
    assert!(rows.lines().next().unwrap().contains("capture_margin"));

    // The same file with another time on task in the row: the rerun says so.
    let original = std::fs::read_to_string(&shard).expect("shard");
    let row = original.lines().last().expect("a row").to_string();
    let fields: Vec<&str> = row.split(',').collect();
    let mut changed_fields = fields.clone();
    changed_fields[6] = "2.999";
    let changed = original.replace(&row, &changed_fields.join(","));
    let changed_path = dir.path().join("changed").join("trials-shard-1-of-12.csv");
    std::fs::create_dir_all(changed_path.parent().unwrap()).expect("dir");
    std::fs::write(&changed_path, changed).expect("write");
    let differs = rerun(changed_path.to_str().unwrap(), "expert", "1");
    let (stdout, _) = text(&differs);
    assert!(differs.status.success());
    assert!(stdout.contains("DIFFERS from the rerun"), "{stdout}");
    assert!(stdout.contains(",2.999,"), "{stdout}");

    // What the file does not hold.
    let wrong = rerun(shard_arg, "beginner", "1");
    let (_, stderr) = text(&wrong);
    assert!(!wrong.status.success());
    assert!(
        stderr.contains("beginner") && stderr.contains("has the populations expert, novice"),
        "{stderr}"
    );
    let absent = rerun(shard_arg, "novice", "1");
    let (_, stderr) = text(&absent);
    assert!(!absent.status.success());
    assert!(stderr.contains("has no such trial"), "{stderr}");

    // What the plan fixes cannot be changed, and an operator's options need an operator.
    for option in [["--plant", "rapier"], ["--duration", "2"]] {
        let mut args = vec![
            "trial",
            "--from-study",
            shard_arg,
            "--population",
            "expert",
            "--start",
            "left",
        ];
        args.extend(option);
        let refused = teleassist(&args);
        let (_, stderr) = text(&refused);
        assert!(!refused.status.success());
        assert!(stderr.contains(option[0]), "{stderr}");
    }
    for option in [["--method", "dc-aa"], ["--operator-index", "3"]] {
        let mut args = vec!["trial", "--script", "stand", "--duration", "0.1"];
        args.extend(option);
        let refused = teleassist(&args);
        let (_, stderr) = text(&refused);
        assert!(!refused.status.success());
        assert!(
            stderr.contains(option[0]) && stderr.contains("give --operator or --from-study"),
            "{stderr}"
        );
    }
}
