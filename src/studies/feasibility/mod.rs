//! The feasibility study (paper §IV-C, Table II; DESIGN §8): operators of each population do
//! the door by direct control (DC) and with the assistive autonomy (DC-AA) from every start
//! pose of the scenario, within its time limit (`teleassist study`).
//!
//! **Trials and seeds.** A study is its [`StudyPlan`]. Its trials are every (population,
//! operator 1..=N, start pose, method), in that order. Operator `i` of a population is the
//! profile's draw with seed `derive_seed(seed, [h, i])`, `h` a hash of the population's name:
//! the same person in all of its trials. A trial's seed (perception noise, the operator's
//! misjudgement, motor noise and times) is `derive_seed(seed, [h, i, start + 1])`, the same for
//! both methods: the comparison of DC with DC-AA is paired, trial for trial, with common random
//! numbers (DESIGN §4 lists the method among the seed's labels; leaving it out removes noise
//! from the comparison and nothing else). Each trial starts from a fresh operator state: the
//! paper's people carried practice from trial to trial, ours do not.
//!
//! **Scale-out.** `--shard k/n` runs the trials whose index `j` (0-based, in plan order) has
//! `j mod n = k − 1` and writes their rows with the plan as a CSV header ([`trials_csv`],
//! `shards.rs`); [`merge_shards`] checks that the shards are one plan's `1/n … n/n` and each holds exactly its
//! trials, and [`StudyReport`] (`report.rs`) renders the merged rows into the same bytes as one run. One run
//! goes through the same rows (times kept in whole milliseconds), so the two cannot drift.
//!
//! **Resume.** A run journals each trial's row as it finishes (`journal.rs`, [`TrialJournal`]);
//! a run started where a stopped run of the same plan and shard left its journal runs only the
//! trials missing from it, and writes the bytes one uninterrupted run does.
//!
//! **Statistics** ([`crate::studies::statistics`]): per population and method, the mean (SD) over
//! operators of each operator's completion rate, mean time on task over its completed trials,
//! and mean failed attempts, as the paper reports them; a 95 % percentile bootstrap interval of
//! each mean over operators; and a paired sign-flip permutation test of DC against DC-AA on the
//! per-operator means. Everything is seeded from the plan: same plan, same bytes.

mod journal;
mod plan;
mod report;
mod shards;

