//! `teleassist punch-sensitivity`: Table I under variants of the punch demonstrator.

use std::path::PathBuf;

use teleassist::studies::punch_sensitivity::{SENSITIVITY_SEEDS, run_punch_sensitivity, variants};
use teleassist::training::demonstrator_profile_path;

use crate::CliError;
use crate::progress::bar;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file with a punch target (scenarios/punch-rms.toml).
    scenario: PathBuf,
    #[arg(long, default_value = "results/punch")]
    out: PathBuf,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    let runs = variants().len() as u64 * SENSITIVITY_SEEDS;
    let progress = bar(runs, "runs");
    progress.set_message("demonstrator variants × seeds");
    let (text, file) = run_punch_sensitivity(
        &args.scenario,
        &demonstrator_profile_path(),
        &args.out,
        || progress.inc(1),
    )?;
    progress.finish_and_clear();
    print!("{text}");
    println!("wrote {}", file.display());
    Ok(())
}
