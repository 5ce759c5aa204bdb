//! `teleassist punch`: the punch RMS study (paper Table I) and Fig. 6.

use std::path::PathBuf;
use std::time::Instant;

use teleassist::studies::punch::run_punch;

use crate::CliError;
use crate::progress::spinner;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file with a punch target (scenarios/punch-rms.toml).
    scenario: PathBuf,
    #[arg(long, default_value = "results/punch")]
    out: PathBuf,
    /// Root directory of the cached models.
    #[arg(long, default_value = "results/models")]
    models: PathBuf,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    let started = Instant::now();
    let progress = spinner(
        "choosing the models' settings on the training punches, then Table I and Fig. 6".into(),
    );
    let outcome = run_punch(&args.scenario, &args.models, &args.out);
    progress.finish_and_clear();
    let outcome = outcome?;
    print!("{}", outcome.table);
    for file in &outcome.files {
        println!("wrote {}", file.display());
    }
    println!(
        "done in {:.1} s ({} models)",
        started.elapsed().as_secs_f64(),
        if outcome.cached { "cached" } else { "trained" }
    );
    Ok(())
}
