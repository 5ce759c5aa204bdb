//! MCAP recording (src/record): a recorded DC-AA trial read back with the `mcap`
//! crate has the channels, schemas and message counts the trial implies, and its Foxglove
//! messages decode with the protobuf types; the same trial gives
//! the same bytes; hostile and truncated files are errors, and a tiny file claiming a huge
//! record allocates nothing large; sampling the scene allocates nothing.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use foxglove::messages::{FrameTransforms, SceneUpdate};
use prost::Message as _;
use prost_types::FileDescriptorSet;
use teleassist::assist::{AssistState, OperatorInput};
use teleassist::operator::{Method, load_profile};
use teleassist::record::read::McapReadErrorKind;
use teleassist::record::{
    RecordSummary, SceneModel, inspect_mcap, trial_file_name, trial_mcap_bytes, write_trial_mcap,
};
use teleassist::runtime::{SceneTrack, TrialOutcome};
use teleassist::studies::operator_trial::{
    OperatorTrial, OperatorTrialSpec, operator_trial_spec, run_operator_trial,
};

use crate::support::counting_alloc::measure;
use crate::support::feasibility_setup::setup;
use crate::support::root;

fn spec(method: Method, limit_s: f64) -> OperatorTrialSpec {
    let profile = load_profile(&root().join("operators/expert.toml")).expect("expert profile");
    OperatorTrialSpec {
        time_limit_s: Some(limit_s),
        record_scene: true,
        ..operator_trial_spec(&profile, 1, "right", method)
    }
}

/// An 8 s DC-AA trial from the right (long enough for the preview) and its file.
fn recorded() -> &'static (OperatorTrial, Vec<u8>, RecordSummary) {
    static RECORDED: OnceLock<(OperatorTrial, Vec<u8>, RecordSummary)> = OnceLock::new();
    RECORDED.get_or_init(|| {
        let trial = run_operator_trial(setup(), &spec(Method::Assisted, 8.0)).expect("trial");
        let scene = SceneModel::of(setup()).expect("scene model");
        let (bytes, summary) =
            trial_mcap_bytes(&scene, &trial.outcome, trial.method).expect("recording");
        (trial, bytes, summary)
    })
}

/// Messages per topic the trial implies: per sample on /tf, /operator/input and
/// /assistance/state; once for the robot, the yellow ghost and the door; the gray ghost on
/// each change of "previewing with a preview"; the splines on each change of the preview
/// shown while previewing, executing or in the affordance phase.
fn expected_counts(o: &TrialOutcome) -> BTreeMap<&'static str, u64> {
    let scene = o.scene.as_ref().expect("scene kept");
    let n = o.history.len() as u64;
    let mut gray = 0;
    let mut splines = 0;
    let (mut gray_was, mut splines_were) = (false, None);
    for (i, h) in o.history.iter().enumerate() {
        let plan = scene.plan_at(i);
        let gray_now = h.state == AssistState::Previewing && plan.is_some();
        gray += u64::from(gray_now != gray_was);
        gray_was = gray_now;
        let shown = plan.filter(|_| {
            matches!(
                h.state,
                AssistState::Previewing | AssistState::Executing | AssistState::Affordance
            )
        });
        splines += u64::from(shown != splines_were);
        splines_were = shown;
    }
    BTreeMap::from([
        ("/tf", n),
        ("/robot", 1),
        ("/ghost/yellow", 1),
        ("/ghost/gray", gray),
        ("/door", 1),
        ("/splines", splines),
        ("/operator/input", n),
        ("/assistance/state", n),
    ])
}

fn schema_of(topic: &str) -> &'static str {
    match topic {
        "/tf" => "foxglove.FrameTransforms",
        "/operator/input" => "teleassist.OperatorInput",
        "/assistance/state" => "teleassist.AssistanceState",
        _ => "foxglove.SceneUpdate",
    }
}

