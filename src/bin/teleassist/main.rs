//! The `teleassist` command line: the only place that knows clap, indicatif and stdout. One
//! module per command, each with its `Args` and a `run`; errors are printed as one line naming
//! the file, option or field, with a non-zero exit status; nothing is written when a command
//! fails.

mod assist_sweep;
mod condition;
mod figures;
mod fit_punch;
mod generate_doors;
mod mcap_info;
mod merge;
mod operator_sweep;
mod progress;
mod promp_reports;
mod punch;
mod punch_sensitivity;
mod recognize;
mod shared;
mod study;
mod train;
mod train_tasks;
mod trial;
mod validate;

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "teleassist",
    version,
    about = "Teleoperation-assistance testbed: synthetic operators drive a simulated humanoid by \
             direct control and with ProMP assistance (Penco et al., RA-L 2024)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The feasibility study (paper Table II): DC against DC-AA, with statistics.
    ///
    /// Operators of each population open the scenario's door by direct control (DC) and with
    /// the assistive autonomy (DC-AA) from every start pose; prints the table beside the
    /// paper's and writes OUT/{table.md, trials.csv, summary.json, feasibility.png, .svg}.
    /// Deterministic for a seed, whatever the thread count; `--shard k/n` runs one slice for
    /// `teleassist merge`.
    Study(study::Args),
    /// Merge the shard files of one study into its results.
    ///
    /// Checks that the files are the shards 1/n … n/n of one plan and writes the same bytes as
    /// one run.
    Merge(merge::Args),
    /// Many synthetic operators by DC and DC-AA: failure modes by kind.
    ///
    /// Seeded operators of each profile open the scenario's door once by each method; writes
    /// a report of completion, time on task and failed attempts by kind.
    OperatorSweep(operator_sweep::Args),
    /// Seeded assisted door openings by the scripted operator.
    ///
    /// From every start pose: success rate, times, recognition in context (the operator
    /// meaning the other task), as a Markdown report.
    AssistSweep(assist_sweep::Args),
    /// The punch RMS study (paper Table I) and Fig. 6.
    ///
    /// The scenario's punch ProMPs (cached by train-tasks under MODELS/<scenario stem>/,
    /// trained there first when absent), each test punch conditioned on its first third;
    /// writes OUT/table.md, tests.csv and fig6-punch.{png,svg} and prints the table.
    Punch(punch::Args),
    /// Fit the punch demonstrator to IHMC's LeftPunch models.
    ///
    /// Its pace, heading spread and chest turn set from the models' duration, chest spread at
    /// the start and chest turn, on the training punches alone; writes OUT/fit.md with the
    /// fit's steps and the residuals of what it does not set.
    FitPunch(fit_punch::Args),
    /// Table I under variants of the punch demonstrator.
    ///
    /// The strike spread, the orientation aim noise and the number of training punches changed
    /// one at a time, each over four seeds; writes OUT/sensitivity.md.
    PunchSensitivity(punch_sensitivity::Args),
    /// Paper Figs. 4 and 5 for a door scenario.
    ///
    /// The open-lever ProMP with its demonstrations and updates after held-out user input, and
    /// the reference of one DC-AA trial through user input, ProMP, blending and template;
    /// writes OUT/fig4-door-promp.{png,svg} and OUT/fig5-promp-at.{png,svg}.
    Figures(figures::Args),
    /// One run, printed: a script, a door opening, an assisted run or an operator's trial.
    ///
    /// `--script NAME` runs the control chain (IK → whole-body QP → plant) through a scripted
    /// stand, reach, push or punch; `--scenario FILE --start NAME` opens the door along its
    /// template placed with the ground-truth door; `--assisted` opens it through the
    /// assistance driven by a scripted operator; `--operator PROFILE --method dc|dc-aa` is a
    /// synthetic operator's measured trial (with `--history` and `--record` to keep it).
    Trial(trial::Args),
    /// Record the demonstrations of a scenario's tasks and cache their ProMPs.
    ///
    /// The demonstrator's door reaches and punches in simulation; the models and
    /// demonstrations go under OUT/<scenario file stem>/ (same scenario, same bytes).
    TrainTasks(train_tasks::Args),
    /// Learn a ProMP from demonstration CSV files and save it as JSON.
    Train(train::Args),
    /// Condition a model on via-points and a goal; write the mean and SD trajectory as CSV.
    Condition(condition::Args),
    /// Recognize which model an observed prefix belongs to.
    ///
    /// Paper eq. 4's distance, the log-likelihood and the posterior of each model.
    Recognize(recognize::Args),
    /// Leave-one-out on IHMC's real ReachHandle demonstrations, as a report.
    PrompRealData(promp_reports::RealDataArgs),
    /// Leave-one-out on seeded synthetic door-handle reaches, as a report.
    PrompDemo(promp_reports::DemoArgs),
    /// Check scenario files; reports every problem of each.
    Validate(validate::Args),
    /// Write random doors within the ranges real doors span as scenario files.
    GenerateDoors(generate_doors::Args),
    /// Print the schemas, channels, message counts and time range of an MCAP file.
    McapInfo(mcap_info::Args),
}

