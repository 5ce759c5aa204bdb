//! The `teleassist` command line: the only place that knows clap, indicatif and stdout. One
//! module per command, each with its `Args` and a `run`; errors are printed as one line naming
//! the file, option or field, with a non-zero exit status; nothing is written when a command
//! fails.

mod assist_sweep;
mod condition;
mod figures;
mod mcap_info;
mod merge;
mod operator_sweep;
mod progress;
mod promp_reports;
mod punch;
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
    Study(study::Args),
    Merge(merge::Args),
    OperatorSweep(operator_sweep::Args),
    AssistSweep(assist_sweep::Args),
    Punch(punch::Args),
    Figures(figures::Args),
    Trial(trial::Args),
    TrainTasks(train_tasks::Args),
    Train(train::Args),
    Condition(condition::Args),
    Recognize(recognize::Args),
    PrompRealData(promp_reports::RealDataArgs),
    PrompDemo(promp_reports::DemoArgs),
    Validate(validate::Args),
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
    ("Files", &["validate", "mcap-info"]),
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
    Punch(#[from] teleassist::studies::punch::PunchStudyError),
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
        Command::Figures(args) => figures::run(&args),
        Command::Trial(args) => trial::run(&args),
        Command::TrainTasks(args) => train_tasks::run(&args),
        Command::Train(args) => train::run(&args),
        Command::Condition(args) => condition::run(&args),
        Command::Recognize(args) => recognize::run(&args),
        Command::PrompRealData(args) => promp_reports::run_real_data(&args),
        Command::PrompDemo(args) => promp_reports::run_demo(&args),
        Command::Validate(args) => validate::run(&args),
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
