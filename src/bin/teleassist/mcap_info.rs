//! `teleassist mcap-info`: what an MCAP file holds.

use std::path::PathBuf;

use teleassist::record;

use crate::CliError;

#[derive(clap::Args)]
pub struct Args {
    /// Any MCAP file (every record length is checked against the file's size).
    file: PathBuf,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    let info = record::read_mcap_info(&args.file).map_err(|e| CliError::Mcap(Box::new(e)))?;
    print!("{}", info.render());
    Ok(())
}
