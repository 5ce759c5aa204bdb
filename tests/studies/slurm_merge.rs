//! What job arrays lean on (scripts/slurm/): the merge names the shards that are missing, given
//! twice, split another way or of another plan; an output directory says which shards it holds
//! and refuses another study's files; `study --plan-shards` reports both for a script; `study
//! --shard` and `merge` refuse a directory of another study before writing anything. Shard
//! files are written by hand from a plan, so nothing here runs a trial.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::support::feasibility_setup::cli_plan;
use crate::support::root;
use teleassist::operator::Method;
use teleassist::studies::feasibility::{
    Shard, StudyPlan, TrialRecord, index_ranges, merge_shards, plan_differences, shard_file_name,
    shard_of_file_name, shards_in_dir, trials_csv,
};

/// The plan of `study scenarios/door-feasibility.toml --operators 1 --time-limit 4` (12 trials).
fn plan() -> StudyPlan {
    cli_plan(1, 4.0)
}

/// Shard `k/n` of `plan` as its file's text, with made-up outcomes.
fn shard_text(plan: &StudyPlan, k: u64, n: u64) -> String {
    let shard = Shard { index: k, count: n };
    let records: Vec<TrialRecord> = plan
        .shard_keys(shard)
        .into_iter()
        .map(|key| TrialRecord {
            key,
            seed: plan.trial_seed(key),
            completed: key.method == Method::Assisted,
            time_on_task_ms: 3_250,
            attempts: 1,
            failures: [0; 4],
            fell_back_to_dc: false,
            fell: false,
            max_opening: "0.400000".into(),
            fault: None,
        })
        .collect();
    trials_csv(plan, shard, &records)
}

fn named(plan: &StudyPlan, ks: &[u64], n: u64) -> Vec<(String, String)> {
    ks.iter()
        .map(|&k| {
            (
                format!("s/{}", shard_file_name(Shard { index: k, count: n })),
                shard_text(plan, k, n),
            )
        })
        .collect()
}

fn error_of(result: Result<impl std::fmt::Debug, impl std::fmt::Display>) -> String {
    result
        .map(|ok| panic!("expected an error, got {ok:?}"))
        .unwrap_err()
        .to_string()
}

#[test]
fn a_missing_shard_is_named() {
    let plan = plan();
    let e = error_of(merge_shards(&named(&plan, &[1, 2, 4], 4)));
    assert_eq!(
        e,
        "s/trials-shard-1-of-4.csv: expected shards 1/4 … 4/4 once each: missing 3/4"
    );
    let e = error_of(merge_shards(&named(&plan, &[4], 4)));
    assert!(e.ends_with("once each: missing 1/4, 2/4, 3/4"), "{e}");
    // Many missing: as ranges.
    let e = error_of(merge_shards(&named(&plan, &[5], 12)));
    assert!(e.ends_with("once each: missing 1-4,6-12 of 12"), "{e}");
    assert!(merge_shards(&named(&plan, &[1, 2, 3, 4], 4)).is_ok());
}

#[test]
fn a_shard_given_twice_is_named_with_its_files() {
    let plan = plan();
    let mut shards = named(&plan, &[1, 2], 2);
    shards.push(("t/again.csv".into(), shard_text(&plan, 2, 2)));
    let e = error_of(merge_shards(&shards));
    assert!(
        e.ends_with("once each: 2/2 given 2 times (s/trials-shard-2-of-2.csv, t/again.csv)"),
        "{e}"
    );
}

