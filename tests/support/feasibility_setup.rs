//! The feasibility scenario's assisted-door set-up, built once per test binary (learning the
//! door's ProMPs takes about a second).

use std::sync::OnceLock;

use teleassist::runtime::{TrialSettings, TrialSetup};

use super::root;

pub fn setup() -> &'static TrialSetup {
    static SETUP: OnceLock<TrialSetup> = OnceLock::new();
    SETUP.get_or_init(|| {
        TrialSetup::door_assistance(
            &root().join("scenarios/door-feasibility.toml"),
            TrialSettings::default(),
        )
        .expect("feasibility setup")
    })
}

/// The plan `teleassist study scenarios/door-feasibility.toml --operators N --time-limit S`
/// writes in its files (two populations, the three start poses, seed 1, the default plant).
pub fn cli_plan(operators: u64, time_limit_s: f64) -> teleassist::studies::feasibility::StudyPlan {
    teleassist::studies::feasibility::StudyPlan {
        scenario: "scenarios/door-feasibility.toml".into(),
        profiles: vec![
            "operators/expert.toml".into(),
            "operators/novice.toml".into(),
        ],
        populations: vec!["expert".into(), "novice".into()],
        operators,
        seed: 1,
        starts: vec!["left".into(), "centre".into(), "right".into()],
        time_limit_s,
        plant: teleassist::sim::PlantBackend::default(),
    }
}
