//! `teleassist generate-doors`: random doors within the ranges real doors span, as scenario
//! files (`teleassist::scenario::generate`), each validated before it is written.

use std::path::{Component, Path, PathBuf};

use teleassist::files::write_atomically;
use teleassist::scenario::generate::generate_door;
use teleassist::scenario::{load_scenario, parse_scenario_with_warnings, urdf_path};

use crate::CliError;

#[derive(clap::Args)]
pub struct Args {
    /// The scenario whose world (door frame pose, camera, noise, time) the doors keep.
    #[arg(default_value = "scenarios/door-feasibility.toml")]
    base: PathBuf,
    /// How many doors.
    #[arg(long, default_value_t = 20)]
    count: u64,
    /// Seed of the draws: door k of a seed is the same whatever the count.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Directory of the files, OUT/door-SEED-K.toml (K from 1).
    #[arg(long, default_value = "scenarios/generated")]
    out: PathBuf,
}

/// `to` relative to the directory `from` (both absolute, normalized).
fn relative(to: &Path, from: &Path) -> PathBuf {
    let to: Vec<Component> = to.components().collect();
    let from: Vec<Component> = from.components().collect();
    let common = to.iter().zip(&from).take_while(|(a, b)| a == b).count();
    let mut path = PathBuf::new();
    for _ in common..from.len() {
        path.push("..");
    }
    for c in &to[common..] {
        path.push(c.as_os_str());
    }
    path
}

pub fn run(args: &Args) -> Result<(), CliError> {
    if args.count == 0 {
        return Err(CliError::argument("--count", 0, "expected 1 or more doors"));
    }
    let base = load_scenario(&args.base)?;
    let out_error = |e: &dyn std::fmt::Display| CliError::argument("--out", args.out.display(), e);
    std::fs::create_dir_all(&args.out).map_err(|e| out_error(&e))?;
    let out_dir = args.out.canonicalize().map_err(|e| out_error(&e))?;
    let urdf = urdf_path(&base, &args.base)
        .canonicalize()
        .map_err(|e| CliError::argument("robot.urdf", args.base.display(), e))?;
    // Every file drawn and checked before the first is written: nothing half done.
    let mut files = Vec::new();
    for k in 1..=args.count {
        let mut scenario = generate_door(&base, args.seed, k)
            .map_err(|e| CliError::argument("BASE", args.base.display(), e))?;
        scenario.robot.urdf = relative(&urdf, &out_dir);
        let body = toml::to_string(&scenario).map_err(|e| out_error(&e))?;
        let text = format!(
            "# Door {k} of seed {} drawn by `teleassist generate-doors` from {}: the ranges and\n\
             # their sources are in src/scenario/generate.rs. Regenerated, not edited.\n\n{body}",
            args.seed,
            args.base.display()
        );
        let path = args.out.join(format!("door-{}-{k}.toml", args.seed));
        let (_, warnings) = parse_scenario_with_warnings(&text, &path)?;
        if !warnings.is_empty() {
            return Err(CliError::Reported(format!(
                "{}: a generated door has warnings (a generator bug): {warnings:?}",
                path.display()
            )));
        }
        files.push((path, text));
    }
    for (path, text) in &files {
        write_atomically(path, text.as_bytes())
            .map_err(|e| CliError::argument("--out", path.display(), e))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
