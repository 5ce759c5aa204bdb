//! The `teleassist` command line.
//!
//! Errors are printed as one line naming the file, option or field, with a non-zero exit
//! status; nothing is written when a command fails.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::{DMatrix, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use teleassist::operator::{Method, ProfileError, load_profile};
use teleassist::promp::condition::DEFAULT_VIA_POINT_VARIANCE;
use teleassist::promp::evaluation::{
    LeaveOneOutOptions, added_variance_sweep, leave_one_out, mean_errors, render_markdown,
    render_sweep_markdown,
};
use teleassist::promp::io::{
    DemoLayout, SavedModel, load_model, read_demonstrations, read_observations_csv, save_model,
    trajectory_csv, write_atomically,
};
use teleassist::promp::model::{DEFAULT_RIDGE, DEFAULT_SAMPLE_PERIOD, linspace_phases};
use teleassist::promp::recognize::{
    DEFAULT_AMBIGUITY_MARGIN, DEFAULT_RECOGNITION_VARIANCE, recognize_each,
};
use teleassist::promp::synthetic::{ReachSpec, reach_demonstrations};
use teleassist::promp::{
    Basis, BasisPreset, DataError, Decision, LearnOptions, MotionStartDetector, ObservedPrefix,
    PhaseAlignment, PoseProMP, ProMP, PrompError, RecognitionOptions, ValueLayout, ViaPoint,
};
use teleassist::record;
use teleassist::sim::PlantBackend;
use teleassist::study::assisted_door::{
    AssistedDoorSetup, AssistedRunError, AssistedRunOptions, render_sweep, sweep,
};
use teleassist::study::door_tasks::DoorTask;
use teleassist::study::operator_sweep::{
    operator_sweep, operator_trial_spec, render_operator_sweep,
};
use teleassist::study::scripted::nadia_urdf_path;
use teleassist::study::trial::TrialSpec;
use teleassist::study::{
    DoorRunError, DoorRunOptions, Script, TrialError, TrialOptions, run_door_opening, run_script,
};

#[derive(Parser)]
#[command(
    name = "teleassist",
    version,
    about = "Teleoperation-assistance testbed (Penco et al., RA-L 2024)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum BasisArg {
    Ihmc,
    Dfki,
}

