//! `teleassist figures`: paper Figs. 4 and 5 for a door scenario.

use std::path::PathBuf;
use std::time::Instant;

use teleassist::studies::figures::run_figures;

use crate::CliError;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file with a door (scenarios/door-feasibility.toml).
    scenario: PathBuf,
    #[arg(long, default_value = "results/figures")]
    out: PathBuf,
    /// Root directory of the cached models.
    #[arg(long, default_value = "results/models")]
    models: PathBuf,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    let started = Instant::now();
    let outcome = run_figures(&args.scenario, &args.models, &args.out)?;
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
