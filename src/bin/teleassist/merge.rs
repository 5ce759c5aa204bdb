//! `teleassist merge`: the shard files of one study into its results.

use std::path::PathBuf;

use teleassist::studies::feasibility::{
    StudyReport, TimeOnTask, merge_shards, shards_in_dir, write_report,
};

use crate::CliError;
use crate::shared::parse_time_on_task;

#[derive(clap::Args)]
pub struct Args {
    /// The shard files (`study --shard k/n` writes OUT/trials-shard-K-of-N.csv).
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Where the results go; a directory holding another study's shards or results is refused.
    #[arg(long, default_value = "results/feasibility")]
    out: PathBuf,
    /// How the time on task counts a trial that did not open the door (as `study` takes it).
    #[arg(long, default_value = "completed", value_parser = parse_time_on_task)]
    time_on_task: TimeOnTask,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    let texts = args
        .shards
        .iter()
        .map(|p| {
            std::fs::read_to_string(p)
                .map(|t| (p.display().to_string(), t))
                .map_err(|e| CliError::argument("shard", p.display(), e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    teleassist::plot::ensure_font()?;
    let (plan, records) = merge_shards(&texts)?;
    // Results written over another study's shards or results would leave a directory that
    // holds two studies: refuse before writing.
    shards_in_dir(&args.out, &plan, None)?;
    let report = StudyReport::counting(plan, records, args.time_on_task);
    write_report(&args.out, &report)?;
    print!("{}", report.table());
    println!(
        "wrote {}/{{table.md, trials.csv, summary.json, feasibility.png, feasibility.svg}}: {} trials from {} shards",
        args.out.display(),
        report.records.len(),
        args.shards.len()
    );
    Ok(())
}
