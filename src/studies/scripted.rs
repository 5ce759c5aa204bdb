//! The scripted runs of the control chain (`teleassist trial --script NAME`): the robot alone
//! on the floor, one [`Script`] driving it through [`run_trial`], the tracking and balance
//! [`TrialFigures`] measured on the plant at every tick.

use std::path::Path;

use crate::control::{IkSettings, WbcSettings};
use crate::operator::Script;
use crate::runtime::{
    PalmPush, Recording, RunError, TrialFigures, TrialSettings, TrialSetup, TrialSpec, run_trial,
};
use crate::sim::{PlantConfig, Side};

/// Everything a scripted run can be configured with (default: the script's duration, every
/// component at its defaults, the push unknown to the WBC).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScriptOptions {
    /// Simulated seconds (default: [`Script::default_duration`]).
    pub duration: Option<f64>,
    pub ik: IkSettings,
    pub wbc: WbcSettings,
    pub plant: PlantConfig,
    /// Whether the WBC is told about the push (a feed-forward); default false: the push is an
    /// unknown disturbance left to the feedback.
    pub push_known: bool,
    /// Record the wall time of every WBC tick in [`TrialFigures::wbc_tick_seconds`] (for the
    /// benchmark's percentiles).
    pub record_wbc_tick_times: bool,
}

/// Runs `script` on the robot of the URDF at `urdf_path` (module documentation).
pub fn run_script(
    script: Script,
    urdf_path: &Path,
    options: &ScriptOptions,
) -> Result<TrialFigures, RunError> {
    let duration = options.duration.unwrap_or(script.default_duration());
    if !(duration.is_finite() && duration > 0.0) {
        return Err(RunError::Duration(duration));
    }
    let setup = TrialSetup::robot_alone(
        urdf_path,
        TrialSettings {
            ik: options.ik.clone(),
            wbc: options.wbc.clone(),
            plant: options.plant.clone(),
            ..TrialSettings::default()
        },
    )?;
    let spec = TrialSpec {
        // The script measures on after a fall.
        stop_on_fall: false,
        push: script.push().map(|push| PalmPush {
            side: Side::Right,
            force: push.force,
            from_s: push.from_s,
            until_s: push.until_s,
            known_to_wbc: options.push_known,
        }),
        record: Recording {
            wbc_tick_times: options.record_wbc_tick_times,
            ..Recording::default()
        },
        ..TrialSpec::new(&setup.starts[0].name, duration, 0)
    };
    let mut figures = run_trial(&setup, &spec, &mut script.driver())?.figures;
    figures.script = Some(script);
    Ok(figures)
}
