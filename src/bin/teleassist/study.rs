//! `teleassist study`: the feasibility study (paper Table II), whole or one shard.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use teleassist::files::write_atomically;
use teleassist::operator::Method;
use teleassist::record;
use teleassist::runtime::{TrialSetup, WallTimes};
use teleassist::sim::PlantBackend;
use teleassist::studies::feasibility::{
    MAX_OPERATORS, Shard, StudyPlan, StudyReport, StudyTrial, TimeOnTask, TrialJournal, TrialKey,
    TrialRecord, index_ranges, run_study, shard_file_name, shards_in_dir, trials_csv, write_report,
};
use teleassist::studies::operator_trial::{OperatorTrial, OperatorTrialSpec};

use crate::shared::{LiveArgs, load_profiles, parse_plant, parse_time_on_task, settings_on};
use crate::{CliError, progress};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file with a door (scenarios/door-feasibility.toml).
    scenario: PathBuf,
    /// Operator profiles, one population each.
    #[arg(long, num_args = 1.., default_values = ["operators/expert.toml", "operators/novice.toml"])]
    profiles: Vec<PathBuf>,
    /// Operators per population (the paper: 4; more for Monte Carlo statistics).
    #[arg(long, default_value_t = 4)]
    operators: u64,
    /// Study seed: every operator draw and trial seed derives from it.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: all cores); the results are the same for any count.
    #[arg(long)]
    threads: Option<usize>,
    /// Run only slice k of n (e.g. 2/8) and write its rows to OUT/trials-shard-K-of-N.csv
    /// for `teleassist merge`; an OUT holding another study's shards or results is refused.
    #[arg(long, conflicts_with = "plan_shards")]
    shard: Option<String>,
    /// Run nothing: print the plan split N ways (trials, the largest shard, the time limit) and
    /// which shards OUT already holds and which are missing, as `key=value` lines, the indices
    /// as `sbatch --array` takes them (scripts/slurm/submit.sh resubmits only the missing).
    #[arg(long, value_name = "N", conflicts_with = "record")]
    plan_shards: Option<u64>,
    /// Simulated seconds per trial (default: the scenario's limit).
    #[arg(long, allow_hyphen_values = true)]
    time_limit: Option<f64>,
    #[arg(long, default_value = "results/feasibility")]
    out: PathBuf,
    /// Record every trial as MCAP (Foxglove schemas) in this directory:
    /// POPULATION-OPERATOR-START-METHOD.mcap (about 0.43 MB per simulated second).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Physics engine: mujoco (the default of a build with the `mujoco` feature, on by default) or
    /// rapier.
    #[arg(long, default_value_t = PlantBackend::default(), value_parser = parse_plant)]
    plant: PlantBackend,
    /// How the time on task counts a trial that did not open the door: `completed` (the mean
    /// over completed trials only) or `limit` (counted as the time limit). Every table says.
    #[arg(long, default_value = "completed", value_parser = parse_time_on_task)]
    time_on_task: TimeOnTask,
    /// With `--live`, the trial to serve, as POPULATION:OPERATOR:START:METHOD (e.g.
    /// novice:2:left:dc-aa); default: the study's first trial still to run. It runs alone
    /// before the others, its row the same as without `--live`.
    #[arg(long, requires = "live", value_name = "TRIAL")]
    live_trial: Option<String>,
    #[command(flatten)]
    live: LiveArgs,
}

/// The `--live-trial` key of `plan`.
fn parse_live_trial(plan: &StudyPlan, text: &str) -> Result<TrialKey, CliError> {
    let parts: Vec<&str> = text.split(':').collect();
    let bad = |why: String| CliError::argument("--live-trial", text, why);
    let [population, operator, start, method] = parts[..] else {
        return Err(bad(
            "expected POPULATION:OPERATOR:START:METHOD, e.g. expert:1:left:dc".into(),
        ));
    };
    let operator = operator
        .parse::<u64>()
        .map_err(|_| bad("the operator is a number, e.g. expert:1:left:dc".into()))?;
    let method = Method::parse(method).ok_or_else(|| bad("the methods are dc and dc-aa".into()))?;
    plan.trial_key(population, operator, start, method)
        .map_err(|e| bad(format!("the {}s are {}", e.part, e.expected)))
}