#[test]
fn recorded_trial_reads_back_with_the_channels_schemas_and_counts_of_the_trial() {
    let (trial, bytes, summary) = recorded();
    let outcome = &trial.outcome;
    let scene = outcome.scene.as_ref().expect("scene kept");
    assert_eq!(scene.len(), outcome.history.len());
    assert_eq!(outcome.history.len(), 400, "8 s at 50 Hz");
    // The trial got as far as a preview, so the gray ghost and the splines are exercised.
    assert!(scene.plan_count() >= 1, "{}", trial.render());
    let expected = expected_counts(outcome);
    assert!(expected["/ghost/gray"] >= 1);

    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut tf_times = Vec::new();
    for message in mcap::MessageStream::new(bytes).expect("stream") {
        let m = message.expect("message");
        let topic = m.channel.topic.clone();
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert_eq!(schema.name, schema_of(&topic), "{topic}");
        // Foxglove's types in the SDK's protobuf schemas, ours in JSON.
        if topic.starts_with("/operator") || topic.starts_with("/assistance") {
            assert_eq!(schema.encoding, "jsonschema");
            assert_eq!(m.channel.message_encoding, "json");
            let json: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON message");
            if topic == "/operator/input" {
                assert!(json["hand"]["orientation"]["w"].is_number());
            }
        } else {
            assert_eq!(schema.encoding, "protobuf");
            assert_eq!(m.channel.message_encoding, "protobuf");
            // The schema is a FileDescriptorSet naming the type.
            let descriptors = FileDescriptorSet::decode(&schema.data[..]).expect("descriptors");
            assert!(!descriptors.file.is_empty(), "{topic}");
        }
        if topic == "/tf" {
            tf_times.push(m.log_time);
            let tf = FrameTransforms::decode(&m.data[..]).expect("FrameTransforms");
            let n = tf.transforms.len();
            // Robot and yellow ghost bodies, leaf and handle (and gray ghost bodies).
            let bodies = setup().model.n_bodies();
            assert!(n == 2 * bodies + 2 || n == 3 * bodies + 2, "{n} transforms");
            assert!(tf.transforms.iter().all(|t| t.parent_frame_id == "world"));
            let stamp = tf.transforms[0].timestamp.expect("timestamp");
            assert_eq!(stamp.total_nanos(), m.log_time);
        } else if topic != "/operator/input" && topic != "/assistance/state" {
            let update = SceneUpdate::decode(&m.data[..]).expect("SceneUpdate");
            assert!(
                !update.entities.is_empty() || !update.deletions.is_empty(),
                "{topic}: an empty scene update"
            );
            if topic == "/robot" {
                assert!(
                    update
                        .entities
                        .iter()
                        .all(|e| e.frame_id.starts_with("robot/"))
                );
            }
        }
        *counts.entry(topic).or_default() += 1;
    }
    let expected_strings: BTreeMap<String, u64> =
        expected.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    assert_eq!(counts, expected_strings);
    // Log time is the history's simulated time.
    let history_ns: Vec<u64> = outcome
        .history
        .iter()
        .map(|h| (h.time_s * 1e9).round() as u64)
        .collect();
    assert_eq!(tf_times, history_ns);

    // The summary section agrees, and so does what the writer says it wrote.
    let index = mcap::Summary::read(bytes)
        .expect("summary")
        .expect("a summary section");
    let stats = index.stats.as_ref().expect("statistics");
    assert_eq!(stats.message_count, expected.values().sum::<u64>());
    assert_eq!(index.channels.len(), 8);
    assert_eq!(index.schemas.len(), 4);
    assert_eq!(summary.bytes, bytes.len() as u64);
    for t in &summary.topics {
        assert_eq!(t.messages, expected[t.topic.as_str()], "{}", t.topic);
        assert_eq!(t.schema, schema_of(&t.topic));
    }

    // The project's own reader for user files sees the same.
    let info = inspect_mcap(&bytes[..], bytes.len() as u64, "recorded.mcap").expect("info");
    assert_eq!(info.messages, stats.message_count);
    for (topic, n) in &expected {
        let c = info.channel(topic).expect("channel");
        assert_eq!(c.messages, *n, "{topic}");
        assert_eq!(
            info.schema_of(c).map(|s| s.name.as_str()),
            Some(schema_of(topic))
        );
    }
    assert_eq!(info.end_ns, history_ns.last().copied());
    assert_eq!(info.metadata, vec!["trial".to_string()]);
}

#[test]
fn the_same_trial_recorded_twice_gives_identical_bytes_and_a_file() {
    let scene = SceneModel::of(setup()).expect("scene model");
    let record = || {
        let o = run_operator_trial(setup(), &spec(Method::Direct, 2.0)).expect("trial");
        (
            trial_mcap_bytes(&scene, &o.outcome, o.method)
                .expect("recording")
                .0,
            o,
        )
    };
    let (a, o) = record();
    let (b, _) = record();
    assert!(a == b, "two recordings of one trial differ");
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir
        .path()
        .join(trial_file_name("expert", 1, o.method, &o.outcome));
    assert_eq!(
        path.file_name().and_then(|n| n.to_str()),
        Some("expert-001-right-dc.mcap")
    );
    let summary = write_trial_mcap(&path, setup(), &o.outcome, o.method).expect("written");
    assert_eq!(std::fs::read(&path).expect("file"), a);
    assert_eq!(summary.bytes, a.len() as u64);
    // No scene kept: a clear error, nothing written.
    let mut bare = o.outcome.clone();
    bare.scene = None;
    let other = dir.path().join("bare.mcap");
    assert!(write_trial_mcap(&other, setup(), &bare, o.method).is_err());
    assert!(!other.exists());
}

