//! How Table I moves with the demonstrator's choices: `teleassist punch-sensitivity`.
//!
//! Table I's ten tests make a noisy mean, so every variant is run with the demonstrator's seeds
//! 1–[`SENSITIVITY_SEEDS`] (each seed a fresh draw of the 27 training and 10 test punches, all
//! with the committed fit) and reported as the mean over seeds of each row's mean over tests
//! (estimated speed, as the table's main column; each seed's settings chosen on its shipped
//! draw's training punches, [`run_sensitivity`]). The variants change one choice of ours that
//! no real data here sets (the strike point's spread over the pad, the orientation aim noise)
//! or the number of training punches, to show what Table I's gap to the paper is made of; none
//! of them is used elsewhere.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::punch::{PAPER_TABLE_I, TestResult, run_punch_study, table_rows};
use super::punch_choice::{choose_default, kappa_text};
use super::punch_data::{PartSettings, PunchData, PunchStudyError, PunchStudyOptions};
use super::statistics::mean_sd;
use crate::files::{WriteError, write_atomically};
use crate::training::{PunchSpec, learn_scenario_punches};

/// Seeds per variant.
pub const SENSITIVITY_SEEDS: u64 = 4;

/// One variant of the demonstrator.
#[derive(Debug, Clone)]
pub struct Variant {
    pub name: &'static str,
    pub spec: PunchSpec,
}

/// The variants of the report: the shipped demonstrator first.
pub fn variants() -> Vec<Variant> {
    let shipped = PunchSpec::default();
    vec![
        Variant {
            name: "as shipped",
            spec: shipped.clone(),
        },
        Variant {
            name: "strikes at the pad's centre (no strike spread)",
            spec: PunchSpec {
                strike_spread: 0.0,
                ..shipped.clone()
            },
        },
        Variant {
            name: "no orientation aim noise",
            spec: PunchSpec {
                orientation_aim_noise_rad: Some(0.0),
                ..shipped.clone()
            },
        },
        Variant {
            name: "neither",
            spec: PunchSpec {
                strike_spread: 0.0,
                orientation_aim_noise_rad: Some(0.0),
                ..shipped.clone()
            },
        },
        Variant {
            name: "90 training punches per technique (not 9)",
            spec: PunchSpec {
                training_per_technique: 90,
                ..shipped
            },
        },
    ]
}

/// Table I's four rows (estimated speed), mean over tests, for each seed of a variant.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantResult {
    pub name: &'static str,
    /// Per seed: hand position (cm), hand, forearm and chest orientation (rad).
    pub rows: Vec<[f64; 4]>,
}

fn table_means(results: &[TestResult]) -> [f64; 4] {
    table_rows(results, |p| p.estimated_speed)
        .map(|(_, values): (usize, Vec<f64>)| mean_sd(&values).0)
}

/// Every variant's rows, and the settings each seed's models were learned with.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    pub variants: Vec<VariantResult>,
    /// Per seed: chosen on the shipped variant's training punches of that seed.
    pub settings: Vec<PartSettings>,
}

/// Runs every variant with every seed; `on_run` after each (variant, seed).
///
/// Each seed's settings are chosen once, on the first (shipped) variant's training punches,
/// and reused for the seed's other variants: the choice is a model decision, the variants
/// question the demonstrator, and choosing on the 270 punches of the largest variant would
/// cost a hundred times the rest of the report.
pub fn run_sensitivity(
    scenario: &Path,
    demonstrator: &Path,
    mut on_run: impl FnMut(),
) -> Result<Sensitivity, PunchStudyError> {
    let options = PunchStudyOptions::default();
    let mut settings: Vec<PartSettings> = Vec::new();
    let mut variants_out = Vec::new();
    for variant in variants() {
        let mut rows = Vec::new();
        for seed in 1..=SENSITIVITY_SEEDS {
            let spec = PunchSpec {
                seed,
                ..variant.spec.clone()
            };
            let library = learn_scenario_punches(scenario, demonstrator, &spec)?;
            let recorded = PunchData::from_library(&library);
            let index = (seed - 1) as usize;
            if settings.len() <= index {
                settings.push(choose_default(&recorded, &options)?.settings());
            }
            let data = recorded.with_settings(settings[index])?;
            let results = run_punch_study(&data, &options)?;
            rows.push(table_means(&results));
            on_run();
        }
        variants_out.push(VariantResult {
            name: variant.name,
            rows,
        });
    }
    Ok(Sensitivity {
        variants: variants_out,
        settings,
    })
}

