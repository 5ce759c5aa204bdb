//! `teleassist validate`: every problem of each scenario, affordance-template or operator-profile
//! file, and every
//! quantity outside its plausible physical range as a warning (`teleassist::scenario::ranges`).

use std::path::{Path, PathBuf};

use teleassist::scenario::{FileError, Problem};

use crate::CliError;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario files, affordance templates (a file with `waypoints`) or operator profiles (a
    /// file with `[motor]`).
    #[arg(required = true)]
    files: Vec<PathBuf>,
}

/// Prints `ok: <file>` and its warnings, or every problem of each file; fails if any file has
/// a problem (warnings do not fail).
pub fn run(args: &Args) -> Result<(), CliError> {
    let mut failed = 0;
    for path in &args.files {
        match checked(path) {
            Ok(warnings) if warnings.is_empty() => println!("ok: {}", path.display()),
            Ok(warnings) => {
                println!("ok: {} ({} warning(s))", path.display(), warnings.len());
                for w in warnings {
                    println!("  warning: {w}");
                }
            }
            Err(e) => {
                failed += 1;
                eprintln!("error: {e}");
            }
        }
    }
    if failed > 0 {
        return Err(CliError::Reported(format!("{failed} files with problems")));
    }
    Ok(())
}

/// The warnings of a valid file: a template when its TOML has `waypoints`, an operator profile
/// when it has `[motor]`, else a scenario.
fn checked(path: &Path) -> Result<Vec<Problem>, FileError> {
    let text = std::fs::read_to_string(path).map_err(|source| FileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let table = text.parse::<toml::Table>().ok();
    let has = |key: &str| table.as_ref().is_some_and(|t| t.contains_key(key));
    if has("waypoints") {
        teleassist::assist::parse_template_with_warnings(&text, path).map(|(_, w)| w)
    } else if has("motor") {
        teleassist::operator::parse_profile_with_warnings(&text, path).map(|(_, w)| w)
    } else {
        teleassist::scenario::parse_scenario_with_warnings(&text, path).map(|(_, w)| w)
    }
}