#[test]
fn truncated_and_corrupted_files_are_errors_not_panics() {
    let (_, bytes, _) = recorded();
    // Every cut in the first 4 KiB and a sample of cuts further on.
    let cuts = (0..4096).chain((4096..bytes.len()).step_by(7919));
    for cut in cuts {
        let part = &bytes[..cut];
        let result = inspect_mcap(part, part.len() as u64, "cut.mcap");
        assert!(result.is_err(), "a file cut at {cut} bytes was accepted");
    }
    // Flipped bytes: any outcome but a panic (some flips land in message data).
    let mut flipped = bytes[..20_000.min(bytes.len())].to_vec();
    for i in (0..flipped.len()).step_by(97) {
        flipped[i] ^= 0xA5;
        let _ = inspect_mcap(&flipped[..], flipped.len() as u64, "flipped.mcap");
        flipped[i] ^= 0xA5;
    }
    let e = inspect_mcap(&b"not an mcap file"[..], 16, "text.mcap").expect_err("not MCAP");
    assert!(e.to_string().starts_with("text.mcap: "), "{e}");
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

#[test]
fn a_tiny_file_claiming_a_huge_record_allocates_nothing_large() {
    // Magic, then a header record (opcode 1) whose length says 2^62 bytes: 17 bytes in all.
    let mut file = MAGIC.to_vec();
    file.push(0x01);
    file.extend_from_slice(&(1u64 << 62).to_le_bytes());
    assert_eq!(file.len(), 17);
    let (result, _, largest) = measure(|| inspect_mcap(&file[..], 17, "huge.mcap"));
    let e = result.expect_err("a record longer than the file");
    assert!(e.to_string().starts_with("huge.mcap: "), "{e}");
    assert!(largest < 1 << 20, "allocated {largest} bytes at once");
}

#[test]
fn a_compressed_chunk_is_named_as_unsupported() {
    // Magic, an empty header, then a chunk (opcode 6) whose compression is "zstd".
    let mut file = MAGIC.to_vec();
    let record = |file: &mut Vec<u8>, opcode: u8, body: &[u8]| {
        file.push(opcode);
        file.extend_from_slice(&(body.len() as u64).to_le_bytes());
        file.extend_from_slice(body);
    };
    record(&mut file, 0x01, &[0; 8]);
    let mut chunk = Vec::new();
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message start time
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message end time
    chunk.extend_from_slice(&4u64.to_le_bytes()); // uncompressed size
    chunk.extend_from_slice(&0u32.to_le_bytes()); // uncompressed CRC (0: none)
    chunk.extend_from_slice(&4u32.to_le_bytes());
    chunk.extend_from_slice(b"zstd");
    chunk.extend_from_slice(&4u64.to_le_bytes());
    chunk.extend_from_slice(&[1, 2, 3, 4]);
    record(&mut file, 0x06, &chunk);
    let e = inspect_mcap(&file[..], file.len() as u64, "zstd.mcap").expect_err("compressed");
    assert_eq!(
        e.kind,
        McapReadErrorKind::UnsupportedCompression("zstd".into()),
        "{e}"
    );
    assert!(e.to_string().contains("zstd"), "{e}");
}

#[test]
fn sampling_the_scene_allocates_nothing() {
    let model = &setup().model;
    let nq = model.nq();
    let q = vec![0.0; nq];
    let mut track = SceneTrack::with_capacity(nq, 100);
    let door = teleassist::sim::DoorState {
        opening_angle_rad: 0.0,
        opening_rate_rad_per_s: 0.0,
        handle_angle_rad: 0.0,
        handle_rate_rad_per_s: 0.0,
        latched: true,
        leaf_pose: nalgebra::Isometry3::identity(),
        handle_pose: nalgebra::Isometry3::identity(),
        grip_start: nalgebra::Point3::origin(),
        grip_end: nalgebra::Point3::origin(),
        grasp_pose: nalgebra::Isometry3::identity(),
        marker_pose: nalgebra::Isometry3::identity(),
    };
    let input = OperatorInput::hand_only(nalgebra::Isometry3::identity());
    let ((), allocations, _) = measure(|| {
        for _ in 0..100 {
            track.push(&q, &q, &door, &input, None);
        }
    });
    assert_eq!(track.len(), 100);
    assert_eq!(allocations, 0, "sampling allocated {allocations} times");
}

#[test]
fn the_fuzz_seeds_are_read_without_panics() {
    // Among them `chunk_record_overrun.mcap`: a record longer than its uncompressed chunk,
    // on which mcap 0.26's own in-chunk reader underflows (the fuzz target's first find).
    let dir = root().join("fuzz/seeds/mcap_reader");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).expect("seeds") {
        let path = entry.expect("entry").path();
        let bytes = std::fs::read(&path).expect("seed");
        let name = path.display().to_string();
        match inspect_mcap(&bytes[..], bytes.len() as u64, &name) {
            Ok(info) => assert!(name.contains("small_"), "{name} accepted: {info:?}"),
            Err(e) => assert!(e.to_string().starts_with(&name), "{e}"),
        }
        seen += 1;
    }
    assert!(seen >= 5);
}