/// How `teleassist --help` groups the commands.
const GROUPS: [(&str, &[&str]); 5] = [
    (
        "Studies",
        &[
            "study",
            "merge",
            "operator-sweep",
            "assist-sweep",
            "punch",
            "fit-punch",
            "punch-sensitivity",
            "figures",
        ],
    ),
    ("Single trials", &["trial"]),
    (
        "ProMP tools",
        &[
            "train-tasks",
            "train",
            "condition",
            "recognize",
            "promp-real-data",
            "promp-demo",
        ],
    ),
    ("Files", &["validate", "generate-doors", "mcap-info"]),
    ("", &["help"]),
];

/// The top-level help with the commands in [`GROUPS`], one short line each.
fn grouped_help(command: &clap::Command) -> String {
    let width = command
        .get_subcommands()
        .map(|c| c.get_name().len())
        .max()
        .unwrap_or(0);
    let mut s = String::from("{about}\n\n{usage-heading} {usage}\n");
    for (group, names) in GROUPS {
        if group.is_empty() {
            continue;
        }
        s += &format!("\n{group}:\n");
        for name in names {
            let about = command
                .find_subcommand(name)
                .and_then(|c| c.get_about())
                .map(|a| a.to_string())
                .unwrap_or_default();
            s += &format!("  {name:<width$}  {about}\n");
        }
    }
    s += "\nOptions:\n{options}\n\nEach command's own --help has its details.\n";
    s
}

/// The command line with its grouped help.
fn command() -> clap::Command {
    let command = Cli::command();
    let help = grouped_help(&command);
    command.help_template(help)
}

/// Why a command failed: one line for the user.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{option} {value:?}: {reason}")]
    Argument {
        option: String,
        value: String,
        reason: String,
    },
    #[error(transparent)]
    Data(#[from] teleassist::promp::DataError),
    #[error(transparent)]
    Write(#[from] teleassist::files::WriteError),
    #[error(transparent)]
    Run(#[from] teleassist::runtime::RunError),
    #[error(transparent)]
    Profile(#[from] teleassist::operator::ProfileError),
    #[error(transparent)]
    Training(#[from] teleassist::training::TrainingError),
    #[error(transparent)]
    Shard(#[from] teleassist::studies::feasibility::ShardError),
    #[error(transparent)]
    Plot(#[from] teleassist::plot::PlotError),
    #[error(transparent)]
    Punch(#[from] teleassist::studies::punch_data::PunchStudyError),
    #[error(transparent)]
    PunchFit(#[from] teleassist::studies::punch_fit::PunchFitError),
    #[error(transparent)]
    Figures(#[from] teleassist::studies::figures::FiguresError),
    #[error(transparent)]
    PrompReport(#[from] teleassist::studies::promp_reports::PrompReportError),
    #[error(transparent)]
    Mcap(Box<teleassist::record::McapReadError>),
    #[error("{option} {value:?}: {source}")]
    Promp {
        option: String,
        value: String,
        #[source]
        source: teleassist::promp::PrompError,
    },
    /// Already reported, line by line (`validate`).
    #[error("{0}")]
    Reported(String),
}

impl CliError {
    /// A bad value of a command-line option.
    pub fn argument(option: &str, value: impl ToString, reason: impl ToString) -> CliError {
        CliError::Argument {
            option: option.into(),
            value: value.to_string(),
            reason: reason.to_string(),
        }
    }
}

fn main() -> ExitCode {
    let matches = command().get_matches();
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        Command::Study(args) => study::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::OperatorSweep(args) => operator_sweep::run(&args),
        Command::AssistSweep(args) => assist_sweep::run(&args),
        Command::Punch(args) => punch::run(&args),
        Command::FitPunch(args) => fit_punch::run(&args),
        Command::PunchSensitivity(args) => punch_sensitivity::run(&args),
        Command::Figures(args) => figures::run(&args),
        Command::Trial(args) => trial::run(&args),
        Command::TrainTasks(args) => train_tasks::run(&args),
        Command::Train(args) => train::run(&args),
        Command::Condition(args) => condition::run(&args),
        Command::Recognize(args) => recognize::run(&args),
        Command::PrompRealData(args) => promp_reports::run_real_data(&args),
        Command::PrompDemo(args) => promp_reports::run_demo(&args),
        Command::Validate(args) => validate::run(&args),
        Command::GenerateDoors(args) => generate_doors::run(&args),
        Command::McapInfo(args) => mcap_info::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::Reported(_)) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_command_is_in_one_help_group() {
        let command = Cli::command();
        let mut grouped: Vec<&str> = GROUPS
            .iter()
            .flat_map(|(_, names)| names.iter().copied())
            .collect();
        grouped.sort_unstable();
        let mut names: Vec<&str> = command.get_subcommands().map(|c| c.get_name()).collect();
        names.push("help");
        names.sort_unstable();
        assert_eq!(grouped, names);
    }

    #[test]
    fn the_command_line_is_consistent() {
        command().debug_assert();
    }
}
