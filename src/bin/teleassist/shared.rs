//! What several commands take alike: the plant's name, operator profiles, the trial settings
//! on a plant.

use std::path::PathBuf;

use teleassist::operator::{OperatorProfile, load_profile};
use teleassist::runtime::TrialSettings;
use teleassist::sim::PlantBackend;

use crate::CliError;

/// `--plant`: a backend name.
pub fn parse_plant(name: &str) -> Result<PlantBackend, String> {
    PlantBackend::from_name(name).ok_or_else(|| "expected rapier or mujoco".to_string())
}

/// The default trial settings with the plant on `backend`.
pub fn settings_on(backend: PlantBackend) -> TrialSettings {
    let mut settings = TrialSettings::default();
    settings.plant.backend = backend;
    settings
}

/// The profiles of `--profiles`, one population each (a population named twice is an error).
pub fn load_profiles(paths: &[PathBuf]) -> Result<Vec<OperatorProfile>, CliError> {
    let profiles = paths
        .iter()
        .map(|p| load_profile(p))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, p) in profiles.iter().enumerate() {
        if profiles[..i].iter().any(|q| q.name == p.name) {
            return Err(CliError::argument(
                "--profiles",
                paths[i].display(),
                format!("population `{}` is given twice", p.name),
            ));
        }
    }
    Ok(profiles)
}
