//! What several commands take alike: the plant's name, operator profiles, the trial settings
//! on a plant, the live view of a trial.

use std::path::PathBuf;

use clap::ValueEnum;
use teleassist::operator::{OperatorProfile, load_profile};
use teleassist::record::{self, LiveOptions, LivePace, LiveView, SceneModel};
use teleassist::runtime::{TrialSettings, TrialSetup};
use teleassist::sim::PlantBackend;
use teleassist::studies::feasibility::TimeOnTask;
use teleassist::studies::operator_trial::{
    OperatorTrial, OperatorTrialSpec, run_operator_trial, run_operator_trial_observed,
};

use crate::CliError;

/// `--plant`: a backend name.
pub fn parse_plant(name: &str) -> Result<PlantBackend, String> {
    PlantBackend::from_name(name).ok_or_else(|| "expected rapier or mujoco".to_string())
}

/// `--time-on-task`: how a trial not completed counts.
pub fn parse_time_on_task(name: &str) -> Result<TimeOnTask, String> {
    TimeOnTask::parse(name).ok_or_else(|| {
        "expected completed (the mean over completed trials) or limit (a trial not completed counts as the time limit)".to_string()
    })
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

/// `--live`: serve an operator's trial to the Foxglove app while it runs.
#[derive(clap::Args, Debug, Clone)]
pub struct LiveArgs {
    /// Serve the operator trial live to the Foxglove app while it runs, on the SDK's WebSocket
    /// server at ADDR (default 127.0.0.1:8765; port 0 picks a free one): the topics of
    /// `--record`. Open it in Foxglove with "Open connection" → "Foxglove WebSocket".
    #[arg(
        long,
        value_name = "ADDR",
        num_args = 0..=1,
        default_missing_value = record::DEFAULT_LIVE_ADDR
    )]
    pub live: Option<String>,
    /// With `--live`: real-time (one simulated second per wall second) or fast (as fast as
    /// the trial runs).
    #[arg(long, requires = "live", default_value = "real-time")]
    pub live_pace: LivePaceArg,
    /// With `--live`: how long to wait for a viewer before the trial starts (0: start at once)
    /// and for the viewers to leave after it ends, s.
    #[arg(long, requires = "live", default_value_t = 30.0)]
    pub live_wait: f64,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum LivePaceArg {
    RealTime,
    Fast,
}

impl LiveArgs {
    /// Runs an operator's trial, served live when `--live` is given (the trial's result is the
    /// same either way).
    pub fn run(
        &self,
        setup: &TrialSetup,
        spec: &OperatorTrialSpec,
    ) -> Result<OperatorTrial, CliError> {
        let Some(addr) = &self.live else {
            return Ok(run_operator_trial(setup, spec)?);
        };
        let live_error = |e: &dyn std::fmt::Display| CliError::argument("--live", addr, e);
        let (host, port) = addr
            .rsplit_once(':')
            .and_then(|(host, port)| Some((host, port.parse::<u16>().ok()?)))
            .filter(|(host, _)| !host.is_empty())
            .ok_or_else(|| live_error(&"expected HOST:PORT, e.g. 127.0.0.1:8765"))?;
        if !(self.live_wait.is_finite() && self.live_wait >= 0.0) {
            return Err(CliError::argument(
                "--live-wait",
                self.live_wait,
                "expected seconds, 0 or more",
            ));
        }
        let options = LiveOptions {
            host: host.to_string(),
            port,
            pace: match self.live_pace {
                LivePaceArg::RealTime => LivePace::RealTime,
                LivePaceArg::Fast => LivePace::Fast,
            },
        };
        let scene = SceneModel::of(setup).map_err(|e| live_error(&e))?;
        let mut view = LiveView::start(&scene, &options).map_err(|e| live_error(&e))?;
        println!(
            "live view                   {} (Foxglove: Open connection → Foxglove WebSocket); \
             waiting up to {} s for a viewer",
            view.url(),
            self.live_wait
        );
        use std::io::Write as _;
        let _ = std::io::stdout().flush();
        if !view.wait_for_viewer(self.live_wait) {
            println!("live view                   no viewer yet: the trial starts");
        }
        let spec = OperatorTrialSpec {
            record_scene: true,
            ..spec.clone()
        };
        let trial = run_operator_trial_observed(setup, &spec, &mut view)?;
        let topics = view.finish(self.live_wait).map_err(|e| live_error(&e))?;
        println!(
            "live served                 {}",
            topics
                .iter()
                .map(|t| format!("{} {}", t.topic, t.messages))
                .collect::<Vec<_>>()
                .join(", ")
        );
        Ok(trial)
    }
}
