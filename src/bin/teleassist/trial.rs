//! `teleassist trial`: one run, printed: a scripted run of the control chain (`--script`), the
//! ground-truth door opening (`--scenario --start`), the assisted opening by the scripted
//! operator (`--assisted`), or a synthetic operator's measured trial (`--operator`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::ValueEnum;
use teleassist::files::write_atomically;
use teleassist::operator::{Method, Script, load_profile};
use teleassist::record;
use teleassist::robot::nadia_urdf_path;
use teleassist::runtime::TrialSetup;
use teleassist::sim::PlantBackend;
use teleassist::studies::assist_sweep::{AssistedRunOptions, assisted_run};
use teleassist::studies::door_opening::{DoorRunOptions, run_door_opening};
use teleassist::studies::feasibility::{TrialRecord, parse_trials_csv, trials_csv_row};
use teleassist::studies::operator_trial::{OperatorTrial, OperatorTrialSpec, operator_trial_spec};
use teleassist::studies::profile::profile_table;
use teleassist::studies::scripted::{ScriptOptions, run_script};
use teleassist::training::DoorTask;

use crate::CliError;
use crate::shared::{LiveArgs, load_profiles, parse_plant, settings_on};

#[derive(clap::Args)]
pub struct Args {
    /// stand, reach, reach-both, push or punch.
    #[arg(
        long,
        required_unless_present_any = ["scenario", "from_study"],
        conflicts_with_all = ["scenario", "from_study"]
    )]
    script: Option<Script>,
    /// Simulated seconds (default: the script's own; for a door run, its 30 s limit; a study's
    /// trial keeps its plan's limit).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "from_study")]
    duration: Option<f64>,
    /// Scenario file whose first door to open.
    #[arg(long, requires = "start", conflicts_with = "from_study")]
    scenario: Option<PathBuf>,
    /// Start pose of the scenario to open the door from (e.g. left, centre, right).
    #[arg(long)]
    start: Option<String>,
    /// Rerun one trial of a study as the study ran it — the scenario, profiles, seed, time
    /// limit and plant of its plan, from the header of this `trials.csv` (or shard) — to look
    /// at it with `--history`, `--record` or `--profile`; the trial is `--population`,
    /// `--operator-index`, `--start` and `--method`, and the rerun is checked against the
    /// study's row.
    #[arg(long, value_name = "TRIALS_CSV", requires_all = ["population", "start"])]
    from_study: Option<PathBuf>,
    /// With `--from-study`: the population (profile name) of the trial.
    #[arg(long, requires = "from_study")]
    population: Option<String>,
    /// Open the door through the assistance (recognition, preview, joystick, template),
    /// driven by a scripted operator, with the scenario's perception noise.
    #[arg(long, requires = "scenario")]
    assisted: bool,
    /// The scripted operator's intended task: open-lever or push-leaf.
    #[arg(long, requires = "assisted", default_value = "open-lever")]
    task: TaskArg,
    /// Seed of the perception noise and the operator's draws.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A synthetic operator of this profile (operators/*.toml) does the trial, by
    /// `--method`: completion, time on task and failed attempts by kind.
    #[arg(long, requires = "scenario", conflicts_with = "assisted")]
    operator: Option<PathBuf>,
    /// Which operator of the profile's population, as numbered by `operator-sweep` (sets
    /// its draw and the trial's seed; `--seed` is not used), or by the study with
    /// `--from-study`.
    /// Default 1.
    #[arg(long)]
    operator_index: Option<u64>,
    /// dc (direct control) or dc-aa (with the assistive autonomy): how the operator works.
    /// Default dc.
    #[arg(long)]
    method: Option<MethodArg>,
    /// Write the operator trial's time history (50 Hz) to this CSV file: the hand, its
    /// targets and the palm, the door, and the balance (CoM and centre of pressure against
    /// the support polygon, the feet's force, the external wrench besides the feet).
    #[arg(long)]
    history: Option<PathBuf>,
    /// Record the operator trial as MCAP (Foxglove schemas) into this directory:
    /// DIR/<profile>-<operator>-<start>-<method>.mcap, and beside it a .summary.json of
    /// its channels and message counts.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    #[command(flatten)]
    live: LiveArgs,
    /// After the operator trial, print where its wall time went: each part of the loop in
    /// wall ms per simulated s, hand free and holding the handle, and the WBC tick's
    /// percentiles.
    #[arg(long)]
    profile: bool,
    /// Physics engine: mujoco (the default of a build with the `mujoco` feature, on by default) or
    /// rapier (a study's trial runs on its plan's).
    #[arg(
        long,
        default_value_t = PlantBackend::default(),
        value_parser = parse_plant,
        conflicts_with = "from_study"
    )]
    plant: PlantBackend,
}

