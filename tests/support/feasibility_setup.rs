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
