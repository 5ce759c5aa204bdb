//! Paper Figs. 4 and 5 for a door scenario: `teleassist figures SCENARIO`.
//!
//! **Fig. 4** (`fig4-door-promp`): the `open-lever` reach, x/y/z of the palm in the door frame
//! over time. Left column: the 20 cached demonstrations (thin, coloured by start pose) with the
//! learned ProMP (mean ± 2σ). The other columns: one held-out demonstration per start pose
//! (the first of each): the ProMP relearned from the other 19, conditioned on the held-out
//! reach's first third (its observed user input, up to a gray bar) at the pace estimated from
//! it; the updated mean and band in black, the learned band behind. No goal is conditioned on,
//! so the figure shows what the user's input alone does (the assistance adds the goal).
//!
//! **Fig. 5** (`fig5-promp-at`): one assisted trial (DC-AA, the first expert of
//! `operators/expert.toml`, the scenario's last start pose; right in the shipped scenario) at
//! 50 Hz: the palm reference the IK streams (x/y/z, door frame) and the operator's hand, with
//! the phases shaded: user input (the robot follows the hand), preview (the robot holds),
//! ProMP, blending (0 < α < 1) and template; the bottom row is α.
//!
//! Models and demonstrations come from `MODELS/<scenario stem>/` when cached, else they are
//! trained (and cached) first.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;

use super::operator_trial::{OperatorTrialSpec, operator_trial_spec, run_operator_trial};
use super::punch::{learned_band, trajectory_line};
use super::punch_data::{condition_on_prefix, prefix_speed};
use crate::assist::AssistState;
use crate::files::{LabelledCsvError, WriteError, read_labelled_csv, write_atomically};
use crate::operator::{Method, ProfileError, load_profile};
use crate::plot::{Figure, Line, Panel, PlotError, Rgb, Span, palette};
use crate::promp::io::load_model;
use crate::promp::phase::{DEFAULT_OBSERVATION_FRACTION, observation_count, phases_at_times};
use crate::promp::speed::SpeedSearch;
use crate::promp::{DataError, LearnOptions, PoseProMP, PrompError, ValueLayout};
use crate::runtime::{RunError, TrialOutcome, TrialSettings, TrialSetup};
use crate::training::{
    DOOR_CSV_HEADER, DOOR_SAMPLE_PERIOD, TrainOptions, TrainingError, cache_dir, train_tasks,
};

/// The task Fig. 4 shows (the paper's: reaching the door handle).
pub const FIG4_TASK: &str = "open-lever";

