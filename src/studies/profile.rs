//! Where one trial's wall time went, as a Markdown table (`teleassist trial --operator P
//! --profile`; `scripts/bench_profile.sh` gathers real study trials into `results/bench.md`):
//! wall milliseconds per simulated second for each part of the loop, with the hand free and
//! holding the handle, and the whole-body QP's tick percentiles.

use std::fmt::Write;

use super::statistics::quantile_sorted;
use crate::runtime::{TrialProfile, WallTimes};

/// One part of the loop's wall time in a stretch of a trial.
type Part = fn(&WallTimes) -> f64;

/// The table of `profile`; `wbc_tick_seconds` (each WBC tick's wall time, when the trial kept
/// them) adds its percentiles.
pub fn profile_table(profile: &TrialProfile, wbc_tick_seconds: &[f64]) -> String {
    let phases = [profile.free, profile.holding, profile.total()];
    let whole = phases[2];
    let mut s = String::from(
        "| part | hand free [ms per simulated s] | holding the handle | whole trial | share of the whole |\n|---|---|---|---|---|\n",
    );
    let cells = |values: [f64; 3]| values.map(|v| format!("{v:.3}")).join(" | ");
    let _ = writeln!(
        s,
        "| simulated time [s] | {} | |",
        cells(phases.map(|p| p.simulated_s))
    );
    let rows: [(&str, Part); 14] = [
        ("plant step", |w| w.plant_s),
        ("IK", |w| w.ik_s),
        ("WBC: assembly", |w| w.wbc.assembly_s),
        ("WBC: relaxed QP and its check", |w| w.wbc.relaxed_s),
        ("WBC: full QP (fallback)", |w| w.wbc.full_s),
        ("WBC: torques (inverse dynamics)", |w| w.wbc.torques_s),
        ("control chain, rest (ghost, push)", |w| {
            w.control_s - w.ik_s - w.wbc.total_s()
        }),
        ("assistance", |w| w.assistance_s),
        ("operator", |w| w.operator_s),
        ("perception and displayed scene", |w| w.perception_s),
        ("recording (history, scene track)", |w| w.recording_s),
        ("metrics", |w| w.metrics_s),
        ("other", WallTimes::other_s),
        ("**total**", |w| w.total_s),
    ];
    for (name, part) in rows {
        let per_simulated = phases.map(|p| 1e3 * part(&p) / p.simulated_s.max(1e-12));
        let _ = writeln!(
            s,
            "| {name} | {} | {:.1} % |",
            per_simulated.map(|v| format!("{v:.1}")).join(" | "),
            100.0 * part(&whole) / whole.total_s.max(1e-12)
        );
    }
    let _ = writeln!(
        s,
        "| real-time factor | {} | |",
        phases
            .map(|p| format!("{:.2}", p.simulated_s / p.total_s.max(1e-12)))
            .join(" | ")
    );
    let _ = writeln!(
        s,
        "| WBC ticks (full-QP fallbacks) | {} | |",
        phases
            .map(|p| format!("{} ({})", p.wbc_ticks, p.wbc_full_qp_ticks))
            .join(" | ")
    );
    if !wbc_tick_seconds.is_empty() {
        let mut sorted = wbc_tick_seconds.to_vec();
        sorted.sort_by(f64::total_cmp);
        let us = |q: f64| 1e6 * quantile_sorted(&sorted, q);
        let _ = writeln!(
            s,
            "\nWBC tick over the whole trial: p50 {:.0} µs, p90 {:.0} µs, p99 {:.0} µs, max {:.0} µs ({} ticks)",
            us(0.5),
            us(0.9),
            us(0.99),
            us(1.0),
            sorted.len()
        );
    }
    s
}
