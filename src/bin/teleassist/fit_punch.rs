//! `teleassist fit-punch`: the punch demonstrator fitted to IHMC's LeftPunch models.

use std::path::PathBuf;

use teleassist::studies::punch_fit::{FIT_MAX_ITERATIONS, run_fit_punch};
use teleassist::training::demonstrator_profile_path;

use crate::CliError;
use crate::progress::bar;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file with a punch target (scenarios/punch-rms.toml).
    scenario: PathBuf,
    /// Directory with IHMC's `chest.json` and `leftForeArm.json`
    /// (../shared/data/ihmc-promp-demos/LeftPunch).
    #[arg(long)]
    reference: PathBuf,
    #[arg(long, default_value = "results/punch")]
    out: PathBuf,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    let progress = bar(FIT_MAX_ITERATIONS as u64, "iterations (at most)");
    progress.set_message("fitting the demonstrator");
    let (outcome, file) = run_fit_punch(
        &args.scenario,
        &args.reference,
        &demonstrator_profile_path(),
        &args.out,
        |_| progress.inc(1),
    )?;
    progress.finish_and_clear();
    let fit = outcome.fit();
    println!(
        "{} after {} iterations: pace {:.3}, heading SD {:.3} rad, chest turn gain {:.3}",
        if outcome.converged {
            "converged"
        } else {
            "NOT converged"
        },
        outcome.steps.len(),
        fit.pace,
        fit.heading_sd_rad,
        fit.chest_turn_gain
    );
    println!("wrote {}", file.display());
    Ok(())
}