#[derive(Subcommand)]
enum Command {
    /// Learn a ProMP from demonstration CSV files and save it as JSON.
    Train {
        /// Demonstration files, or directories whose *.csv files are all used.
        #[arg(long, num_args = 1.., required = true)]
        demos: Vec<PathBuf>,
        /// Column layout of the files: plain, pose, ihmc-left or ihmc-right.
        #[arg(long)]
        layout: DemoLayout,
        /// Output model file.
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "ihmc")]
        basis: BasisArg,
        /// Basis functions per dimension.
        #[arg(long, default_value_t = 20)]
        basis_count: usize,
        /// Seconds between samples (the files have no timestamps).
        #[arg(long, default_value_t = DEFAULT_SAMPLE_PERIOD)]
        sample_period: f64,
        /// Ridge factor λ of the weight regression.
        #[arg(long, default_value_t = DEFAULT_RIDGE)]
        ridge: f64,
        /// Fit each demonstration at its own phases instead of resampling to the mean length.
        #[arg(long)]
        own_phases: bool,
    },
    /// Condition a model on via-points and a goal; write the mean and std trajectory as CSV.
    Condition {
        model: PathBuf,
        /// "z,v1,...,vn": phase in [0,1] and values in the model's layout (pose: x,y,z,qx,qy,qz,qw).
        #[arg(long, allow_hyphen_values = true)]
        via: Vec<String>,
        /// "v1,...,vn": values at phase 1.
        #[arg(long, allow_hyphen_values = true)]
        goal: Option<String>,
        /// Observation variance per learned coordinate.
        #[arg(long, default_value_t = DEFAULT_VIA_POINT_VARIANCE)]
        via_noise: f64,
        /// Rows of the output (default: the model's mean length).
        #[arg(long)]
        samples: Option<usize>,
        /// Map via-points farther than K standard deviations onto the K-σ ellipsoid first.
        #[arg(long)]
        outlier_sigmas: Option<f64>,
        /// Add κ to the diagonal of Σ_w before conditioning (0: the learned model as is).
        #[arg(long, default_value_t = 0.0)]
        added_weight_variance: f64,
        #[arg(long)]
        out: PathBuf,
    },
    /// Recognize which model an observed prefix belongs to (paper eq. 4, likelihood, posterior).
    Recognize {
        #[arg(required = true)]
        models: Vec<PathBuf>,
        /// Observations, in the layout the models were trained from, from motion start.
        #[arg(long)]
        obs: PathBuf,
        /// Seconds between observation rows (default: the first model's sample period).
        #[arg(long)]
        obs_period: Option<f64>,
        /// Observation noise variance of the likelihood.
        #[arg(long, default_value_t = DEFAULT_RECOGNITION_VARIANCE)]
        variance: f64,
        /// Minimum log posterior ratio of the best two models for a decision.
        #[arg(long, default_value_t = DEFAULT_AMBIGUITY_MARGIN)]
        margin: f64,
        /// Speed factor of the ProMP timing.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Drop the rows before motion start (displacement > 0.04 m; pose layouts only).
        #[arg(long)]
        detect_start: bool,
    },
    /// Leave-one-out on IHMC's ReachHandle demonstrations (right hand); writes a markdown report.
    PrompRealData {
        #[arg(long, default_value = "../shared/data/ihmc-promp-demos")]
        data: PathBuf,
        #[arg(long, default_value = "results/promp-real-data.md")]
        out: PathBuf,
    },
    /// Leave-one-out on seeded synthetic door-handle reaches; writes a markdown report.
    PrompDemo {
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value = "results/promp-demo.md")]
        out: PathBuf,
    },
    /// Seeded end-to-end assisted door openings from every start pose of a scenario (issue 6):
    /// success rate, times and recognition in context, as a Markdown report.
    AssistSweep {
        scenario: PathBuf,
        /// Seeds 1..=N per start pose.
        #[arg(long, default_value_t = 100)]
        runs: u64,
        /// Worker threads (default: all cores); the report is the same for any count.
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long, default_value = "results/assisted-door.md")]
        out: PathBuf,
    },
    /// Seeded synthetic operators of each profile open the scenario's door by DC and by DC-AA;
    /// writes a report of completion, time on task and failed attempts by kind.
    OperatorSweep {
        scenario: PathBuf,
        /// Operator profiles, one population each.
        #[arg(long, num_args = 1.., default_values = ["operators/expert.toml", "operators/novice.toml"])]
        profiles: Vec<PathBuf>,
        /// Operators per population (1..=N; the first k are the same for any N ≥ k).
        #[arg(long, default_value_t = 50)]
        operators: u64,
        /// Worker threads (default: all cores); the report is the same for any count.
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long, default_value = "results/operators.md")]
        out: PathBuf,
    },
    /// The feasibility study (paper Table II; the main job): operators of each population open
    /// the scenario's door by DC and by DC-AA from every start pose; prints the table beside
    /// the paper's and writes OUT/{table.md, trials.csv, summary.json, feasibility.png, .svg}.
    /// Deterministic for a seed, whatever the thread count.
    Study {
        scenario: PathBuf,
        #[command(flatten)]
        args: StudyArgs,
    },
    /// Merge the shard files of one study (`study --shard k/n`) into its results, the same bytes
    /// as one run.
    Merge {
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        #[arg(long, default_value = "results/feasibility")]
        out: PathBuf,
    },
    /// Validate scenario files; reports every problem of each and fails if any file has one.
    Validate {
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
    },
    /// Training phase: record the demonstrator's demonstrations of the scenario's tasks (door
    /// reaches, punches) in simulation, learn their ProMPs and cache them as files under
    /// OUT/<scenario file stem>/ (deterministic: same scenario, same bytes).
    TrainTasks {
        /// Scenario file (a door, a punch target, or both).
        scenario: PathBuf,
        /// Root directory of the cached models.
        #[arg(long, default_value = "results/models")]
        out: PathBuf,
    },
    /// The punch RMS study (paper Table I) and Fig. 6: the scenario's punch ProMPs (cached by
    /// train-tasks under MODELS/<scenario stem>/, trained there first when absent), each test
    /// punch conditioned on its first third; writes OUT/table.md, tests.csv and
    /// fig6-punch.{png,svg} and prints the table.
    Punch {
        /// Scenario file with a punch target (scenarios/punch-rms.toml).
        scenario: PathBuf,
        #[arg(long, default_value = "results/punch")]
        out: PathBuf,
        /// Root directory of the cached models.
        #[arg(long, default_value = "results/models")]
        models: PathBuf,
    },
    /// Paper Figs. 4 and 5 for the scenario's door: the open-lever ProMP with its demonstrations
    /// and updates after held-out user input, and the reference of one DC-AA trial through
    /// user input, ProMP, blending and template; writes OUT/fig4-door-promp.{png,svg} and
    /// OUT/fig5-promp-at.{png,svg}.
    Figures {
        /// Scenario file with a door (scenarios/door-feasibility.toml).
        scenario: PathBuf,
        #[arg(long, default_value = "results/figures")]
        out: PathBuf,
        /// Root directory of the cached models.
        #[arg(long, default_value = "results/models")]
        models: PathBuf,
    },
    /// Run a scripted trial of the control chain (IK → whole-body QP → plant) on nadia
    /// and print its tracking and balance figures: `--script NAME`, or a door opening along
    /// the affordance template placed with the ground-truth door, `--scenario FILE --start
    /// NAME`.
    Trial {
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
        /// Physics engine: rapier, or mujoco (a build with `--features mujoco`).
        #[arg(long, default_value = "rapier", value_parser = parse_plant)]
        plant: PlantBackend,
    },
    /// Print the schemas, channels, message counts and time range of an MCAP file.
    McapInfo { file: PathBuf },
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

