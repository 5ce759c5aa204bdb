//! A stopped study loses nothing (src/studies/feasibility/journal.rs): the `teleassist study`
//! binary killed with SIGKILL at random moments and started again writes the bytes of an
//! uninterrupted run; SIGINT leaves a valid journal and exits non-zero with the command that
//! resumes; a journal of another plan, or one edited, and an output directory that cannot be
//! written are refused before anything runs.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use teleassist::studies::feasibility::{
    Shard, StudyPlan, TrialRecord, journal_file_name, read_journal,
};

use crate::support::feasibility_setup::cli_plan;
use crate::support::root;

const RESULTS: [&str; 5] = [
    "table.md",
    "trials.csv",
    "summary.json",
    "feasibility.png",
    "feasibility.svg",
];

/// 12 trials of 2 simulated s: long enough to stop in the middle, short for a debug build.
fn study(out: &Path, threads: &str) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_teleassist"));
    command
        .args([
            "study",
            "scenarios/door-feasibility.toml",
            "--operators",
            "1",
        ])
        .args(["--time-limit", "2", "--threads", threads, "--out"])
        .arg(out)
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    command
}

/// The plan `study` runs, as its files state it.
fn plan() -> StudyPlan {
    cli_plan(1, 2.0)
}

fn journal(out: &Path) -> PathBuf {
    out.join(journal_file_name(Shard::WHOLE))
}

/// The journal's rows, checked as a resumed run checks them; none when there is no journal.
fn journal_rows(out: &Path) -> Vec<TrialRecord> {
    let path = journal(out);
    match std::fs::read_to_string(&path) {
        Ok(text) => read_journal(&path.display().to_string(), &text, &plan(), Shard::WHOLE)
            .unwrap_or_else(|e| panic!("a stopped run left a journal that does not read: {e}")),
        Err(_) => Vec::new(),
    }
}

fn wait_with_stderr(child: Child) -> (std::process::ExitStatus, String) {
    let out = child.wait_with_output().expect("the study is waited for");
    (
        out.status,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn assert_same_results(a: &Path, b: &Path) {
    for file in RESULTS {
        let read = |dir: &Path| {
            std::fs::read(dir.join(file))
                .unwrap_or_else(|e| panic!("{}/{file}: {e}", dir.display()))
        };
        assert!(
            read(a) == read(b),
            "{file} differs from the uninterrupted run's"
        );
    }
}

#[test]
fn a_study_killed_at_random_moments_resumes_to_the_bytes_of_one_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let whole = dir.path().join("whole");
    let started = Instant::now();
    let (status, stderr) = wait_with_stderr(study(&whole, "2").spawn().expect("spawns"));
    assert!(status.success(), "{stderr}");
    let one_run = started.elapsed();
    assert!(
        !journal(&whole).exists(),
        "a finished study removes its journal"
    );

    let stopped = dir.path().join("stopped");
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let mut kept_between = Vec::new();
    for _ in 0..4 {
        let mut child = study(&stopped, "1").spawn().expect("spawns");
        std::thread::sleep(one_run.mul_f64(rng.random_range(0.2..0.7)));
        if child.try_wait().expect("polls").is_some() {
            break;
        }
        child.kill().expect("SIGKILL");
        child.wait().expect("reaped");
        kept_between.push(journal_rows(&stopped).len());
    }
    let (status, stderr) = wait_with_stderr(study(&stopped, "1").spawn().expect("spawns"));
    assert!(status.success(), "{stderr}");
    assert!(
        kept_between.iter().any(|&k| (1..12).contains(&k)),
        "no kill fell between two trials (trials kept after each: {kept_between:?})"
    );
    assert!(
        kept_between.windows(2).all(|w| w[0] <= w[1]),
        "{kept_between:?}"
    );
    assert_same_results(&whole, &stopped);
    assert!(!journal(&stopped).exists());
}

#[test]
fn sigint_keeps_the_finished_trials_and_names_the_resume_command() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("results");
    let child = study(&out, "1").spawn().expect("spawns");
    let deadline = Instant::now() + Duration::from_secs(120);
    while journal_rows(&out).is_empty() {
        assert!(Instant::now() < deadline, "no trial finished in 120 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    let sent = Command::new("kill").args(["-INT", &pid]).status();
    assert!(sent.expect("kill runs").success());
    let (status, stderr) = wait_with_stderr(child);
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("trials are kept in") && stderr.contains("give the same command again"),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("--out {}", out.display())),
        "{stderr}"
    );
    let kept = journal_rows(&out).len();
    assert!((1..12).contains(&kept), "{kept} trials kept");
    assert!(
        !out.join("trials.csv").exists(),
        "no results from a stopped study"
    );

    // Resumed, it says so and finishes.
    let (status, stderr) = wait_with_stderr(study(&out, "2").spawn().expect("spawns"));
    assert!(status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("{kept} of 12 trials already run")),
        "{stderr}"
    );
    assert!(out.join("trials.csv").exists() && !journal(&out).exists());
}

#[test]
fn a_journal_of_another_plan_or_edited_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("results");
    std::fs::create_dir_all(&out).expect("mkdir");
    let plan = plan();
    let key = plan.key_at(3);
    let row = TrialRecord {
        key,
        seed: plan.trial_seed(key),
        completed: false,
        time_on_task_ms: 2_000,
        attempts: 0,
        failures: [0; 4],
        fell_back_to_dc: false,
        fell: false,
        max_opening: "0.000000".into(),
        fault: None,
    };
    let text = teleassist::studies::feasibility::trials_csv(&plan, Shard::WHOLE, &[row]);
    let other_seed = text.replace("# seed = 1\n", "# seed = 2\n");
    let twice = format!("{text}{}", text.lines().last().expect("a row"));
    let twice = format!("{twice}\n");
    for (journal_text, expected) in [
        (
            other_seed.as_str(),
            "a stopped run of another study: seed 2 where this study has 1",
        ),
        (twice.as_str(), ":13: a trial given twice"),
    ] {
        std::fs::write(journal(&out), journal_text).expect("write");
        let (status, stderr) = wait_with_stderr(study(&out, "1").spawn().expect("spawns"));
        assert!(!status.success());
        assert!(stderr.contains(expected), "{stderr}");
        assert_eq!(
            std::fs::read_to_string(journal(&out)).expect("kept"),
            journal_text,
            "a refused journal is left as it was"
        );
        assert!(!out.join("trials.csv").exists());
    }
    // An output directory that cannot be made is named before any trial runs.
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a directory").expect("write");
    let unwritable = file.join("results");
    let (status, stderr) = wait_with_stderr(study(&unwritable, "1").spawn().expect("spawns"));
    assert!(!status.success());
    assert!(
        stderr.contains(&format!(
            "{}: cannot create the output directory",
            unwritable.display()
        )),
        "{stderr}"
    );
    // A torn last row (the kill came while it was written) is dropped, the trial run again.
    let torn = format!("{text}{}", &text.lines().last().expect("a row")[..20]);
    let rows = read_journal("j.csv", &torn, &plan, Shard::WHOLE).expect("reads");
    assert_eq!(rows.len(), 1);
}