#[test]
fn shards_of_different_plans_do_not_merge() {
    let plan = plan();
    let other = StudyPlan {
        seed: 2,
        operators: 3,
        ..plan.clone()
    };
    let mut shards = named(&plan, &[1], 2);
    shards.push(("b.csv".into(), shard_text(&other, 2, 2)));
    let e = error_of(merge_shards(&shards));
    assert_eq!(
        e,
        "b.csv: a shard of another study than s/trials-shard-1-of-2.csv: operators 3 where \
         s/trials-shard-1-of-2.csv has 1, seed 2 where s/trials-shard-1-of-2.csv has 1"
    );
    // A field with spaces is quoted.
    let profiles = StudyPlan {
        profiles: vec!["a.toml".into(), "b.toml".into()],
        ..plan.clone()
    };
    assert_eq!(
        plan_differences(&profiles, &plan, "this study"),
        "profiles \"a.toml b.toml\" where this study has \"operators/expert.toml operators/novice.toml\""
    );
    assert_eq!(plan_differences(&plan, &plan, "x"), "");
    // The same plan split two ways.
    let mut shards = named(&plan, &[1], 4);
    shards.push(("c.csv".into(), shard_text(&plan, 2, 2)));
    let e = error_of(merge_shards(&shards));
    assert_eq!(
        e,
        "c.csv: shard 2/2 of the study split 2 ways; s/trials-shard-1-of-4.csv splits it 4 ways"
    );
}

#[test]
fn shard_file_names_and_array_ranges() {
    let shard = Shard {
        index: 3,
        count: 12,
    };
    assert_eq!(shard_file_name(shard), "trials-shard-3-of-12.csv");
    assert_eq!(shard_of_file_name("trials-shard-3-of-12.csv"), Some(shard));
    for name in [
        "trials-shard-03-of-12.csv",
        "trials-shard-13-of-12.csv",
        "trials-shard-0-of-12.csv",
        "trials-shard-3-of-12.csv.tmp",
        ".trials-shard-3-of-12.csv.tmp42",
        "trials.csv",
    ] {
        assert_eq!(shard_of_file_name(name), None, "{name}");
    }
    assert_eq!(index_ranges(&[]), "");
    assert_eq!(index_ranges(&[4]), "4");
    assert_eq!(index_ranges(&[1, 2, 3, 5, 7, 8]), "1-3,5,7-8");
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).expect("write");
}

#[test]
fn a_directory_says_which_shards_it_holds() {
    let plan = plan();
    let dir = tempfile::tempdir().expect("tempdir");
    let absent = dir.path().join("not-yet");
    assert_eq!(
        shards_in_dir(&absent, &plan, Some(4)).expect("absent"),
        Vec::<u64>::new()
    );
    for k in [4, 1] {
        write(
            dir.path(),
            &shard_file_name(Shard { index: k, count: 4 }),
            &shard_text(&plan, k, 4),
        );
    }
    // Another writer's temporary file and unrelated files are not shards.
    write(dir.path(), ".trials-shard-2-of-4.csv.tmp99", "half a file");
    write(dir.path(), "notes.txt", "x");
    assert_eq!(
        shards_in_dir(dir.path(), &plan, Some(4)).expect("holds"),
        vec![1, 4]
    );
    // The merged results of the same study are welcome.
    write(dir.path(), "trials.csv", &shard_text(&plan, 1, 1));
    assert_eq!(
        shards_in_dir(dir.path(), &plan, Some(4)).expect("holds"),
        vec![1, 4]
    );
}

#[test]
fn a_directory_of_another_study_is_refused_naming_the_file() {
    let plan = plan();
    let other = StudyPlan {
        seed: 2,
        ..plan.clone()
    };
    let check = |files: &[(&str, String)], count: Option<u64>| {
        let dir = tempfile::tempdir().expect("tempdir");
        for (name, text) in files {
            write(dir.path(), name, text);
        }
        let e = error_of(shards_in_dir(dir.path(), &plan, count));
        let prefix = format!("{}/", dir.path().display());
        e.strip_prefix(&prefix).map(str::to_string).unwrap_or(e)
    };
    assert_eq!(
        check(
            &[("trials-shard-1-of-4.csv", shard_text(&other, 1, 4))],
            Some(4)
        ),
        "trials-shard-1-of-4.csv: a shard of another study: seed 2 where this study has 1; use \
         another output directory, or remove that study's files"
    );
    assert_eq!(
        check(&[("trials.csv", shard_text(&other, 1, 1))], None),
        "trials.csv: the results of another study: seed 2 where this study has 1; use another \
         output directory, or remove that study's files"
    );
    assert_eq!(
        check(
            &[("trials-shard-1-of-4.csv", shard_text(&plan, 1, 4))],
            Some(8)
        ),
        "trials-shard-1-of-4.csv: shard 1/4 of this study split 4 ways, not 8; use another \
         output directory, or remove the 4-way shards"
    );
    assert_eq!(
        check(
            &[("trials-shard-2-of-4.csv", shard_text(&plan, 3, 4))],
            Some(4)
        ),
        "trials-shard-2-of-4.csv: named for shard 2/4 but holds shard 3/4: renamed or edited"
    );
    let e = check(
        &[("trials-shard-2-of-4.csv", "not a study\n".into())],
        Some(4),
    );
    assert!(e.starts_with("trials-shard-2-of-4.csv:1: expected"), "{e}");
}

