//! The feasibility study's harness on a small study (src/studies/feasibility): one
//! thread and two threads write the same bytes, and two shards merged equal one run. The study
//! is small so that it runs in a debug test: one operator per population, one start pose,
//! trials cut at 3 simulated seconds (the paper's protocol is the README's main command).

use teleassist::operator::{OperatorProfile, load_profile};
use teleassist::runtime::{
    FaultKind, InjectedFault, InjectedFaultKind, QP_FAILING_LIMIT_S, RunError, TrialSettings,
    TrialSetup,
};
use teleassist::sim::PlantBackend;
use teleassist::studies::feasibility::{
    Shard, StudyPlan, StudyReport, merge_shards, run_study, trials_csv,
};

use crate::support::{self, root};

fn report_files(report: &StudyReport) -> [String; 3] {
    [
        report.markdown(),
        report.trials_csv(),
        report.summary_json(),
    ]
}

/// The expert and novice profiles and a study of one operator each from the right start, seed 5.
fn one_operator_from_the_right(
    time_limit_s: f64,
    plant: PlantBackend,
) -> (Vec<OperatorProfile>, StudyPlan) {
    let profile_files = ["operators/expert.toml", "operators/novice.toml"];
    let profiles: Vec<_> = profile_files
        .iter()
        .map(|p| load_profile(&root().join(p)).expect("profile"))
        .collect();
    let plan = StudyPlan {
        scenario: "scenarios/door-feasibility.toml".into(),
        profiles: profile_files.iter().map(|p| p.to_string()).collect(),
        populations: profiles.iter().map(|p| p.name.clone()).collect(),
        operators: 1,
        seed: 5,
        starts: vec!["right".into()],
        time_limit_s,
        plant,
    };
    (profiles, plan)
}

#[test]
fn thread_count_and_shards_do_not_change_a_byte() {
    let scenario = root().join("scenarios/door-feasibility.toml");
    let setup = TrialSetup::door_assistance(&scenario, TrialSettings::default()).expect("setup");
    let (profiles, plan) = one_operator_from_the_right(3.0, PlantBackend::default());
    let run = |threads: usize, shard: Shard| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            run_study::<RunError>(
                &setup,
                &plan,
                &profiles,
                &plan.shard_keys(shard),
                false,
                &|_, _| Ok(()),
            )
        })
        .expect("study runs")
        .into_iter()
        .map(|t| t.record)
        .collect::<Vec<_>>()
    };
    let one = StudyReport::new(plan.clone(), run(1, Shard::WHOLE));
    assert_eq!(one.records.len(), 4);
    // 3 s is too short to open the door: every trial runs to its limit.
    assert!(
        one.records
            .iter()
            .all(|r| r.time_on_task_ms == 3000 && !r.completed)
    );
    let two = StudyReport::new(plan.clone(), run(2, Shard::WHOLE));
    assert_eq!(report_files(&one), report_files(&two));

    let shards: Vec<(String, String)> = [2, 1]
        .into_iter()
        .map(|k| {
            let shard = Shard { index: k, count: 2 };
            (
                format!("shard-{k}.csv"),
                trials_csv(&plan, shard, &run(2, shard)),
            )
        })
        .collect();
    let (merged_plan, merged) = merge_shards(&shards).expect("the two shards merge");
    assert_eq!(
        report_files(&StudyReport::new(merged_plan, merged)),
        report_files(&one)
    );
}