impl Args {
    fn operator_index(&self) -> u64 {
        self.operator_index.unwrap_or(1)
    }

    fn method(&self) -> MethodArg {
        self.method.unwrap_or(MethodArg::Dc)
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum MethodArg {
    Dc,
    DcAa,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Dc => Method::Direct,
            MethodArg::DcAa => Method::Assisted,
        }
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum TaskArg {
    OpenLever,
    PushLeaf,
}

impl From<TaskArg> for DoorTask {
    fn from(t: TaskArg) -> DoorTask {
        match t {
            TaskArg::OpenLever => DoorTask::OpenLever,
            TaskArg::PushLeaf => DoorTask::PushLeaf,
        }
    }
}

pub fn run(args: &Args) -> Result<(), CliError> {
    if args.operator.is_none() && args.from_study.is_none() {
        // What only an operator's trial keeps.
        for (given, option) in [
            (args.history.is_some(), "--history"),
            (args.record.is_some(), "--record"),
            (args.profile, "--profile"),
            (args.live.live.is_some(), "--live"),
            (args.operator_index.is_some(), "--operator-index"),
            (args.method.is_some(), "--method"),
        ] {
            if given {
                return Err(CliError::argument(
                    option,
                    "",
                    "only an operator's trial has it: give --operator or --from-study",
                ));
            }
        }
    }
    if let Some(trials_csv) = &args.from_study {
        return from_study(trials_csv, args);
    }
    match (args.script, &args.scenario, &args.start) {
        (Some(script), _, _) => scripted(script, args),
        (None, Some(scenario), Some(start)) => match &args.operator {
            Some(profile) => operator(scenario, start, profile, args),
            None if args.assisted => assisted(scenario, start, args),
            None => door(scenario, start, args),
        },
        _ => Err(CliError::argument(
            "--script",
            "",
            "give --script NAME or --scenario FILE --start NAME",
        )),
    }
}

fn scripted(script: Script, args: &Args) -> Result<(), CliError> {
    let mut options = ScriptOptions {
        duration: args.duration,
        ..ScriptOptions::default()
    };
    options.plant.backend = args.plant;
    let figures = run_script(script, &nadia_urdf_path(), &options)?;
    print!("{}", figures.render());
    Ok(())
}

fn door(scenario: &Path, start: &str, args: &Args) -> Result<(), CliError> {
    let mut options = DoorRunOptions {
        settings: settings_on(args.plant),
        ..DoorRunOptions::default()
    };
    if let Some(limit) = args.duration {
        options.time_limit_s = limit;
    }
    let figures = run_door_opening(scenario, start, &options)?;
    print!("{}", figures.render());
    Ok(())
}

fn assisted(scenario: &Path, start: &str, args: &Args) -> Result<(), CliError> {
    let mut options = AssistedRunOptions::default();
    if let Some(limit) = args.duration {
        options.time_limit_s = limit;
    }
    let setup = TrialSetup::door_assistance(scenario, settings_on(args.plant))?;
    let figures = assisted_run(&setup, &options, start, args.task.into(), args.seed, false)?;
    print!("{}", figures.render());
    Ok(())
}

fn operator(scenario: &Path, start: &str, profile: &Path, args: &Args) -> Result<(), CliError> {
    let profile = load_profile(profile)?;
    let setup = TrialSetup::door_assistance(scenario, settings_on(args.plant))?;
    let spec = OperatorTrialSpec {
        time_limit_s: args.duration,
        record_history: args.history.is_some(),
        record_scene: args.record.is_some(),
        record_tick_times: args.profile,
        ..operator_trial_spec(&profile, args.operator_index(), start, args.method().into())
    };
    let trial = args.live.run(&setup, &spec)?;
    report_operator_trial(&setup, &profile.name, &trial, args)
}

/// Reruns the study trial `args` names (see `Args::from_study`) and checks it against its row.
fn from_study(trials_csv: &Path, args: &Args) -> Result<(), CliError> {
    let option = |value: &dyn std::fmt::Display, reason: String| {
        CliError::argument("--from-study", value, reason)
    };
    let name = trials_csv.display().to_string();
    let text = std::fs::read_to_string(trials_csv).map_err(|e| option(&name, e.to_string()))?;
    let (plan, _, rows) = parse_trials_csv(&name, &text)?;
    let population = args.population.as_deref().unwrap_or_default();
    let start = args.start.as_deref().unwrap_or_default();
    let key = plan
        .trial_key(
            population,
            args.operator_index(),
            start,
            args.method().into(),
        )
        .map_err(|e| {
            let (option, value) = match e.part {
                "population" => ("--population", population.to_string()),
                "start" => ("--start", start.to_string()),
                _ => ("--operator-index", args.operator_index().to_string()),
            };
            CliError::argument(
                option,
                value,
                format!("{name} has the {}s {}", e.part, e.expected),
            )
        })?;
    let row = rows.iter().find(|r| r.key == key).ok_or_else(|| {
        CliError::argument(
            "--operator-index",
            args.operator_index(),
            format!(
                "{name} has no such trial (operators 1..={}, or not in this shard)",
                plan.operators
            ),
        )
    })?;
    let profile_paths: Vec<PathBuf> = plan.profiles.iter().map(PathBuf::from).collect();
    let profiles = load_profiles(&profile_paths)?;
    let setup = TrialSetup::door_assistance(Path::new(&plan.scenario), settings_on(plan.plant))?;
    let spec = OperatorTrialSpec {
        record_history: args.history.is_some(),
        record_scene: args.record.is_some(),
        record_tick_times: args.profile,
        ..plan.trial_spec(&profiles, key)
    };
    let trial = args.live.run(&setup, &spec)?;
    println!(
        "study trial                 {population} #{} from {start}, {} ({} plant, seed {})",
        key.operator,
        key.method.name(),
        plan.plant,
        spec.seed
    );
    let rerun = TrialRecord::from_trial(key, &trial);
    if rerun == *row {
        println!("study row                   the same as the rerun");
    } else {
        println!(
            "study row                   DIFFERS from the rerun (another build, or a \
             changed scenario or profile):\n  study {}  rerun {}",
            trials_csv_row(&plan, row).trim_end(),
            trials_csv_row(&plan, &rerun).trim_end()
        );
    }
    report_operator_trial(&setup, population, &trial, args)
}

/// Prints an operator's trial and writes what `args` asks to keep of it.
fn report_operator_trial(
    setup: &TrialSetup,
    population: &str,
    trial: &OperatorTrial,
    args: &Args,
) -> Result<(), CliError> {
    if let Some(path) = &args.history {
        write_atomically(path, trial.outcome.history_csv().as_bytes())
            .map_err(|e| CliError::argument("--history", path.display(), e))?;
    }
    println!(
        "operator                    `{}` #{}",
        population,
        args.operator_index()
    );
    print!("{}", trial.render());
    if args.profile {
        print!(
            "\n{}",
            profile_table(
                &trial.outcome.profile,
                &trial.outcome.figures.wbc_tick_seconds
            )
        );
    }
    if let Some(dir) = &args.record {
        let record_error =
            |e: &dyn std::fmt::Display| CliError::argument("--record", dir.display(), e);
        std::fs::create_dir_all(dir).map_err(|e| record_error(&e))?;
        let path = dir.join(record::trial_file_name(
            population,
            args.operator_index(),
            trial.method,
            &trial.outcome,
        ));
        let wall = Instant::now();
        let summary = record::write_trial_mcap(&path, setup, &trial.outcome, trial.method)
            .map_err(|e| record_error(&e))?;
        let seconds = wall.elapsed().as_secs_f64();
        let json = serde_json::to_string_pretty(&summary).map_err(|e| record_error(&e))? + "\n";
        write_atomically(&path.with_extension("summary.json"), json.as_bytes())?;
        println!(
            "recorded                    {} ({} bytes, {} messages, written in {:.3} s)",
            path.display(),
            summary.bytes,
            summary.messages,
            seconds
        );
    }
    Ok(())
}