pub use journal::{TrialJournal, journal_file_name, read_journal};
pub use plan::{
    MAX_OPERATORS, PAPER_OPERATORS, PAPER_TABLE_II, Shard, StudyPlan, StudyTrial, TrialKey,
    TrialRecord, UnknownTrial, run_study,
};
pub use report::{Cell, Comparison, Measure, PaperCell, StudyReport, TimeOnTask, write_report};
pub use shards::{
    ShardError, index_ranges, merge_shards, parse_trials_csv, plan_differences, shard_file_name,
    shard_of_file_name, shards_in_dir, trials_csv, trials_csv_row,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operator::Method;
    use crate::sim::PlantBackend;

    fn plan() -> StudyPlan {
        StudyPlan {
            scenario: "s.toml".into(),
            profiles: vec!["a.toml".into(), "b.toml".into()],
            populations: vec!["expert".into(), "novice".into()],
            operators: 2,
            seed: 7,
            starts: vec!["left".into(), "right".into()],
            time_limit_s: 120.0,
            plant: PlantBackend::Rapier,
        }
    }

    fn record(
        plan: &StudyPlan,
        key: TrialKey,
        completed: bool,
        ms: u64,
        failed: usize,
    ) -> TrialRecord {
        TrialRecord {
            key,
            seed: plan.trial_seed(key),
            completed,
            time_on_task_ms: ms,
            attempts: failed + 1,
            failures: [failed, 0, 0, 0],
            fell_back_to_dc: false,
            fell: false,
            max_opening: "0.350000".into(),
            fault: None,
        }
    }

    fn records(plan: &StudyPlan) -> Vec<TrialRecord> {
        plan.keys()
            .into_iter()
            .enumerate()
            .map(|(j, k)| {
                let dc = k.method == Method::Direct;
                let ms = (if dc { 20_123 } else { 10_007 }) + j as u64;
                record(plan, k, !dc || j % 3 != 0, ms, usize::from(dc) * (j % 2))
            })
            .collect()
    }

    #[test]
    fn shards_partition_the_plan() {
        let plan = plan();
        let all = plan.keys();
        assert_eq!(all.len(), 2 * 2 * 2 * 2);
        let mut nested = Vec::new();
        for population in 0..2 {
            for operator in 1..=2 {
                for start in 0..2 {
                    for method in Method::ALL {
                        nested.push(TrialKey {
                            population,
                            operator,
                            start,
                            method,
                        });
                    }
                }
            }
        }
        assert_eq!(
            all, nested,
            "plan order: population, operator, start, method"
        );
        for n in 1..=5 {
            let mut union: Vec<TrialKey> = (1..=n)
                .flat_map(|k| plan.shard_keys(Shard { index: k, count: n }))
                .collect();
            union.sort();
            assert_eq!(union, all, "{n} shards");
        }
    }

    #[test]
    fn csv_round_trips_and_shards_merge_into_the_whole() {
        let plan = plan();
        let rows = records(&plan);
        let whole = trials_csv(&plan, Shard::WHOLE, &rows);
        let (p, shard, parsed) = parse_trials_csv("t.csv", &whole).expect("parses");
        assert_eq!((p, shard, &parsed), (plan.clone(), Shard::WHOLE, &rows));
        let shards: Vec<(String, String)> = [2, 3, 1]
            .into_iter()
            .map(|k| {
                let shard = Shard { index: k, count: 3 };
                let keys = plan.shard_keys(shard);
                let part: Vec<TrialRecord> = rows
                    .iter()
                    .filter(|r| keys.contains(&r.key))
                    .cloned()
                    .collect();
                (format!("s{k}.csv"), trials_csv(&plan, shard, &part))
            })
            .collect();
        let (merged_plan, merged) = merge_shards(&shards).expect("merges");
        let a = StudyReport::new(merged_plan, merged);
        let b = StudyReport::new(plan, rows);
        assert_eq!(a.trials_csv(), whole);
        assert_eq!(a.summary_json(), b.summary_json());
        assert_eq!(a.markdown(), b.markdown());
        // A shard missing, or given twice.
        let e = merge_shards(&shards[..2]).expect_err("incomplete");
        assert!(e.to_string().contains("expected shards 1/3 … 3/3"), "{e}");
        let twice = vec![shards[0].clone(), shards[0].clone(), shards[1].clone()];
        assert!(merge_shards(&twice).is_err());
    }

    #[test]
    fn bad_rows_are_named_by_line_and_column() {
        let plan = plan();
        let good = trials_csv(&plan, Shard::WHOLE, &records(&plan));
        let edit = |from: &str, to: &str| good.replacen(from, to, 1);
        let e = parse_trials_csv("t.csv", &edit(",yes,", ",maybe,")).expect_err("flag");
        assert!(
            e.to_string().starts_with("t.csv:13: completed \"maybe\""),
            "{e}"
        );
        let e = parse_trials_csv("t.csv", &edit("expert,1,", "expert,9,")).expect_err("operator");
        assert!(e.to_string().contains("an operator 1..=2"), "{e}");
        let e = parse_trials_csv("t.csv", &edit("# seed = 7", "# seed = x")).expect_err("seed");
        assert!(e.to_string().starts_with("t.csv:6: seed"), "{e}");
        let e = parse_trials_csv("t.csv", &edit("# plant = rapier", "# plant = bullet"))
            .expect_err("plant");
        assert!(
            e.to_string()
                .starts_with("t.csv:9: plant \"bullet\": expected rapier or mujoco"),
            "{e}"
        );
        let truncated: String = good.lines().take(13).map(|l| format!("{l}\n")).collect();
        let e = parse_trials_csv("t.csv", &truncated).expect_err("truncated");
        assert!(e.to_string().contains("incomplete or edited"), "{e}");
        assert!(parse_trials_csv("t.csv", "").is_err());
        assert!(parse_trials_csv("t.csv", "population,operator\n").is_err());
        // Numbers that parse but overflow are refused, not a panic.
        let with_row_fields = |edits: &[(usize, &str)]| {
            let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
            let mut fields: Vec<String> = lines[12].split(',').map(str::to_string).collect();
            for &(i, value) in edits {
                fields[i] = value.to_string();
            }
            lines[12] = fields.join(",");
            lines.join("\n")
        };
        let e = parse_trials_csv("t.csv", &with_row_fields(&[(6, "18446744073709552.000")]))
            .expect_err("time overflows");
        assert!(e.to_string().contains("seconds with 3 decimals"), "{e}");
        let e = parse_trials_csv("t.csv", &with_row_fields(&[(6, "+1.000")])).expect_err("sign");
        assert!(e.to_string().contains("seconds with 3 decimals"), "{e}");
        let huge = usize::MAX.to_string();
        let failures: Vec<(usize, &str)> = (9..=12).map(|i| (i, huge.as_str())).collect();
        let e =
            parse_trials_csv("t.csv", &with_row_fields(&failures)).expect_err("failures overflow");
        assert!(e.to_string().contains("the sum of the four kinds"), "{e}");
        let e = parse_trials_csv(
            "t.csv",
            &edit("# shard = 1/1", "# shard = 2/18446744073709551615"),
        )
        .expect_err("shard beyond the plan");
        assert!(e.to_string().contains("incomplete or edited"), "{e}");
        // Numbers that parse but that no trial of the plan can have.
        for (edits, expected) in [
            (vec![(6, "120.001")], "at most the time limit, 120 s"),
            (vec![(15, "-0.1")], "a finite angle ≥ 0"),
            (vec![(15, "inf")], "a finite angle ≥ 0"),
            (vec![(15, "NaN")], "a finite angle ≥ 0"),
            (vec![(7, "3")], "attempts \"3\": expected 0 or 1"),
            (
                vec![(7, "0"), (8, "1"), (9, "1")],
                "attempts \"0\": expected 1 or 2",
            ),
            (
                vec![(7, "1"), (8, &huge), (9, &huge)],
                "expected 18446744073709551615 or 18446744073709551615",
            ),
            (vec![(4, "12")], "the seed the plan gives this trial"),
        ] {
            let e = parse_trials_csv("t.csv", &with_row_fields(&edits)).expect_err(expected);
            assert!(e.to_string().starts_with("t.csv:13: "), "{e}");
            assert!(e.to_string().contains(expected), "{e}");
        }
    }

    #[test]
    fn faults_round_trip_and_files_from_before_the_fault_column_still_read() {
        let plan = plan();
        let mut rows = records(&plan);
        rows[3].fault = Some(crate::runtime::FaultKind::Diverged);
        rows[5].fault = Some(crate::runtime::FaultKind::ControllerFailed);
        let text = trials_csv(&plan, Shard::WHOLE, &rows);
        assert!(text.contains(",diverged\n") && text.contains(",controller-failed\n"));
        let (_, _, parsed) = parse_trials_csv("t.csv", &text).expect("parses");
        assert_eq!(parsed, rows);
        let e = parse_trials_csv("t.csv", &text.replacen(",diverged\n", ",exploded\n", 1))
            .expect_err("an unknown fault");
        assert!(
            e.to_string().contains(
                "fault \"exploded\": expected none, diverged, controller-failed, qp-failing"
            ),
            "{e}"
        );
        // The layout before the column: the same rows, none of them faulted.
        let clean = records(&plan);
        let old: String = trials_csv(&plan, Shard::WHOLE, &clean)
            .lines()
            .map(|l| {
                let l = l.strip_suffix(",fault").unwrap_or(l);
                format!("{}\n", l.strip_suffix(",none").unwrap_or(l))
            })
            .collect();
        assert!(!old.contains("none"));
        let (_, _, parsed) = parse_trials_csv("old.csv", &old).expect("the old layout parses");
        assert_eq!(parsed, clean);
        let mixed = old.replacen(",0.350000\n", ",0.350000,none\n", 1);
        let e = parse_trials_csv("t.csv", &mixed).expect_err("a row of the other layout");
        assert!(
            e.to_string().contains("expected 16 fields, found 17"),
            "{e}"
        );
    }

    #[test]
    fn index_of_inverts_key_at() {
        let plan = plan();
        for (j, key) in plan.keys().into_iter().enumerate() {
            assert_eq!(plan.index_of(key), Some(j as u64));
        }
        let outside = TrialKey {
            operator: 3,
            ..plan.key_at(0)
        };
        assert_eq!(plan.index_of(outside), None);
    }

    #[test]
    fn cells_aggregate_over_operators_and_compare_paired() {
        let plan = plan();
        let rows = records(&plan);
        let report = StudyReport::new(plan, rows);
        assert_eq!(report.cells.len(), 4);
        let dc = &report.cells[0];
        assert_eq!((dc.population.as_str(), dc.method), ("expert", "DC"));
        assert_eq!(dc.trials, 4);
        assert_eq!(dc.completion_percent.operators, 2);
        let aa = &report.cells[1];
        assert_eq!(aa.completion_percent.mean, Some(100.0));
        assert_eq!(aa.completion_percent.sd, Some(0.0));
        assert_eq!(aa.completion_percent.ci95, Some([100.0, 100.0]));
        assert!(aa.paper.is_some());
        let time = report
            .comparisons
            .iter()
            .find(|c| c.population == "expert" && c.measure == "time_on_task_s")
            .expect("time comparison");
        assert!(time.dcaa_better && time.mean_difference.expect("pairs") < -10.0);
        // Two operators: 4 sign patterns, both differences negative ⇒ p = 2/4.
        assert_eq!(time.p_value, Some(0.5));
    }

    /// Each operator's time over all its trials, one not completed counted as the limit; the
    /// other measures are the same; both tables say which.
    #[test]
    fn a_trial_not_completed_counts_as_the_limit_when_asked() {
        let plan = plan();
        let rows = records(&plan);
        let limit_s = plan.time_limit_s;
        let completed = StudyReport::new(plan.clone(), rows.clone());
        let limit = StudyReport::counting(plan.clone(), rows.clone(), TimeOnTask::Limit);
        for (cell, (c, l)) in completed.cells.iter().zip(&limit.cells).enumerate() {
            let key = |r: &&TrialRecord| {
                let p = cell / 2;
                r.key.population == p && r.key.method == Method::ALL[cell % 2]
            };
            // Each operator's mean, then the mean over operators.
            let per_operator = |counted: &dyn Fn(&TrialRecord) -> Option<f64>| {
                let means: Vec<f64> = (1..=plan.operators)
                    .filter_map(|o| {
                        let v: Vec<f64> = rows
                            .iter()
                            .filter(key)
                            .filter(|r| r.key.operator == o)
                            .filter_map(counted)
                            .collect();
                        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
                    })
                    .collect();
                means.iter().sum::<f64>() / means.len() as f64
            };
            let done = per_operator(&|r| r.completed.then(|| r.time_on_task_s()));
            let all = per_operator(&|r| {
                Some(if r.completed {
                    r.time_on_task_s()
                } else {
                    limit_s
                })
            });
            assert!(
                (c.time_on_task_s.mean.unwrap() - done).abs() < 1e-9,
                "cell {cell}"
            );
            assert!(
                (l.time_on_task_s.mean.unwrap() - all).abs() < 1e-9,
                "cell {cell}"
            );
            assert_eq!(
                c.completion_percent.mean, l.completion_percent.mean,
                "cell {cell}"
            );
            assert_eq!(c.failed_attempts.mean, l.failed_attempts.mean);
        }
        // Some DC trials were not completed, so the limit raises their time.
        let dc = |r: &StudyReport| r.cells[0].time_on_task_s.mean.unwrap();
        assert!(dc(&limit) > dc(&completed) + 10.0);
        assert!(
            completed
                .markdown()
                .contains("time on task over completed trials")
        );
        assert!(
            limit
                .markdown()
                .contains("one not completed counted as the 120 s limit")
        );
        assert!(limit.markdown().contains("--time-on-task limit"));
    }
}