/// `sensitivity.md` (deterministic).
pub fn render_sensitivity(results: &Sensitivity, scenario: &Path) -> String {
    let mut s = format!(
        "# Table I's sensitivity to the demonstrator\n\n\
         Generated by `teleassist punch-sensitivity {}`. Each variant changes one choice of the \
         demonstrator (the committed fit of `fit.md` kept); each is run with seeds 1–{SENSITIVITY_SEEDS} \
         (a fresh draw of the training and test punches each) and Table I computed as \
         `table.md` does (one ProMP per part, the first third observed, estimated speed; each \
         part's basis count and κ chosen as `table.md`'s are, once per seed on the shipped \
         variant's training punches, listed below). Cells: \
         mean over seeds of the mean over the 10 tests, then the seeds' range.\n\n\
         | variant | left hand position [cm] | left hand orientation [rad] | left forearm orientation [rad] | chest orientation [rad] |\n\
         |---|---:|---:|---:|---:|\n",
        scenario.display()
    );
    for r in &results.variants {
        let _ = write!(s, "| {} |", r.name);
        for k in 0..4 {
            let values: Vec<f64> = r.rows.iter().map(|row| row[k]).collect();
            let mean = mean_sd(&values).0;
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let _ = if k == 0 {
                write!(s, " {mean:.2} ({lo:.2}–{hi:.2}) |")
            } else {
                write!(s, " {mean:.3} ({lo:.3}–{hi:.3}) |")
            };
        }
        s.push('\n');
    }
    let _ = write!(s, "| **paper** |");
    for (_, mean, _) in PAPER_TABLE_I {
        let _ = write!(s, " {mean:.2} |");
    }
    s.push_str(
        "\n\nThe strike point is drawn uniformly over ±40 % of the pad face's half extents and \
         reached by the punch's last submovement, which for a hook or an uppercut starts after \
         the observed third; the orientation aim noise (the demonstrator profile's \
         `constant_noise_rad`) is drawn afresh for every submovement. Neither can be set from \
         the real data in `../shared` (IHMC's LeftPunch hand model is not there), so the \
         shipped values stay our choice and are not tuned to this table.\n\n\
         The settings (basis functions, κ) per seed, in the order left hand, left forearm, \
         chest:\n\n",
    );
    for (k, seed) in results.settings.iter().enumerate() {
        let parts: Vec<String> = seed
            .iter()
            .map(|c| {
                format!(
                    "{}, κ {}",
                    c.basis_count,
                    kappa_text(c.added_weight_variance)
                )
            })
            .collect();
        let _ = writeln!(s, "- seed {}: {}", k + 1, parts.join("; "));
    }
    s
}

/// Runs the variants and writes `out_dir/sensitivity.md`.
pub fn run_punch_sensitivity(
    scenario: &Path,
    demonstrator: &Path,
    out_dir: &Path,
    on_run: impl FnMut(),
) -> Result<(String, PathBuf), PunchStudyError> {
    let results = run_sensitivity(scenario, demonstrator, on_run)?;
    let text = render_sensitivity(&results, scenario);
    std::fs::create_dir_all(out_dir).map_err(|source| WriteError {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let file = out_dir.join("sensitivity.md");
    write_atomically(&file, text.as_bytes())?;
    Ok((text, file))
}