pub fn run(args: &Args) -> Result<(), CliError> {
    if !(1..=MAX_OPERATORS).contains(&args.operators) {
        return Err(CliError::argument(
            "--operators",
            args.operators,
            format!("expected 1..={MAX_OPERATORS} operators"),
        ));
    }
    let pool = progress::pool(args.threads)?;
    let shard = args
        .shard
        .as_deref()
        .map(|s| Shard::parse(s).map_err(|e| CliError::argument("--shard", s, e)))
        .transpose()?;
    if let Some(limit) = args.time_limit.filter(|t| !(t.is_finite() && *t > 0.0)) {
        return Err(CliError::argument(
            "--time-limit",
            limit,
            "expected a positive number of seconds",
        ));
    }
    let profiles = load_profiles(&args.profiles)?;
    if shard.is_none() && args.plan_shards.is_none() {
        // The report's figure needs a font: say so now, not after the trials.
        teleassist::plot::ensure_font()?;
    }
    let started = Instant::now();
    let setup = TrialSetup::door_assistance(&args.scenario, settings_on(args.plant))?;
    let plan = StudyPlan {
        scenario: args.scenario.display().to_string(),
        profiles: args
            .profiles
            .iter()
            .map(|p| p.display().to_string())
            .collect(),
        populations: profiles.iter().map(|p| p.name.clone()).collect(),
        operators: args.operators,
        seed: args.seed,
        starts: setup.start_names(),
        time_limit_s: args
            .time_limit
            .or(setup.scenario_time_limit_s())
            .unwrap_or(f64::NAN),
        plant: args.plant,
    };
    let out = args.out.as_path();
    if let Some(count) = args.plan_shards {
        return print_shard_plan(&plan, count, out);
    }
    if let Some(shard) = shard {
        // A directory holding another study's shards, or this study split another number of
        // ways, would merge into nothing: refuse before running anything.
        shards_in_dir(out, &plan, Some(shard.count))?;
    }
    let slice = shard.unwrap_or(Shard::WHOLE);
    let record_dir = args.record.as_deref();
    let scene_model = record_dir
        .map(|dir| {
            let failed =
                |e: &dyn std::fmt::Display| CliError::argument("--record", dir.display(), e);
            std::fs::create_dir_all(dir).map_err(|e| failed(&e))?;
            record::SceneModel::of(&setup).map_err(|e| failed(&e))
        })
        .transpose()?;
    // Before the journal is opened: a bad name leaves nothing behind.
    let live_trial = args
        .live_trial
        .as_deref()
        .map(|text| parse_live_trial(&plan, text))
        .transpose()?;
    // Opened before the first trial: an output directory that cannot be written is named now.
    let (journal, kept) = TrialJournal::open(out, &plan, slice)?;
    let journal = Arc::new(journal);
    let mut keys: Vec<TrialKey> = plan
        .shard_keys(slice)
        .into_iter()
        .filter(|key| kept.binary_search_by_key(key, |r| r.key).is_err())
        .collect();
    let total = plan.shard_len(slice);
    if !kept.is_empty() {
        eprintln!(
            "resuming {}: {} of {total} trials already run",
            journal.path().display(),
            kept.len()
        );
    }
    let bar = progress::bar(total, "trials");
    bar.set_position(kept.len() as u64);
    stop_cleanly_on_signal(&journal, &bar)?;
    let on_trial = |row: &TrialRecord, trial: &OperatorTrial| -> Result<(), CliError> {
        if let (Some(dir), Some(scene_model)) = (record_dir, scene_model.as_ref()) {
            let failed =
                |e: &dyn std::fmt::Display| CliError::argument("--record", dir.display(), e);
            let name = record::trial_file_name(
                &plan.populations[row.key.population],
                row.key.operator,
                trial.method,
                &trial.outcome,
            );
            let (bytes, _) = record::trial_mcap_bytes(scene_model, &trial.outcome, trial.method)
                .map_err(|e| failed(&e))?;
            write_atomically(&dir.join(name), &bytes).map_err(|e| failed(&e))?;
        }
        journal.append(row)?;
        bar.inc(1);
        Ok(())
    };
    // The live trial first, alone (served at the viewer's pace), then the rest in parallel.
    let mut trials = Vec::new();
    if args.live.live.is_some() {
        let key = match live_trial {
            Some(key) => key,
            None => *keys.first().ok_or_else(|| {
                CliError::argument("--live", "", "no trial is left to run in this study")
            })?,
        };
        let Some(at) = keys.iter().position(|k| *k == key) else {
            return Err(CliError::argument(
                "--live-trial",
                args.live_trial.as_deref().unwrap_or_default(),
                "not a trial this run has left to run (another shard's, or run before a resume)",
            ));
        };
        keys.remove(at);
        let spec = OperatorTrialSpec {
            record_scene: record_dir.is_some(),
            ..plan.trial_spec(&profiles, key)
        };
        // The live view prints while the bar would draw: the bar waits.
        let mut trial = bar.suspend(|| args.live.run(&setup, &spec))?;
        let record = TrialRecord::from_trial(key, &trial);
        on_trial(&record, &trial)?;
        trial.outcome.history = Vec::new();
        trial.outcome.scene = None;
        trials.push(StudyTrial { record, trial });
    }
    trials.extend(pool.install(|| {
        run_study(
            &setup,
            &plan,
            &profiles,
            &keys,
            record_dir.is_some(),
            &on_trial,
        )
    })?);
    bar.finish_and_clear();
    let mut records = kept.clone();
    records.extend(trials.iter().map(|t| t.record.clone()));
    records.sort_by_key(|r| r.key);
    let out_error = |e: &dyn std::fmt::Display| CliError::argument("--out", out.display(), e);
    let wrote = if let Some(shard) = shard {
        let path = out.join(shard_file_name(shard));
        write_atomically(&path, trials_csv(&plan, shard, &records).as_bytes())
            .map_err(|e| out_error(&e))?;
        println!(
            "shard {shard}: {} of {} trials",
            records.len(),
            plan.trial_count()
        );
        path.display().to_string()
    } else {
        let report = StudyReport::counting(plan, records, args.time_on_task);
        write_report(out, &report)?;
        print!("{}", report.table());
        format!(
            "{}/{{table.md, trials.csv, summary.json, feasibility.png, feasibility.svg}}",
            out.display()
        )
    };
    journal.remove()?;
    let mut wall = WallTimes::default();
    for t in &trials {
        wall += t.trial.outcome.profile.total();
    }
    let simulated: f64 = trials
        .iter()
        .map(|t| t.trial.outcome.figures.simulated_seconds)
        .sum();
    let share = |x: f64| 100.0 * x / wall.total_s.max(1e-9);
    let resumed = if kept.is_empty() {
        String::new()
    } else {
        format!(" ({} kept from the stopped run)", kept.len())
    };
    println!(
        "wrote {wrote}: {} trials{resumed}, {simulated:.0} simulated s in {:.1} s wall on {} threads; trial time: plant {:.0} %, control {:.0} %, assistance {:.0} %, operator {:.1} %, other {:.0} %",
        trials.len() + kept.len(),
        started.elapsed().as_secs_f64(),
        pool.current_num_threads(),
        share(wall.plant_s),
        share(wall.control_s),
        share(wall.assistance_s),
        share(wall.operator_s),
        share(wall.total_s - wall.plant_s - wall.control_s - wall.assistance_s - wall.operator_s),
    );
    Ok(())
}

