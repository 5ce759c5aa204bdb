//! One trial → one MCAP file (module docs of [`crate::record`]): the samples go through
//! [`SceneStream`] on a Foxglove context whose one sink is the SDK's MCAP writer, into memory,
//! then to the file at once. Chunks are uncompressed (the SDK and `mcap` are built without zstd
//! and lz4).

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use foxglove::{Context, McapWriteOptions};
use serde::{Deserialize, Serialize};

use super::scene::{RecordError, SceneModel, TopicSummary};
use super::stream::SceneStream;
use crate::operator::Method;
use crate::runtime::{TrialOutcome, TrialSetup};

/// What was written (also the expectation file of `scripts/validate_mcap.py`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordSummary {
    pub bytes: u64,
    pub messages: u64,
    /// Log time of the first and last message, ns.
    pub start_ns: u64,
    pub end_ns: u64,
    pub topics: Vec<TopicSummary>,
}

/// A deterministic file name for operator `operator` of population `population` in a trial:
/// `<population>-<operator, 3 digits>-<start pose>-<dc|dc-aa>.mcap` (characters other than
/// ASCII letters, digits and `-` become `_`).
pub fn trial_file_name(
    population: &str,
    operator: u64,
    method: Method,
    outcome: &TrialOutcome,
) -> String {
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    let method = match method {
        Method::Direct => "dc",
        Method::Assisted => "dc-aa",
    };
    format!(
        "{}-{operator:03}-{}-{method}.mcap",
        clean(population),
        clean(&outcome.start_pose)
    )
}

/// Writes the trial (driven by `method`) as MCAP to `path` (temporary file, then rename).
pub fn write_trial_mcap(
    path: &Path,
    setup: &TrialSetup,
    outcome: &TrialOutcome,
    method: Method,
) -> Result<RecordSummary, RecordError> {
    let (bytes, summary) = trial_mcap_bytes(&SceneModel::of(setup)?, outcome, method)?;
    crate::files::write_atomically(path, &bytes).map_err(|e| RecordError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(summary)
}

/// The MCAP bytes of a trial (driven by `method`) recorded with
/// [`Recording::scene`](crate::runtime::Recording::scene), and what they hold.
pub fn trial_mcap_bytes(
    scene_model: &SceneModel,
    outcome: &TrialOutcome,
    method: Method,
) -> Result<(Vec<u8>, RecordSummary), RecordError> {
    let scene = outcome.scene.as_ref().ok_or(RecordError::NoScene)?;
    let history = &outcome.history;
    if scene.len() != history.len() {
        return Err(RecordError::SampleMismatch {
            scene: scene.len(),
            history: history.len(),
        });
    }
    let model = scene_model.model;
    if scene.nq() != model.nq() {
        return Err(RecordError::ConfigurationSize {
            scene: scene.nq(),
            model: model.nq(),
        });
    }
    // A context of its own: trials recorded at once on other threads share nothing.
    let context = Context::new();
    let options = McapWriteOptions::new().compression(None).profile("");
    let writer = context
        .mcap_writer_with_options(options)
        .create(Cursor::new(Vec::new()))?;
    writer.write_metadata(
        "trial",
        BTreeMap::from([
            ("start_pose".into(), outcome.start_pose.clone()),
            ("method".into(), method.name().to_string()),
            ("seed".into(), outcome.seed.to_string()),
            ("completed".into(), outcome.completed.to_string()),
            (
                "time_on_task_s".into(),
                format!("{}", outcome.time_on_task_s),
            ),
            ("time_limit_s".into(), format!("{}", outcome.time_limit_s)),
        ]),
    )?;
    let mut stream = SceneStream::new(&context, scene_model)?;
    for i in 0..history.len() {
        stream.emit(i, history, scene)?;
    }
    let bytes = writer.close()?.into_inner();
    let (start_ns, end_ns) = stream.time_range_ns();
    let summary = RecordSummary {
        bytes: bytes.len() as u64,
        messages: stream.counts().iter().sum(),
        start_ns,
        end_ns,
        topics: stream.topics(),
    };
    Ok((bytes, summary))
}
