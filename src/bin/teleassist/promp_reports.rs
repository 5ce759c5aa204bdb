//! `teleassist promp-real-data` and `teleassist promp-demo`: the ProMP leave-one-out reports.

use std::path::{Path, PathBuf};

use teleassist::files::write_atomically;
use teleassist::promp::evaluation::{FoldResult, mean_errors};
use teleassist::studies::promp_reports::{real_data_report, synthetic_report};

use crate::{CliError, progress};

#[derive(clap::Args)]
pub struct RealDataArgs {
    #[arg(long, default_value = "../shared/data/ihmc-promp-demos")]
    data: PathBuf,
    #[arg(long, default_value = "results/promp-real-data.md")]
    out: PathBuf,
}

#[derive(clap::Args)]
pub struct DemoArgs {
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[arg(long, default_value = "results/promp-demo.md")]
    out: PathBuf,
}

pub fn run_real_data(args: &RealDataArgs) -> Result<(), CliError> {
    let bar = progress::bar(0, "folds");
    bar.set_message("ReachHandle leave-one-out");
    let report = real_data_report(&args.data, |_, folds| {
        bar.set_length(folds as u64);
        bar.inc(1);
    });
    bar.finish_and_clear();
    let Some(report) = report? else {
        println!(
            "skipping promp-real-data: {} not found (the IHMC demonstrations live in ../shared/data)",
            args.data.join("ReachHandle").display()
        );
        return Ok(());
    };
    write_report(&args.out, &report.markdown)?;
    print_summary(&args.out, &report.folds);
    Ok(())
}

pub fn run_demo(args: &DemoArgs) -> Result<(), CliError> {
    let bar = progress::bar(0, "folds");
    bar.set_message("synthetic leave-one-out");
    let report = synthetic_report(args.seed, |_, folds| {
        bar.set_length(folds as u64);
        bar.inc(1);
    });
    bar.finish_and_clear();
    let report = report?;
    write_report(&args.out, &report.markdown)?;
    print_summary(&args.out, &report.folds);
    Ok(())
}

fn write_report(out: &Path, report: &str) -> Result<(), CliError> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| CliError::argument("--out", out.display(), e))?;
    }
    write_atomically(out, report.as_bytes())?;
    Ok(())
}

fn print_summary(out: &Path, folds: &[FoldResult]) {
    let prior = mean_errors(folds, |f| f.prior);
    let conditioned = mean_errors(folds, |f| f.conditioned);
    println!(
        "wrote {}: {} folds; mean position RMS {:.2} cm (prior {:.2} cm), orientation RMS {:.3} rad (prior {:.3} rad)",
        out.display(),
        folds.len(),
        100.0 * conditioned.position_rms,
        100.0 * prior.position_rms,
        conditioned.orientation_rms,
        prior.orientation_rms
    );
}
