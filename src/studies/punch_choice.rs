//! The punch models' basis count and added weight variance `κ`, chosen by leave-one-out over
//! the 27 training punches alone (the 10 test punches never enter the choice), under Table
//! I's own protocol: each training punch in turn is held out, the part's model learned on the
//! other 26 with each [`Candidate`], the held-out punch's first third observed at the pace the
//! hand's prefix gives, and the whole punch scored ([`selection_score`], mean over the 27
//! folds; the first candidate in order on a tie).
//!
//! The hand is chosen first, on its own error at the pace its own candidate estimates; the
//! chosen hand model's pace (per fold) then times the forearm and chest, each chosen on its own
//! error, as the study times every part by the hand's prefix. One setting per part: the parts
//! are separate ProMPs and move differently (the chest barely turns in the observed third).

use std::fmt::Write as _;

use nalgebra::DMatrix;
use rayon::prelude::*;

use super::punch_data::{
    IHMC_SETTING, PARTS, PartSettings, PunchData, PunchRecord, PunchStudyError, PunchStudyOptions,
    condition_on_prefix, learn_part, observed_samples, paced_phases, part_rows, prefix_speed,
};
use crate::promp::evaluation::{
    Candidate, TrajectoryError, nested_candidates, selection_score, trajectory_error,
};
use crate::promp::{PoseProMP, PrompError, ValueLayout};
use crate::training::LEFT_HAND_PART;

/// One part's choice: every candidate's mean score over the folds, and the chosen one.
#[derive(Debug, Clone, PartialEq)]
pub struct PartChoice {
    pub part: &'static str,
    pub chosen: Candidate,
    /// In the order of the candidates.
    pub scores: Vec<(Candidate, f64)>,
}

/// The choice for every part, in [`PARTS`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct PunchChoice {
    pub parts: Vec<PartChoice>,
}

impl PunchChoice {
    pub fn settings(&self) -> PartSettings {
        std::array::from_fn(|k| self.parts[k].chosen)
    }
}

/// One held-out training punch: its rows of the part, the others' rows.
struct Fold<'a> {
    held_out: &'a PunchRecord,
    training: Vec<DMatrix<f64>>,
}

/// Chooses each part's setting among `candidates` (module documentation); candidates are
/// scored in parallel on the current rayon pool, the result the same for any thread count.
pub fn choose_settings(
    data: &PunchData,
    candidates: &[Candidate],
    options: &PunchStudyOptions,
) -> Result<PunchChoice, PunchStudyError> {
    let training: Vec<&PunchRecord> = data.training().collect();
    if training.len() < 3 || candidates.is_empty() {
        return Err(choice_error(PrompError::InvalidArgument {
            what: "the punch models' choice".into(),
            reason: format!(
                "{} training punches and {} candidates; at least 3 and 1 are needed",
                training.len(),
                candidates.len()
            ),
        }));
    }
    let folds_of = |part: &str| -> Result<Vec<Fold<'_>>, PunchStudyError> {
        (0..training.len())
            .map(|h| {
                let others = training
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != h)
                    .map(|(_, r)| part_rows(r, part).cloned())
                    .collect::<Result<_, _>>()?;
                Ok(Fold {
                    held_out: training[h],
                    training: others,
                })
            })
            .collect()
    };
    let layout_of =
        |part: &str| -> Result<ValueLayout, PunchStudyError> { Ok(data.model(part)?.layout()) };

    // The hand: each candidate at the pace it estimates itself.
    let hand_folds = folds_of(LEFT_HAND_PART)?;
    let hand_layout = layout_of(LEFT_HAND_PART)?;
    let hand_runs: Vec<(Vec<f64>, f64)> = candidates
        .par_iter()
        .map(|&c| {
            let mut paces = Vec::with_capacity(hand_folds.len());
            let mut errors = Vec::with_capacity(hand_folds.len());
            for fold in &hand_folds {
                let model = learn_part(hand_layout, &fold.training, c).map_err(choice_error)?;
                let rows = part_rows(fold.held_out, LEFT_HAND_PART)?;
                let observed = observed_of(rows, options);
                let pace = prefix_speed(&model, rows, observed, &options.speed_search)
                    .map_err(choice_error)?;
                errors.push(paced_error(&model, rows, observed, pace, options)?);
                paces.push(pace);
            }
            Ok((paces, mean_score(&errors)))
        })
        .collect::<Result<_, PunchStudyError>>()?;
    let hand = pick(
        LEFT_HAND_PART,
        candidates,
        hand_runs.iter().map(|(_, s)| *s),
    );
    let chosen_index = candidates
        .iter()
        .position(|c| *c == hand.chosen)
        .expect("the chosen candidate is a candidate");
    let paces = &hand_runs[chosen_index].0;

    let mut parts = vec![hand];
    for part in &PARTS[1..] {
        let folds = folds_of(part)?;
        let layout = layout_of(part)?;
        let scores: Vec<f64> = candidates
            .par_iter()
            .map(|&c| {
                let errors = folds
                    .iter()
                    .zip(paces)
                    .map(|(fold, &pace)| {
                        let model = learn_part(layout, &fold.training, c).map_err(choice_error)?;
                        let rows = part_rows(fold.held_out, part)?;
                        paced_error(&model, rows, observed_of(rows, options), pace, options)
                    })
                    .collect::<Result<Vec<_>, PunchStudyError>>()?;
                Ok(mean_score(&errors))
            })
            .collect::<Result<_, PunchStudyError>>()?;
        parts.push(pick(part, candidates, scores.into_iter()));
    }
    Ok(PunchChoice { parts })
}

