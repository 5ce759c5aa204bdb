//! `teleassist validate`: every problem of each scenario file.

use std::path::PathBuf;

use crate::CliError;

#[derive(clap::Args)]
pub struct Args {
    #[arg(required = true)]
    scenarios: Vec<PathBuf>,
}

/// Prints `ok: <file>` or every problem of each scenario; fails if any file has a problem.
pub fn run(args: &Args) -> Result<(), CliError> {
    let mut failed = 0;
    for path in &args.scenarios {
        match teleassist::scenario::load_scenario(path) {
            Ok(_) => println!("ok: {}", path.display()),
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
