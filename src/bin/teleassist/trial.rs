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
use teleassist::studies::operator_trial::{
    OperatorTrialSpec, operator_trial_spec, run_operator_trial,
};
use teleassist::studies::profile::profile_table;
use teleassist::studies::scripted::{ScriptOptions, run_script};
use teleassist::training::DoorTask;

use crate::CliError;
use crate::shared::{parse_plant, settings_on};

#[derive(clap::Args)]
pub struct Args {
    /// stand, reach, reach-both, push or punch.
    #[arg(
        long,
        required_unless_present = "scenario",
        conflicts_with = "scenario"
    )]
    script: Option<Script>,
    /// Simulated seconds (default: the script's own; for a door run, its 30 s limit).
    #[arg(long, allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Scenario file whose first door to open.
    #[arg(long, requires = "start")]
    scenario: Option<PathBuf>,
    /// Start pose of the scenario to open the door from (e.g. left, centre, right).
    #[arg(long, requires = "scenario")]
    start: Option<String>,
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
    /// its draw and the trial's seed; `--seed` is not used).
    #[arg(long, requires = "operator", default_value_t = 1)]
    operator_index: u64,
    /// dc (direct control) or dc-aa (with the assistive autonomy).
    #[arg(long, requires = "operator", default_value = "dc")]
    method: MethodArg,
    /// Write the operator trial's time history (50 Hz) to this CSV file.
    #[arg(long, requires = "operator")]
    history: Option<PathBuf>,
    /// Record the operator trial as MCAP (Foxglove schemas) into this directory:
    /// DIR/<profile>-<operator>-<start>-<method>.mcap, and beside it a .summary.json of
    /// its channels and message counts.
    #[arg(long, requires = "operator", value_name = "DIR")]
    record: Option<PathBuf>,
    /// After the operator trial, print where its wall time went: each part of the loop in
    /// wall ms per simulated s, hand free and holding the handle, and the WBC tick's
    /// percentiles.
    #[arg(long, requires = "operator")]
    profile: bool,
    /// Physics engine: mujoco (the default of a build with the `mujoco` feature, on by default) or
    /// rapier.
    #[arg(long, default_value_t = PlantBackend::default(), value_parser = parse_plant)]
    plant: PlantBackend,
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
        ..operator_trial_spec(&profile, args.operator_index, start, args.method.into())
    };
    let trial = run_operator_trial(&setup, &spec)?;
    if let Some(path) = &args.history {
        write_atomically(path, trial.outcome.history_csv().as_bytes())
            .map_err(|e| CliError::argument("--history", path.display(), e))?;
    }
    println!(
        "operator                    `{}` #{}",
        profile.name, args.operator_index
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
            &profile.name,
            args.operator_index,
            trial.method,
            &trial.outcome,
        ));
        let wall = Instant::now();
        let summary = record::write_trial_mcap(&path, &setup, &trial.outcome, trial.method)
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
