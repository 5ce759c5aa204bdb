//! `teleassist assist-sweep`: seeded assisted door openings by the scripted operator from every
//! start pose.

use std::path::PathBuf;

use teleassist::files::write_atomically;
use teleassist::runtime::TrialSetup;
use teleassist::sim::PlantBackend;
use teleassist::studies::assist_sweep::{AssistedRunOptions, render_sweep, sweep};

use crate::shared::{parse_plant, settings_on};
use crate::{CliError, progress};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file with a door.
    scenario: PathBuf,
    /// Seeds 1..=N per start pose.
    #[arg(long, default_value_t = 100)]
    runs: u64,
    /// Worker threads (default: all cores); the report is the same for any count.
    #[arg(long)]
    threads: Option<usize>,
    /// Physics engine: mujoco (the default of a build with the `mujoco` feature) or rapier.
    #[arg(long, default_value_t = PlantBackend::default(), value_parser = parse_plant)]
    plant: PlantBackend,
    #[arg(long, default_value = "results/assisted-door.md")]
    out: PathBuf,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    if args.runs == 0 {
        return Err(CliError::argument(
            "--runs",
            args.runs,
            "expected at least 1 run",
        ));
    }
    let pool = progress::pool(args.threads)?;
    let setup = TrialSetup::door_assistance(&args.scenario, settings_on(args.plant))?;
    let options = AssistedRunOptions::default();
    let bar = progress::bar(2 * args.runs * setup.starts.len() as u64, "runs");
    let rows = pool.install(|| sweep(&setup, &options, args.runs, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    let report = render_sweep(&args.scenario.display().to_string(), args.plant, &rows);
    write_atomically(&args.out, report.as_bytes())
        .map_err(|e| CliError::argument("--out", args.out.display(), e))?;
    print!("{report}");
    Ok(())
}