#[derive(Debug, thiserror::Error)]
enum CliError {
    #[error(transparent)]
    Data(#[from] DataError),
    #[error("{option} {value:?}: {reason}")]
    Argument {
        option: String,
        value: String,
        reason: String,
    },
    #[error(transparent)]
    Trial(#[from] TrialError),
    #[error(transparent)]
    DoorRun(#[from] DoorRunError),
    #[error(transparent)]
    Assisted(#[from] AssistedRunError),
    #[error(transparent)]
    Profile(#[from] ProfileError),
    #[error(transparent)]
    Training(#[from] teleassist::study::training::TrainingError),
    #[error(transparent)]
    Shard(#[from] teleassist::study::feasibility::ShardError),
    #[error(transparent)]
    Plot(#[from] teleassist::plot::PlotError),
    #[error(transparent)]
    Punch(#[from] teleassist::study::punch::PunchStudyError),
    #[error(transparent)]
    Figures(#[from] teleassist::study::figures::FiguresError),
    #[error(transparent)]
    Mcap(Box<record::McapReadError>),
    #[error("{option} {value:?}: {source}")]
    Promp {
        option: String,
        value: String,
        #[source]
        source: PrompError,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Train {
            demos,
            layout,
            out,
            basis,
            basis_count,
            sample_period,
            ridge,
            own_phases,
        } => train(
            &demos,
            layout,
            &out,
            basis,
            basis_count,
            sample_period,
            ridge,
            own_phases,
        ),
        Command::Condition {
            model,
            via,
            goal,
            via_noise,
            samples,
            outlier_sigmas,
            added_weight_variance,
            out,
        } => condition(
            &model,
            &via,
            goal.as_deref(),
            via_noise,
            samples,
            outlier_sigmas,
            added_weight_variance,
            &out,
        ),
        Command::Recognize {
            models,
            obs,
            obs_period,
            variance,
            margin,
            speed,
            detect_start,
        } => recognize(
            &models,
            &obs,
            obs_period,
            variance,
            margin,
            speed,
            detect_start,
        ),
        Command::PrompRealData { data, out } => promp_real_data(&data, &out),
        Command::PrompDemo { seed, out } => promp_demo(seed, &out),
        Command::AssistSweep {
            scenario,
            runs,
            threads,
            out,
        } => assist_sweep(&scenario, runs, threads, &out),
        Command::OperatorSweep {
            scenario,
            profiles,
            operators,
            threads,
            out,
        } => run_operator_sweep(&scenario, &profiles, operators, threads, &out),
        Command::Study { scenario, args } => run_study(&scenario, &args),
        Command::Merge { shards, out } => merge(&shards, &out),
        Command::Validate { scenarios } => return validate_scenarios(&scenarios),
        Command::McapInfo { file } => mcap_info(&file),
        Command::TrainTasks { scenario, out } => train_tasks(&scenario, &out),
        Command::Punch {
            scenario,
            out,
            models,
        } => punch(&scenario, &models, &out),
        Command::Figures {
            scenario,
            out,
            models,
        } => figures(&scenario, &models, &out),
        Command::Trial {
            script,
            duration,
            scenario,
            start,
            assisted,
            task,
            seed,
            operator,
            operator_index,
            method,
            history,
            record,
            plant,
        } => match (script, scenario, start) {
            (Some(script), _, _) => trial(script, duration, plant),
            (None, Some(scenario), Some(start)) if operator.is_some() => operator_trial(
                &scenario,
                &start,
                operator.as_deref().unwrap_or(Path::new("")),
                operator_index,
                method.into(),
                duration,
                history.as_deref(),
                record.as_deref(),
                plant,
            ),
            (None, Some(scenario), Some(start)) if assisted => {
                assisted_trial(&scenario, &start, task.into(), seed, duration, plant)
            }
            (None, Some(scenario), Some(start)) => door_trial(&scenario, &start, duration, plant),
            _ => Err(argument_error(
                "--script",
                "",
                "give --script NAME or --scenario FILE --start NAME",
            )),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn trial(script: Script, duration: Option<f64>, plant: PlantBackend) -> Result<(), CliError> {
    let mut options = TrialOptions {
        duration,
        ..TrialOptions::default()
    };
    options.plant.backend = plant;
    let figures = run_script(script, &nadia_urdf_path(), &options)?;
    print!("{}", figures.render());
    Ok(())
}

fn door_trial(
    scenario: &Path,
    start: &str,
    duration: Option<f64>,
    plant: PlantBackend,
) -> Result<(), CliError> {
    let mut options = DoorRunOptions::default();
    options.plant.backend = plant;
    if let Some(limit) = duration {
        options.time_limit_s = limit;
    }
    let figures = run_door_opening(scenario, start, &options)?;
    print!("{}", figures.render());
    Ok(())
}

fn assisted_trial(
    scenario: &Path,
    start: &str,
    task: DoorTask,
    seed: u64,
    duration: Option<f64>,
    plant: PlantBackend,
) -> Result<(), CliError> {
    let mut options = assisted_options(plant);
    if let Some(limit) = duration {
        options.time_limit_s = limit;
    }
    let setup = AssistedDoorSetup::new(scenario, options)?;
    let figures = setup.run(start, task, seed)?;
    print!("{}", figures.render());
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn operator_trial(
    scenario: &Path,
    start: &str,
    profile: &Path,
    operator_index: u64,
    method: Method,
    duration: Option<f64>,
    history: Option<&Path>,
    record: Option<&Path>,
    plant: PlantBackend,
) -> Result<(), CliError> {
    let profile = load_profile(profile)?;
    let setup = AssistedDoorSetup::new(scenario, assisted_options(plant))?;
    let spec = TrialSpec {
        time_limit_s: duration,
        record_history: history.is_some(),
        record_scene: record.is_some(),
        ..operator_trial_spec(&profile, operator_index, start, method)
    };
    let outcome = setup.run_trial(&spec)?;
    if let Some(path) = history {
        write_atomically(path, outcome.history_csv().as_bytes())
            .map_err(|e| argument_error("--history", path.display(), e))?;
    }
    println!(
        "operator                    `{}` #{operator_index}",
        profile.name
    );
    print!("{}", outcome.render());
    if let Some(dir) = record {
        let record_error = |e: &dyn std::fmt::Display| argument_error("--record", dir.display(), e);
        std::fs::create_dir_all(dir).map_err(|e| record_error(&e))?;
        let path = dir.join(record::trial_file_name(
            &profile.name,
            operator_index,
            &outcome,
        ));
        let wall = std::time::Instant::now();
        let summary =
            record::write_trial_mcap(&path, &setup, &outcome).map_err(|e| record_error(&e))?;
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

/// The assisted-run options with the plant on `backend`.
fn assisted_options(backend: PlantBackend) -> AssistedRunOptions {
    let mut options = AssistedRunOptions::default();
    options.plant.backend = backend;
    options
}

fn mcap_info(file: &Path) -> Result<(), CliError> {
    let info = record::read_mcap_info(file).map_err(|e| CliError::Mcap(Box::new(e)))?;
    print!("{}", info.render());
    Ok(())
}

fn assist_sweep(
    scenario: &Path,
    runs: u64,
    threads: Option<usize>,
    out: &Path,
) -> Result<(), CliError> {
    if runs == 0 {
        return Err(argument_error("--runs", runs, "expected at least 1 run"));
    }
    if threads == Some(0) {
        return Err(argument_error("--threads", 0, "expected at least 1 thread"));
    }
    let setup = AssistedDoorSetup::new(scenario, AssistedRunOptions::default())?;
    let starts = setup.scenario().robot.start_poses.len() as u64;
    let progress = indicatif::ProgressBar::new(2 * runs * starts);
    progress.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} (ETA {eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| argument_error("--threads", threads.unwrap_or(0), e))?;
    let rows = pool.install(|| sweep(&setup, runs, &progress))?;
    progress.finish_and_clear();
    let report = render_sweep(&scenario.display().to_string(), &rows);
    teleassist::promp::io::write_atomically(out, report.as_bytes()).map_err(|source| {
        CliError::Argument {
            option: "--out".into(),
            value: out.display().to_string(),
            reason: source.to_string(),
        }
    })?;
    print!("{report}");
    Ok(())
}

fn run_operator_sweep(
    scenario: &Path,
    profile_paths: &[PathBuf],
    operators: u64,
    threads: Option<usize>,
    out: &Path,
) -> Result<(), CliError> {
    if operators == 0 {
        return Err(argument_error(
            "--operators",
            operators,
            "expected at least 1 operator",
        ));
    }
    if threads == Some(0) {
        return Err(argument_error("--threads", 0, "expected at least 1 thread"));
    }
    let profiles = profile_paths
        .iter()
        .map(|p| load_profile(p))
        .collect::<Result<Vec<_>, _>>()?;
    let setup = AssistedDoorSetup::new(scenario, AssistedRunOptions::default())?;
    let total = profiles.len() as u64 * operators * Method::ALL.len() as u64;
    let progress = indicatif::ProgressBar::new(total);
    progress.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} trials, {elapsed} (ETA {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| argument_error("--threads", threads.unwrap_or(0), e))?;
    let trials =
        pool.install(|| operator_sweep(&setup, &profiles, operators, &Method::ALL, &progress))?;
    progress.finish_and_clear();
    let names: Vec<String> = profile_paths
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let populations: Vec<&str> = profiles.iter().map(|p| p.name.as_str()).collect();
    let report = render_operator_sweep(
        &scenario.display().to_string(),
        &names,
        &populations,
        operators,
        &trials,
    );
    teleassist::promp::io::write_atomically(out, report.as_bytes())
        .map_err(|source| argument_error("--out", out.display(), source))?;
    print!("{report}");
    Ok(())
}

/// The options of `study`.
#[derive(clap::Args)]
struct StudyArgs {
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
    /// for `teleassist merge`.
    #[arg(long)]
    shard: Option<String>,
    /// Simulated seconds per trial (default: the scenario's limit).
    #[arg(long, allow_hyphen_values = true)]
    time_limit: Option<f64>,
    #[arg(long, default_value = "results/feasibility")]
    out: PathBuf,
    /// Record every trial as MCAP (Foxglove schemas) in this directory:
    /// POPULATION-OPERATOR-START-METHOD.mcap (about 0.85 MB per simulated second).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Physics engine: rapier, or mujoco (a build with `--features mujoco`).
    #[arg(long, default_value = "rapier", value_parser = parse_plant)]
    plant: PlantBackend,
}

/// `--plant`: a backend name.
fn parse_plant(name: &str) -> Result<PlantBackend, String> {
    PlantBackend::from_name(name).ok_or_else(|| "expected rapier or mujoco".to_string())
}

/// `study`: the feasibility study (whole, or one shard).
fn run_study(scenario: &Path, args: &StudyArgs) -> Result<(), CliError> {
    let (profile_paths, operators, seed, threads, time_limit) = (
        &args.profiles,
        args.operators,
        args.seed,
        args.threads,
        args.time_limit,
    );
    let (shard, out, record) = (
        args.shard.as_deref(),
        args.out.as_path(),
        args.record.as_deref(),
    );
    use teleassist::study::feasibility::{
        MAX_OPERATORS, Shard, StudyPlan, StudyReport, TrialKey, run_study, trials_csv,
    };
    use teleassist::study::trial::{TrialOutcome, WallTimes};
    if !(1..=MAX_OPERATORS).contains(&operators) {
        return Err(argument_error(
            "--operators",
            operators,
            format!("expected 1..={MAX_OPERATORS} operators"),
        ));
    }
    if threads == Some(0) {
        return Err(argument_error("--threads", 0, "expected at least 1 thread"));
    }
    let shard = shard
        .map(|s| Shard::parse(s).map_err(|e| argument_error("--shard", s, e)))
        .transpose()?;
    if let Some(limit) = time_limit.filter(|t| !(t.is_finite() && *t > 0.0)) {
        return Err(argument_error(
            "--time-limit",
            limit,
            "expected a positive number of seconds",
        ));
    }
    let profiles = profile_paths
        .iter()
        .map(|p| load_profile(p))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, p) in profiles.iter().enumerate() {
        if profiles[..i].iter().any(|q| q.name == p.name) {
            return Err(argument_error(
                "--profiles",
                profile_paths[i].display(),
                format!("population `{}` is given twice", p.name),
            ));
        }
    }
    if shard.is_none() {
        // The report's figure needs a font: say so now, not after the trials.
        teleassist::plot::ensure_font()?;
    }
    let started = std::time::Instant::now();
    let setup = AssistedDoorSetup::new(scenario, assisted_options(args.plant))?;
    let plan = StudyPlan {
        scenario: scenario.display().to_string(),
        profiles: profile_paths
            .iter()
            .map(|p| p.display().to_string())
            .collect(),
        populations: profiles.iter().map(|p| p.name.clone()).collect(),
        operators,
        seed,
        starts: setup
            .scenario()
            .robot
            .start_poses
            .iter()
            .map(|s| s.name.clone())
            .collect(),
        time_limit_s: time_limit.unwrap_or(setup.scenario().time.limit_s),
        plant: args.plant,
    };
    let slice = shard.unwrap_or(Shard::WHOLE);
    let progress = ProgressBar::new(plan.shard_keys(slice).len() as u64);
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} (ETA {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| argument_error("--threads", threads.unwrap_or(0), e))?;
    let scene_model = record
        .map(|dir| {
            std::fs::create_dir_all(dir)
                .map_err(|e| argument_error("--record", dir.display(), e))?;
            record::SceneModel::of(&setup).map_err(|e| argument_error("--record", dir.display(), e))
        })
        .transpose()?;
    let on_trial = |key: TrialKey, outcome: &TrialOutcome| -> Result<(), CliError> {
        if let (Some(dir), Some(scene_model)) = (record, scene_model.as_ref()) {
            let name =
                record::trial_file_name(&plan.populations[key.population], key.operator, outcome);
            let (bytes, _) = record::trial_mcap_bytes(scene_model, outcome)
                .map_err(|e| argument_error("--record", dir.display(), e))?;
            write_atomically(&dir.join(name), &bytes)
                .map_err(|e| argument_error("--record", dir.display(), e))?;
        }
        progress.inc(1);
        Ok(())
    };
    let trials =
        pool.install(|| run_study(&setup, &plan, &profiles, slice, record.is_some(), &on_trial))?;
    progress.finish_and_clear();
    let records: Vec<_> = trials.iter().map(|t| t.record.clone()).collect();
    let wrote = if let Some(shard) = shard {
        let path = out.join(format!(
            "trials-shard-{}-of-{}.csv",
            shard.index, shard.count
        ));
        std::fs::create_dir_all(out).map_err(|e| argument_error("--out", out.display(), e))?;
        write_atomically(&path, trials_csv(&plan, shard, &records).as_bytes())
            .map_err(|e| argument_error("--out", out.display(), e))?;
        println!(
            "shard {shard}: {} of {} trials",
            records.len(),
            plan.keys().len()
        );
        path.display().to_string()
    } else {
        let report = StudyReport::new(plan, records);
        teleassist::study::feasibility::write_report(out, &report)?;
        print!("{}", report.table());
        format!(
            "{}/{{table.md, trials.csv, summary.json, feasibility.png, feasibility.svg}}",
            out.display()
        )
    };
    let mut wall = WallTimes::default();
    for t in &trials {
        wall += t.outcome.wall;
    }
    let simulated: f64 = trials
        .iter()
        .map(|t| t.outcome.figures.simulated_seconds)
        .sum();
    let share = |x: f64| 100.0 * x / wall.total_s.max(1e-9);
    println!(
        "wrote {wrote}: {} trials, {simulated:.0} simulated s in {:.1} s wall on {} threads; trial time: plant {:.0} %, control {:.0} %, assistance {:.0} %, operator {:.1} %, other {:.0} %",
        trials.len(),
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

/// `merge`: shard files of one study into its results.
fn merge(shards: &[PathBuf], out: &Path) -> Result<(), CliError> {
    use teleassist::study::feasibility::{StudyReport, merge_shards, write_report};
    let texts = shards
        .iter()
        .map(|p| {
            std::fs::read_to_string(p)
                .map(|t| (p.display().to_string(), t))
                .map_err(|e| argument_error("shard", p.display(), e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    teleassist::plot::ensure_font()?;
    let (plan, records) = merge_shards(&texts)?;
    let report = StudyReport::new(plan, records);
    write_report(out, &report)?;
    print!("{}", report.table());
    println!(
        "wrote {}/{{table.md, trials.csv, summary.json, feasibility.png, feasibility.svg}}: {} trials from {} shards",
        out.display(),
        report.records.len(),
        shards.len()
    );
    Ok(())
}

/// `train-tasks`: trains, then prints what it learned (counts, mean lengths) and the time.
fn train_tasks(scenario: &Path, out: &Path) -> Result<(), CliError> {
    use teleassist::study::training::{
        PUNCH_SAMPLE_PERIOD, PunchTechnique, TrainOptions, train_tasks,
    };
    let started = std::time::Instant::now();
    let spinner = ProgressBar::new_spinner();
    spinner.set_message(format!("training {}", scenario.display()));
    spinner.enable_steady_tick(std::time::Duration::from_millis(200));
    let outcome = train_tasks(scenario, out, &TrainOptions::default());
    spinner.finish_and_clear();
    let outcome = outcome?;
    let mean =
        |lengths: Vec<usize>| lengths.iter().sum::<usize>() as f64 / lengths.len().max(1) as f64;
    if let Some(door) = &outcome.door {
        for task in DoorTask::ALL {
            let lengths: Vec<usize> = door
                .demonstrations
                .iter()
                .filter(|d| d.task == task)
                .map(|d| d.palm_in_door.len())
                .collect();
            let (count, m) = (lengths.len(), mean(lengths));
            println!(
                "door {:<10} {count} demonstrations, mean {m:.1} samples ({:.2} s)",
                task.name(),
                m * teleassist::study::door_tasks::DOOR_SAMPLE_PERIOD
            );
        }
    }
    if let Some(punch) = &outcome.punch {
        for technique in PunchTechnique::ALL {
            for (split, demos) in [
                ("training", punch.training().collect::<Vec<_>>()),
                ("test", punch.tests().collect()),
            ] {
                let lengths: Vec<usize> = demos
                    .iter()
                    .filter(|d| d.technique == technique)
                    .map(|d| d.left_palm.len())
                    .collect();
                let (count, m) = (lengths.len(), mean(lengths));
                println!(
                    "punch {:<8} {count:>2} {split:<8} mean {m:.1} samples ({:.2} s)",
                    technique.name(),
                    m * PUNCH_SAMPLE_PERIOD
                );
            }
        }
    }
    for file in &outcome.files {
        println!("wrote {}", file.display());
    }
    println!("trained in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}

fn punch(scenario: &Path, models: &Path, out: &Path) -> Result<(), CliError> {
    let started = std::time::Instant::now();
    let outcome = teleassist::study::punch::run_punch(scenario, models, out)?;
    print!("{}", outcome.table);
    for file in &outcome.files {
        println!("wrote {}", file.display());
    }
    println!(
        "{} in {:.1} s",
        if outcome.cached {
            "cached models"
        } else {
            "trained models"
        },
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn figures(scenario: &Path, models: &Path, out: &Path) -> Result<(), CliError> {
    let started = std::time::Instant::now();
    let outcome = teleassist::study::figures::run_figures(scenario, models, out)?;
    let (start, completed, time) = &outcome.trial;
    println!(
        "Fig. 5 trial: DC-AA from `{start}`, {} at {time:.2} s",
        if *completed { "opened" } else { "not opened" }
    );
    for file in &outcome.files {
        println!("wrote {}", file.display());
    }
    println!("figures in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}

fn argument_error(option: &str, value: impl ToString, reason: impl ToString) -> CliError {
    CliError::Argument {
        option: option.into(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

#[allow(clippy::too_many_arguments)]
fn train(
    inputs: &[PathBuf],
    layout: DemoLayout,
    out: &Path,
    basis: BasisArg,
    basis_count: usize,
    sample_period: f64,
    ridge: f64,
    own_phases: bool,
) -> Result<(), CliError> {
    let preset = match basis {
        BasisArg::Ihmc => BasisPreset::Ihmc,
        BasisArg::Dfki => BasisPreset::Dfki,
    };
    let basis = Basis::from_preset(preset, basis_count)
        .map_err(|e| argument_error("--basis-count", basis_count, e))?;
    if !(sample_period.is_finite() && sample_period > 0.0) {
        return Err(argument_error(
            "--sample-period",
            sample_period,
            "must be positive",
        ));
    }
    if !(ridge.is_finite() && ridge >= 0.0) {
        return Err(argument_error("--ridge", ridge, "must be finite and ≥ 0"));
    }
    let demonstrations = read_demonstrations(inputs, layout)?;
    let value_layout = layout.value_layout(demonstrations[0].values.ncols());
    let options = LearnOptions {
        basis,
        ridge,
        alignment: if own_phases {
            PhaseAlignment::OwnPhases
        } else {
            PhaseAlignment::ResampleToMeanLength
        },
        sample_period,
    };
    let values: Vec<DMatrix<f64>> = demonstrations.iter().map(|d| d.values.clone()).collect();
    let learned = PoseProMP::learn(value_layout, &values, &options).map_err(|source| {
        // Name the demonstration at fault when the error says which, else the first input.
        let path = match &source {
            PrompError::DemonstrationTooShort { index, .. }
            | PrompError::DimensionMismatch { index, .. } => demonstrations[*index].path.clone(),
            _ => inputs[0].clone(),
        };
        DataError::Promp { path, source }
    })?;
    let model = learned.model;
    // Samples each weight fit sees: the mean length after resampling, else each own length.
    let fitted_samples = if own_phases {
        demonstrations
            .iter()
            .map(|d| d.values.nrows())
            .min()
            .unwrap_or(0)
    } else {
        model.promp().mean_length()
    };
    if fitted_samples < basis_count {
        eprintln!(
            "warning: weights fitted on {fitted_samples} samples with {basis_count} basis \
             functions; the ridge factor, not the data, fixes part of them"
        );
    }
    save_model(
        out,
        &SavedModel {
            demo_layout: layout,
            model: model.clone(),
        },
    )?;
    let promp = model.promp();
    println!(
        "wrote {}: {} demonstrations, layout {layout}, {} learned dimensions × {} basis functions, mean length {} samples ({:.2} s)",
        out.display(),
        demonstrations.len(),
        promp.dims(),
        promp.basis().count(),
        promp.mean_length(),
        promp.mean_duration()
    );
    Ok(())
}

fn parse_numbers(option: &str, text: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|cell| {
            let cell = cell.trim();
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(argument_error(
                    option,
                    text,
                    format!("{cell:?} is not finite"),
                )),
                Err(_) => Err(argument_error(
                    option,
                    text,
                    format!("{cell:?} is not a number"),
                )),
            }
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn condition(
    model_path: &Path,
    vias: &[String],
    goal: Option<&str>,
    via_noise: f64,
    samples: Option<usize>,
    outlier_sigmas: Option<f64>,
    added_weight_variance: f64,
    out: &Path,
) -> Result<(), CliError> {
    let saved = load_model(model_path)?;
    let model = saved
        .model
        .with_added_weight_variance(added_weight_variance)
        .map_err(|source| CliError::Promp {
            option: "--added-weight-variance".into(),
            value: added_weight_variance.to_string(),
            source,
        })?;
    let width = model.layout().value_width();
    let mut via_points: Vec<ViaPoint> = Vec::with_capacity(vias.len() + 1);
    for text in vias {
        let numbers = parse_numbers("--via", text)?;
        if numbers.len() != width + 1 {
            return Err(CliError::Promp {
                option: "--via".into(),
                value: text.clone(),
                source: PrompError::ViaPointLength {
                    index: via_points.len(),
                    expected: width,
                    got: numbers.len().saturating_sub(1),
                },
            });
        }
        let via = model
            .via_point(numbers[0], &numbers[1..], via_noise)
            .and_then(|v| {
                v.validate(via_points.len(), model.promp().dims())
                    .map(|()| v)
            })
            .map_err(|source| CliError::Promp {
                option: "--via".into(),
                value: text.clone(),
                source,
            })?;
        via_points.push(via);
    }
    if let Some(text) = goal {
        let numbers = parse_numbers("--goal", text)?;
        let via = model
            .via_point(1.0, &numbers, via_noise)
            .and_then(|v| {
                v.validate(via_points.len(), model.promp().dims())
                    .map(|()| v)
            })
            .map_err(|source| CliError::Promp {
                option: "--goal".into(),
                value: text.into(),
                source,
            })?;
        via_points.push(via);
    }
    if let Some(k) = outlier_sigmas {
        let report = model
            .promp()
            .map_outlier_via_points(&via_points, k)
            .map_err(|source| CliError::Promp {
                option: "--outlier-sigmas".into(),
                value: k.to_string(),
                source,
            })?;
        let moved = report.moved.iter().filter(|m| **m).count();
        eprintln!(
            "outlier check: {moved} of {} via-points mapped onto the {k}-σ ellipsoid",
            via_points.len()
        );
        via_points = report.via_points;
    }
    let samples = samples.unwrap_or(model.promp().mean_length());
    if samples < 2 {
        return Err(argument_error("--samples", samples, "must be at least 2"));
    }
    let posterior = model
        .condition_on_via_points(&via_points)
        .map_err(|source| DataError::Promp {
            path: model_path.to_owned(),
            source,
        })?;
    write_atomically(
        out,
        trajectory_csv(&posterior, &linspace_phases(samples)).as_bytes(),
    )?;
    println!(
        "wrote {}: {samples} samples conditioned on {} via-points",
        out.display(),
        via_points.len()
    );
    Ok(())
}

fn recognize(
    model_paths: &[PathBuf],
    obs: &Path,
    obs_period: Option<f64>,
    variance: f64,
    margin: f64,
    speed: f64,
    detect_start: bool,
) -> Result<(), CliError> {
    let saved: Vec<SavedModel> = model_paths
        .iter()
        .map(|p| load_model(p))
        .collect::<Result<_, _>>()?;
    let period = obs_period.unwrap_or(saved[0].model.promp().sample_period());
    if !(period.is_finite() && period > 0.0) {
        return Err(argument_error("--obs-period", period, "must be positive"));
    }
    let mut prefixes = Vec::with_capacity(saved.len());
    for (path, s) in model_paths.iter().zip(&saved) {
        let mut values = read_observations_csv(obs, s.demo_layout)?;
        if detect_start {
            if s.model.layout() != ValueLayout::Pose {
                return Err(argument_error(
                    "--detect-start",
                    path.display(),
                    "motion start needs a pose model",
                ));
            }
            let positions: Vec<Vector3<f64>> = (0..values.nrows())
                .map(|t| Vector3::new(values[(t, 0)], values[(t, 1)], values[(t, 2)]))
                .collect();
            let start = MotionStartDetector::default()
                .first_moving_sample(&positions, period)
                .ok_or_else(|| {
                    argument_error(
                        "--obs",
                        obs.display(),
                        "the hand never moves 0.04 m from its first position",
                    )
                })?;
            values = values.rows(start, values.nrows() - start).into_owned();
        }
        let learned = s
            .model
            .to_learned_rows(&values)
            .map_err(|source| DataError::Promp {
                path: obs.to_owned(),
                source,
            })?;
        prefixes.push(ObservedPrefix::uniform(learned, period));
    }
    let pairs: Vec<(&ProMP, &ObservedPrefix)> = saved
        .iter()
        .zip(&prefixes)
        .map(|(s, p)| (s.model.promp(), p))
        .collect();
    let options = RecognitionOptions {
        observation_variance: variance,
        ambiguity_margin: margin,
        speed,
    };
    let result = recognize_each(&pairs, &options).map_err(|source| DataError::Promp {
        path: obs.to_owned(),
        source,
    })?;
    println!(
        "{:<40} {:>14} {:>16} {:>10}",
        "model", "eq4_distance", "log_likelihood", "posterior"
    );
    for (path, score) in model_paths.iter().zip(&result.scores) {
        println!(
            "{:<40} {:>14.6} {:>16.3} {:>10.6}",
            path.display().to_string(),
            score.distance,
            score.log_likelihood,
            score.posterior
        );
    }
    println!(
        "nearest mean (eq. 4): {}",
        model_paths[result.nearest_mean].display()
    );
    match result.decision {
        Decision::Task(k) => println!("decision: {}", model_paths[k].display()),
        Decision::Ambiguous { best, runner_up } => println!(
            "decision: ambiguous ({} vs {})",
            model_paths[best].display(),
            model_paths[runner_up].display()
        ),
    }
    Ok(())
}

/// Added weight variances of the sensitivity table in the reports.
const SWEEP_KAPPAS: [f64; 5] = [0.0, 1e-6, 1e-5, 1e-4, 1e-3];

fn progress_bar(len: usize) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} folds") {
        bar.set_style(style);
    }
    bar
}

fn write_report(out: &Path, report: &str) -> Result<(), CliError> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| DataError::Io {
            path: parent.to_owned(),
            source,
        })?;
    }
    write_atomically(out, report.as_bytes())?;
    Ok(())
}

fn print_summary(out: &Path, folds: &[teleassist::promp::evaluation::FoldResult]) {
    let prior = mean_errors(folds, |f| f.prior);
    let conditioned = mean_errors(folds, |f| f.conditioned);
    println!(
        "wrote {}: {} folds; mean position RMS {:.2} cm (prior {:.2} cm), orientation RMS {:.3} rad (prior {:.3} rad)",
        out.display(),
        folds.len(),
        100.0 * conditioned.position_rms,
        100.0 * prior.position_rms,
        conditioned.orientation_rms,
        prior.orientation_rms
    );
}

fn promp_real_data(data: &Path, out: &Path) -> Result<(), CliError> {
    let dir = data.join("ReachHandle");
    if !dir.is_dir() {
        println!(
            "skipping promp-real-data: {} not found (the IHMC demonstrations live in ../shared/data)",
            dir.display()
        );
        return Ok(());
    }
    let demonstrations = read_demonstrations(std::slice::from_ref(&dir), DemoLayout::IhmcRight)?;
    let named: Vec<(String, DMatrix<f64>)> = demonstrations
        .iter()
        .map(|d| {
            let name = d.path.file_name().map_or_else(
                || d.path.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            (name, d.values.clone())
        })
        .collect();
    let options = LeaveOneOutOptions::default();
    let bar = progress_bar(named.len());
    bar.set_message("ReachHandle leave-one-out");
    let folds =
        leave_one_out(&named, &options, |_| bar.inc(1)).map_err(|source| DataError::Promp {
            path: dir.clone(),
            source,
        })?;
    bar.finish_and_clear();
    let preamble = format!(
        "IHMC ReachHandle demonstrations (right hand, handle frame; layout `ihmc-right`), {} files. \
         Leave-one-out: learn a pose ProMP (position + rotation vector around the Karcher mean, \
         `ihmc` basis, m = {}, resampled to the mean length) on the others, condition on the \
         first third of the held-out demonstration plus its final pose (via-point variance {:e}). \
         Sample period {} s assumed (the files have no timestamps). Regenerate: \
         `cargo run --release -- promp-real-data`.",
        named.len(),
        options.learn.basis.count(),
        options.via_variance,
        options.learn.sample_period,
    );
    let sweep = added_variance_sweep(&named, &options, &SWEEP_KAPPAS).map_err(|source| {
        DataError::Promp {
            path: dir.clone(),
            source,
        }
    })?;
    let report = render_markdown(
        "ProMP conditioning on real demonstrations",
        &preamble,
        &folds,
    ) + &render_sweep_markdown(&sweep);
    write_report(out, &report)?;
    print_summary(out, &folds);
    Ok(())
}

fn promp_demo(seed: u64, out: &Path) -> Result<(), CliError> {
    let spec = ReachSpec::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let demonstrations = reach_demonstrations(&spec, &mut rng);
    let named: Vec<(String, DMatrix<f64>)> = demonstrations
        .into_iter()
        .enumerate()
        .map(|(i, d)| (format!("synthetic-{i:02}"), d))
        .collect();
    let options = LeaveOneOutOptions {
        learn: LearnOptions {
            sample_period: spec.sample_period,
            ..LearnOptions::default()
        },
        ..LeaveOneOutOptions::default()
    };
    let bar = progress_bar(named.len());
    bar.set_message("synthetic leave-one-out");
    let folds = leave_one_out(&named, &options, |_| bar.inc(1))
        .map_err(|source| argument_error("--seed", seed, source))?;
    bar.finish_and_clear();
    let preamble = format!(
        "Synthetic door-handle reaches in the handle frame (seed {seed}, ChaCha8): {} demonstrations, \
         minimum-jerk position from varied start poses with a sideways arc, orientation slerp with \
         the same timing, durations {}–{} s sampled every {} s, tracking noise {} m and {} rad. \
         Leave-one-out: learn a pose ProMP on the others (`ihmc` basis, m = {}), condition on the \
         first third of the held-out reach plus its final pose (via-point variance {:e}). \
         Regenerate: `cargo run --release -- promp-demo --seed {seed}`.",
        spec.count,
        spec.min_duration,
        spec.max_duration,
        spec.sample_period,
        spec.position_noise,
        spec.orientation_noise,
        options.learn.basis.count(),
        options.via_variance,
    );
    let sweep = added_variance_sweep(&named, &options, &SWEEP_KAPPAS)
        .map_err(|source| argument_error("--seed", seed, source))?;
    let report = render_markdown("ProMP conditioning on synthetic reaches", &preamble, &folds)
        + &render_sweep_markdown(&sweep);
    write_report(out, &report)?;
    print_summary(out, &folds);
    Ok(())
}

/// Prints `ok: <file>` or every problem of each scenario; fails if any file has a problem.
fn validate_scenarios(paths: &[PathBuf]) -> ExitCode {
    let mut failed = false;
    for path in paths {
        match teleassist::scenario::load_scenario(path) {
            Ok(_) => println!("ok: {}", path.display()),
            Err(e) => {
                failed = true;
                eprintln!("error: {e}");
            }
        }
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