/// [`choose_settings`] over [`nested_candidates`] (the real-data evaluation's grid).
pub fn choose_default(
    data: &PunchData,
    options: &PunchStudyOptions,
) -> Result<PunchChoice, PunchStudyError> {
    choose_settings(data, &nested_candidates(), options)
}

fn observed_of(rows: &DMatrix<f64>, options: &PunchStudyOptions) -> usize {
    observed_samples(rows.nrows(), options.observation_fraction)
}

/// The error of `model` conditioned on the first `observed` rows at `pace`, over all rows at
/// the same pace: the study's estimated-speed column for one part.
fn paced_error(
    model: &PoseProMP,
    rows: &DMatrix<f64>,
    observed: usize,
    pace: f64,
    options: &PunchStudyOptions,
) -> Result<TrajectoryError, PunchStudyError> {
    let phases = paced_phases(model, rows.nrows(), pace);
    let conditioned = condition_on_prefix(model, rows, &phases[..observed], options.via_variance)
        .map_err(choice_error)?;
    trajectory_error(&conditioned, rows, &phases).map_err(choice_error)
}

fn mean_score(errors: &[TrajectoryError]) -> f64 {
    errors.iter().map(selection_score).sum::<f64>() / errors.len().max(1) as f64
}

/// The lowest score, the first on a tie.
fn pick(
    part: &'static str,
    candidates: &[Candidate],
    scores: impl Iterator<Item = f64>,
) -> PartChoice {
    let scores: Vec<(Candidate, f64)> = candidates.iter().copied().zip(scores).collect();
    // A number beats NaN; otherwise only a strictly lower score replaces the best.
    let better = |s: f64, b: f64| s < b || (b.is_nan() && !s.is_nan());
    let chosen = scores
        .iter()
        .fold(None, |best: Option<(Candidate, f64)>, &(c, s)| match best {
            Some((_, b)) if !better(s, b) => best,
            _ => Some((c, s)),
        })
        .map(|(c, _)| c)
        .expect("at least one candidate");
    PartChoice {
        part,
        chosen,
        scores,
    }
}

fn choice_error(source: PrompError) -> PunchStudyError {
    PunchStudyError::Promp {
        test: "the choice of the punch models' settings (training punches)".into(),
        source,
    }
}

/// Markdown: each part's choice, and its score beside IHMC's setting's.
pub fn render_choice(choice: &PunchChoice) -> String {
    let mut s = String::from(
        "| part | chosen basis functions | chosen κ | its score | IHMC's setting's score (20, κ = 0) |\n\
         |---|---:|---:|---:|---:|\n",
    );
    for p in &choice.parts {
        let score_of = |c: Candidate| p.scores.iter().find(|(k, _)| *k == c).map(|(_, s)| *s);
        let chosen = score_of(p.chosen).unwrap_or(f64::NAN);
        let ihmc =
            score_of(IHMC_SETTING).map_or("not a candidate".to_string(), |s| format!("{s:.3}"));
        let kappa = kappa_text(p.chosen.added_weight_variance);
        let _ = writeln!(
            s,
            "| {} | {} | {kappa} | {chosen:.3} | {ihmc} |",
            p.part, p.chosen.basis_count
        );
    }
    s
}

/// `κ` as the reports print it: `0`, else `1e-3`.
pub fn kappa_text(kappa: f64) -> String {
    if kappa == 0.0 {
        "0".to_string()
    } else {
        format!("{kappa:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_of_equal_scores_is_chosen() {
        let a = Candidate {
            basis_count: 5,
            added_weight_variance: 0.0,
        };
        let b = Candidate {
            basis_count: 7,
            added_weight_variance: 0.0,
        };
        let c = Candidate {
            basis_count: 10,
            added_weight_variance: 0.0,
        };
        let choice = pick("x", &[a, b, c], [2.0, 1.0, 1.0].into_iter());
        assert_eq!(choice.chosen, b);
        let nan_first = pick("x", &[a, b], [f64::NAN, 1.0].into_iter());
        assert_eq!(
            nan_first.chosen, b,
            "a NaN score is never chosen over a number"
        );
        let nan_last = pick("x", &[a, b], [1.0, f64::NAN].into_iter());
        assert_eq!(nan_last.chosen, a);
    }
}
