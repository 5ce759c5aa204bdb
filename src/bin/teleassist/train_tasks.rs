//! `teleassist train-tasks`: the training phase of a scenario, cached as files.

use std::path::PathBuf;

use teleassist::training::{
    DOOR_SAMPLE_PERIOD, DoorTask, PUNCH_SAMPLE_PERIOD, PunchTechnique, TrainOptions, train_tasks,
};

use crate::{CliError, progress};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (a door, a punch target, or both).
    scenario: PathBuf,
    /// Root directory of the cached models.
    #[arg(long, default_value = "results/models")]
    out: PathBuf,
}

pub fn run(args: &Args) -> Result<(), CliError> {
    let (scenario, out) = (&args.scenario, &args.out);
    let started = std::time::Instant::now();
    let spinner = progress::spinner(format!("training {}", scenario.display()));
    let outcome = train_tasks(scenario, out, &TrainOptions::default());
    spinner.finish_and_clear();
    let outcome = outcome?;
    let mean =
        |lengths: Vec<usize>| lengths.iter().sum::<usize>() as f64 / lengths.len().max(1) as f64;
    if let Some(door) = &outcome.door {
        for task in DoorTask::ALL {
            let lengths: Vec<usize> = door
                .demonstrations
                .iter()
                .filter(|d| d.task == task)
                .map(|d| d.palm_in_door.len())
                .collect();
            let (count, m) = (lengths.len(), mean(lengths));
            println!(
                "door {:<10} {count} demonstrations, mean {m:.1} samples ({:.2} s)",
                task.name(),
                m * DOOR_SAMPLE_PERIOD
            );
        }
    }
    if let Some(punch) = &outcome.punch {
        for technique in PunchTechnique::ALL {
            for (split, demos) in [
                ("training", punch.training().collect::<Vec<_>>()),
                ("test", punch.tests().collect()),
            ] {
                let lengths: Vec<usize> = demos
                    .iter()
                    .filter(|d| d.technique == technique)
                    .map(|d| d.left_palm.len())
                    .collect();
                let (count, m) = (lengths.len(), mean(lengths));
                println!(
                    "punch {:<8} {count:>2} {split:<8} mean {m:.1} samples ({:.2} s)",
                    technique.name(),
                    m * PUNCH_SAMPLE_PERIOD
                );
            }
        }
    }
    for file in &outcome.files {
        println!("wrote {}", file.display());
    }
    println!("trained in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}