/// Why a figure could not be made; nothing was written.
#[derive(Debug, thiserror::Error)]
pub enum FiguresError {
    #[error(transparent)]
    Training(#[from] TrainingError),
    #[error(transparent)]
    Cache(#[from] LabelledCsvError),
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error(transparent)]
    Data(#[from] DataError),
    #[error("{}: no `{FIG4_TASK}` demonstrations (at least 3 are needed)", path.display())]
    NoDemonstrations { path: PathBuf },
    #[error("Fig. 4: {0}")]
    Promp(#[from] PrompError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Profile(#[from] ProfileError),
    #[error("{}: the scenario has no start pose", path.display())]
    NoStartPose { path: PathBuf },
    #[error("Fig. 5: the trial never played a reference (the assistance was not used)")]
    NoReference,
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// One cached door demonstration: its start pose name and its `T × 7` palm rows (door frame).
#[derive(Debug, Clone, PartialEq)]
pub struct DoorRecord {
    pub start: String,
    pub rows: DMatrix<f64>,
}

/// The `FIG4_TASK` model and demonstrations from the cache, training them when absent.
pub fn load_or_train_door(
    scenario: &Path,
    models_root: &Path,
) -> Result<(PoseProMP, Vec<DoorRecord>), FiguresError> {
    let dir = cache_dir(scenario, models_root)?;
    let model_file = dir.join(format!("{FIG4_TASK}.json"));
    let csv = dir.join("door-demonstrations.csv");
    if !(model_file.is_file() && csv.is_file()) {
        train_tasks(scenario, models_root, &TrainOptions::default())?;
    }
    let model = load_model(&model_file)?.model;
    let records: Vec<DoorRecord> = read_labelled_csv(&csv, DOOR_CSV_HEADER, 3, &[3])?
        .into_iter()
        .filter(|r| r.labels[0] == FIG4_TASK)
        .map(|r| DoorRecord {
            start: r.labels[2].clone(),
            rows: r.values,
        })
        .collect();
    if records.len() < 3 {
        return Err(FiguresError::NoDemonstrations { path: csv });
    }
    Ok((model, records))
}

fn start_color(k: usize) -> Rgb {
    [
        palette::BLUE,
        palette::VERMILION,
        palette::GREEN,
        palette::PURPLE,
    ][k % 4]
}

/// Fig. 4 (module documentation).
pub fn fig4(model: &PoseProMP, records: &[DoorRecord]) -> Result<Figure, FiguresError> {
    // Demonstrations start near a scenario start pose: `left~3` is the fourth, near `left`.
    let base = |r: &DoorRecord| r.start.split('~').next().unwrap_or_default().to_string();
    let mut starts: Vec<String> = Vec::new();
    for r in records {
        if !starts.contains(&base(r)) {
            starts.push(base(r));
        }
    }
    let held_out: Vec<usize> = starts
        .iter()
        .filter_map(|s| records.iter().position(|r| base(r) == *s))
        .collect();
    let options = LearnOptions {
        sample_period: DOOR_SAMPLE_PERIOD,
        ..LearnOptions::default()
    };
    // Per held-out reach: the fold's model, the observed count, the pace, the updated model.
    let mut folds = Vec::new();
    for &k in &held_out {
        let training: Vec<DMatrix<f64>> = records
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, r)| r.rows.clone())
            .collect();
        let fold = PoseProMP::learn(ValueLayout::Pose, &training, &options)?.model;
        let rows = &records[k].rows;
        let samples = rows.nrows();
        let observed = observation_count(samples, DEFAULT_OBSERVATION_FRACTION).min(samples - 1);
        let speed = prefix_speed(&fold, rows, observed, &SpeedSearch::default())?;
        let times: Vec<f64> = (0..observed)
            .map(|j| j as f64 * DOOR_SAMPLE_PERIOD)
            .collect();
        let phases = phases_at_times(&times, fold.promp().mean_duration(), speed);
        let updated = condition_on_prefix(
            &fold,
            rows,
            &phases,
            crate::promp::condition::DEFAULT_VIA_POINT_VARIANCE,
        )?;
        folds.push((k, fold, observed, speed, updated));
    }
    let mut panels = Vec::new();
    for (c, axis) in ["x", "y", "z"].iter().enumerate() {
        let label = format!("palm {axis} [m]");
        let (band, mean) = learned_band(model, c, 1.0, palette::SKY, 0.35);
        let mut lines = Vec::new();
        for r in records {
            let color = start_color(starts.iter().position(|s| *s == base(r)).unwrap_or(0));
            lines.push(trajectory_line(
                model,
                &r.rows,
                c,
                DOOR_SAMPLE_PERIOD,
                (color, 0.8, 1),
            )?);
        }
        lines.push(mean);
        panels.push(Panel {
            title: format!("learned, {} demonstrations: {axis}", records.len()),
            x_label: "time [s]".into(),
            y_label: label.clone(),
            bands: vec![band],
            lines,
            ..Panel::default()
        });
        for (k, fold, observed, speed, updated) in &folds {
            let record = &records[*k];
            let (fold_band, fold_mean) = learned_band(fold, c, 1.0, palette::SKY, 0.35);
            let held = trajectory_line(
                fold,
                &record.rows,
                c,
                DOOR_SAMPLE_PERIOD,
                (palette::GRAY, 0.7, 1),
            )?;
            let input = Line {
                points: held.points[..*observed].to_vec(),
                color: palette::ORANGE,
                alpha: 1.0,
                width: 3,
            };
            let (updated_band, updated_mean) =
                learned_band(updated, c, *speed, palette::BLACK, 0.15);
            panels.push(Panel {
                title: format!("held-out reach from `{}`: {axis}", record.start),
                x_label: "time [s]".into(),
                y_label: label.clone(),
                bands: vec![fold_band, updated_band],
                lines: vec![fold_mean, held, updated_mean, input],
                bars: vec![(*observed - 1) as f64 * DOOR_SAMPLE_PERIOD],
                ..Panel::default()
            });
        }
    }
    let mut legend = vec![("learned ProMP (mean, ±2σ)".to_string(), palette::SKY)];
    for (k, s) in starts.iter().enumerate() {
        legend.push((format!("demos from `{s}`"), start_color(k)));
    }
    legend.extend([
        ("held-out reach".to_string(), palette::GRAY),
        ("user input (first third)".to_string(), palette::ORANGE),
        ("updated ProMP".to_string(), palette::BLACK),
    ]);
    Ok(Figure {
        title: format!(
            "Fig. 4: `{FIG4_TASK}` ProMP in the door frame, learned and updated after the \
             user's input (held-out folds)"
        ),
        legend,
        rows: 3,
        cols: 1 + folds.len(),
        panels,
        panel_size: (420, 250),
    })
}

/// The phases of Fig. 5, in order, with their colours.
const PHASES: [(&str, Rgb); 5] = [
    ("user input", palette::ORANGE),
    ("preview (robot holds)", palette::GRAY),
    ("ProMP", palette::BLUE),
    ("blending", palette::PURPLE),
    ("template", palette::GREEN),
];

/// The phase index (into [`PHASES`]) of a history sample.
fn phase_of(state: AssistState, blend_weight: Option<f64>) -> usize {
    match (state, blend_weight) {
        (AssistState::Previewing, _) => 1,
        (AssistState::Executing | AssistState::Affordance | AssistState::Done, w) => match w {
            Some(w) if w >= 1.0 => 4,
            Some(w) if w > 0.0 => 3,
            _ => 2,
        },
        _ => 0,
    }
}

/// Fig. 5 (module documentation) from an assisted trial's history.
pub fn fig5(
    outcome: &TrialOutcome,
    t_world_door: &crate::pose::Pose,
) -> Result<Figure, FiguresError> {
    let history = &outcome.history;
    let x_range = Some((0.0, history.last().map_or(1.0, |h| h.time_s)));
    if !history.iter().any(|h| h.blend_weight.is_some()) {
        return Err(FiguresError::NoReference);
    }
    let phases: Vec<usize> = history
        .iter()
        .map(|h| phase_of(h.state, h.blend_weight))
        .collect();
    // Shaded spans: runs of one phase, each to the next sample's time.
    let mut spans = Vec::new();
    let mut from = 0;
    for i in 1..=history.len() {
        if i == history.len() || phases[i] != phases[from] {
            let end = history.get(i).map_or(history[i - 1].time_s, |h| h.time_s);
            spans.push(Span {
                from: history[from].time_s,
                to: end,
                color: PHASES[phases[from]].1,
                alpha: 0.18,
            });
            from = i;
        }
    }
    let to_door = t_world_door.inverse();
    let mut panels = Vec::new();
    for (c, axis) in ["x", "y", "z"].iter().enumerate() {
        let reference: Vec<(f64, f64)> = history
            .iter()
            .map(|h| (h.time_s, (to_door * h.palm_target).translation.vector[c]))
            .collect();
        let hand: Vec<(f64, f64)> = history
            .iter()
            .map(|h| (h.time_s, (to_door * h.hand).translation.vector[c]))
            .collect();
        panels.push(Panel {
            title: format!("palm reference {axis} (door frame)"),
            x_label: "time [s]".into(),
            y_label: format!("{axis} [m]"),
            spans: spans.clone(),
            lines: vec![
                Line {
                    points: hand,
                    color: palette::GRAY,
                    alpha: 0.8,
                    width: 1,
                },
                Line {
                    points: reference,
                    color: palette::BLACK,
                    alpha: 1.0,
                    width: 2,
                },
            ],
            x_range,
            ..Panel::default()
        });
    }
    let alpha: Vec<(f64, f64)> = history
        .iter()
        .filter_map(|h| h.blend_weight.map(|w| (h.time_s, w)))
        .collect();
    panels.push(Panel {
        title: "blending weight α (0: ProMP, 1: template)".into(),
        x_label: "time [s]".into(),
        y_label: "α".into(),
        spans,
        lines: vec![Line {
            points: alpha,
            color: palette::PURPLE,
            alpha: 1.0,
            width: 2,
        }],
        x_range,
        ..Panel::default()
    });
    let mut legend: Vec<(String, Rgb)> = vec![
        ("reference (IK target)".into(), palette::BLACK),
        ("operator's hand".into(), (160, 160, 160)),
    ];
    legend.extend(PHASES.iter().map(|(n, c)| (format!("phase: {n}"), *c)));
    Ok(Figure {
        title: format!(
            "Fig. 5: palm reference through the phases, one DC-AA trial of expert #1 from `{}`",
            outcome.start_pose
        ),
        legend,
        rows: 4,
        cols: 1,
        panels,
        panel_size: (1200, 210),
    })
}

/// The expert profile Fig. 5's operator is drawn from.
pub fn expert_profile_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("operators/expert.toml")
}

/// What [`run_figures`] did.
#[derive(Debug, Clone)]
pub struct FiguresOutcome {
    pub files: Vec<PathBuf>,
    /// Fig. 5's trial: start pose, completed, time on task.
    pub trial: (String, bool, f64),
}

/// `teleassist figures`: Figs. 4 and 5 of the scenario's door, PNG and SVG, in `out_dir`.
pub fn run_figures(
    scenario: &Path,
    models_root: &Path,
    out_dir: &Path,
) -> Result<FiguresOutcome, FiguresError> {
    let (model, records) = load_or_train_door(scenario, models_root)?;
    let figure4 = fig4(&model, &records)?;
    let setup = TrialSetup::door_assistance(scenario, TrialSettings::default())?;
    let start = setup
        .starts
        .last()
        .ok_or_else(|| FiguresError::NoStartPose {
            path: scenario.to_path_buf(),
        })?
        .name
        .clone();
    let profile = load_profile(&expert_profile_path())?;
    let spec = OperatorTrialSpec {
        record_history: true,
        ..operator_trial_spec(&profile, 1, &start, Method::Assisted)
    };
    let outcome = run_operator_trial(&setup, &spec)?.outcome;
    let t_world_door = setup
        .door
        .as_ref()
        .map_or_else(crate::pose::Pose::identity, |d| d.geometry.door_pose);
    let figure5 = fig5(&outcome, &t_world_door)?;
    // Everything rendered before anything is written.
    let rendered = [
        ("fig4-door-promp", figure4.png()?, figure4.svg()?),
        ("fig5-promp-at", figure5.png()?, figure5.svg()?),
    ];
    std::fs::create_dir_all(out_dir).map_err(|source| WriteError {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let mut files = Vec::new();
    for (stem, png, svg) in &rendered {
        let png_path = out_dir.join(format!("{stem}.png"));
        let svg_path = out_dir.join(format!("{stem}.svg"));
        write_atomically(&png_path, png)?;
        write_atomically(&svg_path, svg.as_bytes())?;
        files.extend([png_path, svg_path]);
    }
    Ok(FiguresOutcome {
        files,
        trial: (start, outcome.completed, outcome.time_on_task_s),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_follow_the_state_and_the_blend() {
        assert_eq!(phase_of(AssistState::Generating, None), 0);
        assert_eq!(phase_of(AssistState::Previewing, None), 1);
        assert_eq!(phase_of(AssistState::Executing, Some(0.0)), 2);
        assert_eq!(phase_of(AssistState::Executing, Some(0.4)), 3);
        assert_eq!(phase_of(AssistState::Affordance, Some(1.0)), 4);
    }
}