#[test]
fn a_live_view_serves_the_recordings_messages_and_leaves_the_trial_as_it_was() {
    use teleassist::record::{LiveOptions, LivePace, LiveView};
    use teleassist::studies::operator_trial::run_operator_trial_observed;

    let scene = SceneModel::of(setup()).expect("scene model");
    let options = LiveOptions {
        host: "127.0.0.1".into(),
        port: 0,
        pace: LivePace::Fast,
    };
    let mut view = LiveView::start(&scene, &options).expect("a server on a free loopback port");
    assert!(view.url().starts_with("ws://127.0.0.1:"));
    assert!(!view.wait_for_viewer(0.0), "nobody is watching");
    let spec = spec(Method::Assisted, 3.0);
    let live = run_operator_trial_observed(setup(), &spec, &mut view).expect("live trial");
    let served = view.finish(0.0).expect("served");
    let plain = run_operator_trial(setup(), &spec).expect("trial");
    let simulated = |o: &TrialOutcome| {
        let mut f = o.figures.clone();
        (f.wbc_wall_seconds, f.wall_seconds, f.real_time_factor) = (0.0, 0.0, 0.0);
        f
    };
    assert_eq!(simulated(&live.outcome), simulated(&plain.outcome));
    assert_eq!(live.outcome.history_csv(), plain.outcome.history_csv());
    assert_eq!(live.operator_log, plain.operator_log);
    // The live topics are the recording's, message for message.
    let (_, recorded) = trial_mcap_bytes(&scene, &plain.outcome, plain.method).expect("recording");
    assert_eq!(served, recorded.topics);
}

#[test]
fn the_foxglove_layout_shows_the_recordings_topics() {
    let text =
        std::fs::read_to_string(root().join("scripts/foxglove-layout.json")).expect("layout");
    let layout: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let panels = layout["configById"].as_object().expect("panels");
    let three_d = panels
        .iter()
        .find(|(id, _)| id.starts_with("3D!"))
        .map(|(_, config)| config)
        .expect("a 3D panel");
    assert_eq!(three_d["followTf"], "world");
    let shown: Vec<&str> = three_d["topics"]
        .as_object()
        .expect("topics")
        .keys()
        .map(String::as_str)
        .collect();
    for (topic, schema) in teleassist::record::TOPICS {
        if schema.starts_with("foxglove.") {
            assert!(shown.contains(&topic), "{topic} is not in the 3D panel");
        }
    }
    // Every message path a panel plots names a topic of the recording.
    let mut paths = Vec::new();
    for config in panels.values() {
        for p in config["paths"].as_array().into_iter().flatten() {
            paths.push(p["value"].as_str().expect("path").to_string());
        }
        if let Some(p) = config["topicPath"].as_str() {
            paths.push(p.to_string());
        }
    }
    assert!(!paths.is_empty());
    for path in &paths {
        let topic = path.split('.').next().unwrap_or_default();
        assert!(
            teleassist::record::TOPICS.iter().any(|(t, _)| *t == topic),
            "{path}: no such topic"
        );
    }
    // Every panel the layout places is configured.
    let placed = text.matches("\"first\": \"").count() + text.matches("\"second\": \"").count();
    assert_eq!(placed, panels.len());
}