fn teleassist(args: &[&str]) -> (bool, String) {
    let out = support::teleassist(args);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_command_lines_get_one_clear_error_and_write_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("results");
    let out_arg = out.to_str().expect("utf-8 path");
    let scenario = "scenarios/door-feasibility.toml";
    for (args, expected) in [
        (
            vec!["--shard", "3/2"],
            "--shard \"3/2\": expected 1 ≤ k ≤ n, got 3/2",
        ),
        (vec!["--shard", "two"], "--shard \"two\": expected k/n"),
        (
            vec!["--operators", "0"],
            "--operators \"0\": expected 1..=1000000 operators",
        ),
        (
            vec!["--threads", "0"],
            "--threads \"0\": expected at least 1 thread",
        ),
        (
            vec!["--time-limit", "-1"],
            "--time-limit \"-1\": expected a positive number",
        ),
        (
            vec![
                "--profiles",
                "operators/expert.toml",
                "operators/expert.toml",
            ],
            "population `expert` is given twice",
        ),
        (
            vec!["--profiles", "operators/missing.toml"],
            "operators/missing.toml",
        ),
    ] {
        let mut all = vec!["study", scenario, "--out", out_arg];
        all.extend(args.iter().copied());
        let (ok, stderr) = teleassist(&all);
        assert!(!ok, "{all:?} succeeded");
        assert!(stderr.contains(expected), "{all:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
    }
    // A file that is not a shard, and a missing one.
    let bogus = dir.path().join("bogus.csv");
    std::fs::write(&bogus, "population,operator\nexpert,1\n").expect("write");
    let bogus_arg = bogus.to_str().expect("utf-8 path");
    let (ok, stderr) = teleassist(&["merge", bogus_arg, "--out", out_arg]);
    assert!(!ok && stderr.contains("bogus.csv:1: expected"), "{stderr}");
    let (ok, stderr) = teleassist(&["merge", "no-such-shard.csv", "--out", out_arg]);
    assert!(!ok && stderr.contains("no-such-shard.csv"), "{stderr}");
    assert!(!out.exists(), "nothing may be written on error");
}

/// The README's main command on a machine without a usable font: the figures' text is in the
/// built-in DejaVu Sans, and a `TELEASSIST_FONT` that names nothing is reported, not fatal.
#[test]
fn the_study_writes_every_file_without_a_system_font() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("results");
    let missing = dir.path().join("no-such-font.ttf");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_teleassist"))
        .args([
            "study",
            "scenarios/door-feasibility.toml",
            "--operators",
            "1",
        ])
        .args(["--time-limit", "0.2", "--out"])
        .arg(&out)
        .env("TELEASSIST_FONT", &missing)
        .current_dir(root())
        .output()
        .expect("the teleassist binary runs");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(
        stderr.contains("no-such-font.ttf: cannot be read")
            && stderr.contains("the figures use the built-in DejaVu Sans"),
        "{stderr}"
    );
    for file in [
        "table.md",
        "trials.csv",
        "summary.json",
        "feasibility.png",
        "feasibility.svg",
    ] {
        let path = out.join(file);
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            bytes.len() > 100,
            "{} is {} bytes",
            path.display(),
            bytes.len()
        );
    }
}

/// A trial that breaks down (forced here by [`InjectedFault`]: the plant diverging, the
/// whole-body QP failing on every tick) ends as a named outcome at the moment it broke down;
/// the study runs its other trials and reports it, on both plants.
#[test]
fn a_trial_that_breaks_down_is_a_named_outcome_and_the_study_completes() {
    let scenario = root().join("scenarios/door-feasibility.toml");
    let injected_at_s = 0.5;
    // The divergence is seen within a step or so; the failing QP once it has failed for
    // longer than the limit.
    let cases = [
        (InjectedFaultKind::Divergence, FaultKind::Diverged, 0.0..0.1),
        (
            InjectedFaultKind::QpFailure,
            FaultKind::QpFailing,
            QP_FAILING_LIMIT_S..QP_FAILING_LIMIT_S + 0.01,
        ),
    ];
    for plant in [PlantBackend::default(), PlantBackend::Rapier] {
        for (injected, expected, after_s) in cases.clone() {
            let (profiles, plan) = one_operator_from_the_right(1.5, plant);
            let broken = plan.key_at(2); // novice 1, right: both methods share the seed
            let mut settings = TrialSettings::default();
            settings.plant.backend = plant;
            settings.injected_fault = Some(InjectedFault {
                seed: plan.trial_seed(broken),
                at_s: injected_at_s,
                kind: injected,
            });
            let setup = TrialSetup::door_assistance(&scenario, settings).expect("setup");
            let trials = run_study::<RunError>(
                &setup,
                &plan,
                &profiles,
                &plan.keys(),
                false,
                &|_, _| Ok(()),
            )
            .expect("the study completes");
            assert_eq!(trials.len(), 4);
            for t in &trials {
                let fault = t.trial.outcome.fault.as_ref();
                if t.record.key.population == broken.population {
                    let fault = fault.unwrap_or_else(|| {
                        panic!("{plant}: {:?} did not break down", t.record.key)
                    });
                    assert_eq!(fault.kind, expected, "{plant}: {fault:?}");
                    assert!(
                        after_s.contains(&(fault.at_s - injected_at_s)),
                        "{plant}: {fault:?}"
                    );
                    assert_eq!(t.record.fault, Some(expected));
                    assert!(!t.record.completed && !t.record.fell);
                    assert_eq!(t.record.time_on_task_ms, (fault.at_s * 1e3).round() as u64);
                } else {
                    assert!(fault.is_none(), "{plant}: {fault:?}");
                    assert_eq!(t.record.time_on_task_ms, 1500);
                }
            }
            let report =
                StudyReport::new(plan.clone(), trials.into_iter().map(|t| t.record).collect());
            let csv = report.trials_csv();
            let column = format!(",{}\n", expected.name());
            assert_eq!(csv.matches(&column).count(), 2, "{csv}");
            assert!(
                report.markdown().contains("| novice | DC | "),
                "{}",
                report.markdown()
            );
            let novice_dc = report
                .cells
                .iter()
                .find(|c| c.population == "novice" && c.method == "DC")
                .expect("cell");
            assert_eq!(novice_dc.faults, 1);
        }
    }
}
