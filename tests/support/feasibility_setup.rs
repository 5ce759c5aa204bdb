//! The feasibility scenario's assisted-door set-up, built once per test binary (learning the
//! door's ProMPs takes about a second), and the repository root the tests read files from.

use std::path::PathBuf;
use std::sync::OnceLock;

use teleassist::study::assisted_door::{AssistedDoorSetup, AssistedRunOptions};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn setup() -> &'static AssistedDoorSetup {
    static SETUP: OnceLock<AssistedDoorSetup> = OnceLock::new();
    SETUP.get_or_init(|| {
        AssistedDoorSetup::new(
            &root().join("scenarios/door-feasibility.toml"),
            AssistedRunOptions::default(),
        )
        .expect("feasibility setup")
    })
}