/// `--plan-shards N`: the plan split N ways and what `out` holds of it, for job scripts.
fn print_shard_plan(plan: &StudyPlan, count: u64, out: &std::path::Path) -> Result<(), CliError> {
    if count == 0 || count > plan.trial_count() {
        return Err(CliError::argument(
            "--plan-shards",
            count,
            format!(
                "expected 1 to {} shards (one trial or more a shard)",
                plan.trial_count()
            ),
        ));
    }
    let present = shards_in_dir(out, plan, Some(count))?;
    let missing: Vec<u64> = (1..=count).filter(|k| !present.contains(k)).collect();
    println!("trials={}", plan.trial_count());
    println!("shards={count}");
    println!("shard_trials={}", plan.shard_len(Shard { index: 1, count }));
    println!("time_limit_s={}", plan.time_limit_s);
    println!("present={}", index_ranges(&present));
    println!("missing={}", index_ranges(&missing));
    Ok(())
}

/// SIGINT and SIGTERM (and SIGHUP) end the study without a half-written row: the handler holds
/// the journal, so no row is being written, then says how to resume and exits with 130. The
/// trials in flight are abandoned; the next run starts them again.
fn stop_cleanly_on_signal(
    journal: &Arc<TrialJournal>,
    bar: &indicatif::ProgressBar,
) -> Result<(), CliError> {
    let (journal, bar) = (Arc::clone(journal), bar.clone());
    let command: Vec<String> = std::env::args().map(|a| shell_word(&a)).collect();
    ctrlc::set_handler(move || {
        let _no_row_in_flight = journal.hold();
        bar.abandon();
        eprintln!(
            "\nstopped: {} of {} trials are kept in {}; to run the rest, give the same command again:\n  {}",
            bar.position(),
            bar.length().unwrap_or(0),
            journal.path().display(),
            command.join(" ")
        );
        std::process::exit(130);
    })
    .map_err(|e| CliError::argument("signal handler", "SIGINT", e))
}

/// `word` as a POSIX shell reads it back: bare when it is plain, else single-quoted.
fn shell_word(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_./=:,+@%".contains(&b));
    if plain {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}