fn teleassist(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_teleassist"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const STUDY: [&str; 6] = [
    "study",
    "scenarios/door-feasibility.toml",
    "--operators",
    "1",
    "--time-limit",
    "4",
];

/// Every file under `dir` with its bytes, to see that nothing changed.
fn contents(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| {
            let path = e.expect("entry").path();
            let bytes = std::fs::read(&path).expect("read");
            (path, bytes)
        })
        .collect();
    files.sort();
    files
}

#[test]
fn plan_shards_reports_what_a_directory_holds_and_runs_nothing() {
    let plan = plan();
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().to_str().expect("utf-8 path");
    for k in [2, 3] {
        write(
            dir.path(),
            &shard_file_name(Shard { index: k, count: 4 }),
            &shard_text(&plan, k, 4),
        );
    }
    let mut args = STUDY.to_vec();
    args.extend(["--plan-shards", "4", "--out", out]);
    let (ok, stdout, stderr) = teleassist(&args);
    assert!(ok, "{stderr}");
    assert_eq!(
        stdout,
        "trials=12\nshards=4\nshard_trials=3\ntime_limit_s=4\npresent=2-3\nmissing=1,4\n"
    );
    let mut args = STUDY.to_vec();
    args.extend(["--plan-shards", "13", "--out", out]);
    let (ok, _, stderr) = teleassist(&args);
    assert!(
        !ok && stderr.contains("--plan-shards \"13\": expected 1 to 12 shards"),
        "{stderr}"
    );
}

#[test]
fn study_and_merge_refuse_a_directory_of_another_study_and_write_nothing() {
    let plan = plan();
    let other = StudyPlan {
        seed: 2,
        ..plan.clone()
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().to_str().expect("utf-8 path");
    write(
        dir.path(),
        "trials-shard-1-of-4.csv",
        &shard_text(&other, 1, 4),
    );
    let before = contents(dir.path());
    // A shard into it: refused before any trial runs.
    let mut args = STUDY.to_vec();
    args.extend(["--shard", "2/4", "--out", out]);
    let (ok, _, stderr) = teleassist(&args);
    assert!(!ok, "a shard ran into another study's directory");
    assert_eq!(
        stderr,
        format!(
            "error: {out}/trials-shard-1-of-4.csv: a shard of another study: seed 2 where this \
             study has 1; use another output directory, or remove that study's files\n"
        )
    );
    assert_eq!(contents(dir.path()), before, "nothing may be written");
    // This study's shards, merged into it: refused too.
    let shards = tempfile::tempdir().expect("tempdir");
    let mut args = vec!["merge".to_string()];
    for k in 1..=2 {
        let name = shard_file_name(Shard { index: k, count: 2 });
        write(shards.path(), &name, &shard_text(&plan, k, 2));
        args.push(shards.path().join(name).display().to_string());
    }
    args.extend(["--out".into(), out.into()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, _, stderr) = teleassist(&args);
    assert!(
        !ok && stderr.contains("a shard of another study: seed 2"),
        "{stderr}"
    );
    assert_eq!(contents(dir.path()), before, "nothing may be written");
    // A missing shard: named, and no results.
    let results = dir.path().join("merged");
    let (ok, _, stderr) = teleassist(&[
        "merge",
        args[1],
        "--out",
        results.to_str().expect("utf-8 path"),
    ]);
    assert!(!ok && stderr.contains("once each: missing 2/2"), "{stderr}");
    assert!(
        !results.exists(),
        "a failed merge wrote {}",
        results.display()
    );
}
