//! `teleassist operator-sweep`: many synthetic operators of each profile by DC and by DC-AA.

use std::path::PathBuf;

use teleassist::files::write_atomically;
use teleassist::operator::Method;
use teleassist::runtime::TrialSetup;
use teleassist::sim::PlantBackend;
use teleassist::studies::operator_sweep::{operator_sweep, render_operator_sweep};

use crate::shared::{load_profiles, parse_plant, settings_on};
use crate::{CliError, progress};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file with a door.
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
    /// Physics engine: mujoco (the default of a build with the `mujoco` feature) or rapier.
    #[arg(long, default_value_t = PlantBackend::default(), value_parser = parse_plant)]
    plant: PlantBackend,
    #[arg(long, default_value = "results/operators.md")]
    out: PathBuf,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    if args.operators == 0 {
        return Err(CliError::argument(
            "--operators",
            args.operators,
            "expected at least 1 operator",
        ));
    }
    let pool = progress::pool(args.threads)?;
    let profiles = load_profiles(&args.profiles)?;
    let setup = TrialSetup::door_assistance(&args.scenario, settings_on(args.plant))?;
    let total = profiles.len() as u64 * args.operators * Method::ALL.len() as u64;
    let bar = progress::bar(total, "trials");
    let trials = pool.install(|| {
        operator_sweep(&setup, &profiles, args.operators, &Method::ALL, &|| {
            bar.inc(1)
        })
    })?;
    bar.finish_and_clear();
    let names: Vec<String> = args
        .profiles
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let populations: Vec<&str> = profiles.iter().map(|p| p.name.as_str()).collect();
    let report = render_operator_sweep(
        &args.scenario.display().to_string(),
        &names,
        &populations,
        args.operators,
        args.plant,
        &trials,
    );
    write_atomically(&args.out, report.as_bytes())
        .map_err(|e| CliError::argument("--out", args.out.display(), e))?;
    print!("{report}");
    Ok(())
}
