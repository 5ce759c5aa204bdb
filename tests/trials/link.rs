//! The link between the operator's station and the robot (`[link]` of a scenario): the
//! displayed scene at t is the remote scene at t − τ_v; the kinematics stream holds each
//! target for its period and every command arrives τ_c late; the link's general path with no
//! latency is the instant trial, bit for bit.

use nalgebra::{Translation3, Vector3};
use teleassist::assist::GripperAction;
use teleassist::control::{IkTargets, MinimumJerkPose};
use teleassist::operator::{Command, DisplayedScene, Operator};
use teleassist::pose::Pose;
use teleassist::runtime::{
    TrialOutcome, TrialSample, TrialSettings, TrialSetup, TrialSpec, run_trial,
};
use teleassist::scenario::LinkSpec;
use teleassist::sim::Side;

use crate::support::root;

/// A reach of the operated palm 8 cm forward and up from where it stands, planned in advance
/// (blind to the scene), with a gripper close and open; records what it was shown.
struct BlindReach {
    side: Side,
    reach: Option<MinimumJerkPose>,
    close_s: f64,
    open_s: f64,
    seen: Vec<(f64, Pose, f64)>,
}

impl BlindReach {
    fn new(side: Side) -> BlindReach {
        BlindReach {
            side,
            reach: None,
            close_s: 0.5,
            open_s: 0.8,
            seen: Vec::new(),
        }
    }

    fn target_at(&self, t: f64) -> Pose {
        self.reach.expect("begun").sample(t - 0.1).pose
    }
}

impl Operator for BlindReach {
    fn begin(&mut self, scene: &DisplayedScene<'_>) {
        let start = scene.palm;
        let end = Translation3::from(Vector3::new(0.08, 0.0, 0.05)) * start;
        self.reach = Some(MinimumJerkPose {
            start,
            end,
            duration: 0.8,
        });
    }

    fn act(&mut self, scene: &DisplayedScene<'_>) -> Command {
        let t = scene.time_s;
        self.seen.push((t, scene.palm, scene.eye.x));
        let reach = self.reach.expect("begun");
        let gripper = if (t - self.close_s).abs() < 1e-9 {
            Some(GripperAction::Close)
        } else if (t - self.open_s).abs() < 1e-9 {
            Some(GripperAction::Open)
        } else {
            None
        };
        Command::Stream {
            targets: IkTargets::palm(self.side, reach.sample(t - 0.1).to_target()),
            gripper,
        }
    }
}

fn door_world(link: LinkSpec) -> TrialSetup {
    let mut setup = TrialSetup::door_world(
        &root().join("scenarios/door-feasibility.toml"),
        TrialSettings::default(),
    )
    .expect("door world");
    setup.scenario.as_mut().expect("a scenario").link = link;
    setup
}

/// Whether two histories are the same bits (their debug text: shortest round-trip decimals,
/// and a NaN margin equal to a NaN), with the first difference.
fn same_history(a: &[TrialSample], b: &[TrialSample]) -> Result<(), String> {
    let text = |s: &TrialSample| format!("{s:?}");
    match a.iter().zip(b).position(|(x, y)| text(x) != text(y)) {
        Some(i) => Err(format!("sample {i}:\n{:?}\n{:?}", a[i], b[i])),
        None if a.len() != b.len() => Err(format!("lengths {} and {}", a.len(), b.len())),
        None => Ok(()),
    }
}

fn run(link: LinkSpec) -> (TrialOutcome, BlindReach) {
    let setup = door_world(link);
    let (_, start) = setup.start("centre").expect("centre start");
    let mut driver = BlindReach::new(setup.hand_at(start));
    let mut spec = TrialSpec::new("centre", 1.2, 1);
    spec.record.history = true;
    let outcome = run_trial(&setup, &spec, &mut driver).expect("runs");
    (outcome, driver)
}

#[test]
fn the_displayed_scene_at_t_is_the_remote_scene_at_t_minus_the_video_latency() {
    let (instant, shown_now) = run(LinkSpec::INSTANT);
    let (late, shown_late) = run(LinkSpec {
        video_latency_s: 0.14,
        ..LinkSpec::INSTANT
    });
    // A blind driver's commands do not depend on what it sees: the robot moves the same.
    same_history(&instant.history, &late.history).unwrap();
    assert_eq!(shown_now.seen.len(), shown_late.seen.len());
    // 0.14 s is 28 control ticks of 5 ms; before them the first view shows.
    let lag = 28;
    for (k, (t, palm, eye_x)) in shown_late.seen.iter().enumerate() {
        let (_, palm_then, eye_then) = shown_now.seen[k.saturating_sub(lag)];
        assert_eq!((*palm, *eye_x), (palm_then, eye_then), "at {t} s");
    }
    // And the robot did move meanwhile: the delay is visible.
    let (_, end_now, _) = shown_now.seen.last().unwrap();
    let (_, end_late, _) = shown_late.seen.last().unwrap();
    assert!((end_now.translation.vector - end_late.translation.vector).norm() > 1e-4);
}

#[test]
fn the_stream_holds_each_target_for_its_period_and_commands_arrive_late() {
    let (outcome, driver) = run(LinkSpec {
        video_latency_s: 0.0,
        command_latency_s: 0.05,
        command_rate_hz: Some(10.0),
        ..LinkSpec::INSTANT
    });
    let history = &outcome.history;
    assert!(history.len() > 50);
    for sample in history.iter().filter(|s| s.time_s >= 0.05 + 1e-9) {
        // Sent at the last 0.1 s mark at or before t − τ_c.
        let sent = ((sample.time_s - 0.05) / 0.1 + 1e-9).floor() * 0.1;
        let expected = driver.target_at(sent);
        let got = sample.palm_target;
        assert!(
            (got.translation.vector - expected.translation.vector).norm() < 1e-12
                && got.rotation.angle_to(&expected.rotation) < 1e-12,
            "at {} s the robot holds {got:?}, sent at {sent} s: {expected:?}",
            sample.time_s
        );
    }
    // The gripper's close and open arrive 0.05 s after they were made.
    assert_eq!(outcome.attempts.len(), 1, "{:?}", outcome.attempts);
    let attempt = &outcome.attempts[0];
    assert!((attempt.closed_at_s - 0.55).abs() < 1e-9, "{attempt:?}");
    assert!((attempt.opened_at_s.expect("opened") - 0.85).abs() < 1e-9);
}

#[test]
fn a_link_without_latency_whose_stream_sends_every_tick_is_the_instant_trial() {
    let (instant, _) = run(LinkSpec::INSTANT);
    let (streamed, _) = run(LinkSpec {
        command_rate_hz: Some(1000.0),
        ..LinkSpec::INSTANT
    });
    same_history(&instant.history, &streamed.history).unwrap();
    assert_eq!(instant.attempts, streamed.attempts);
}

#[test]
fn capturing_sending_and_receiving_allocate_nothing() {
    use teleassist::runtime::link::{Link, Message, RemoteView};
    let view = RemoteView::blank(nalgebra::DVector::zeros(38));
    // Latencies that are not whole control ticks, and a stream slower than the control rate.
    let spec = LinkSpec {
        video_latency_s: 0.1437,
        command_latency_s: 0.0521,
        command_rate_hz: Some(10.0),
        ..LinkSpec::INSTANT
    };
    let mut link = Link::new(&spec, 1e-3, 5, view);
    let targets = IkTargets::default();
    let ((), allocations, _) = crate::support::counting_alloc::measure(|| {
        for tick in (0..20_000).step_by(5) {
            let shown = link.capture(tick, |v| v.ghost_q[0] = tick as f64);
            assert!(shown.ghost_q[0] <= tick as f64);
            let grip = (tick % 35 == 0).then_some(GripperAction::Close);
            link.send(tick, targets, grip);
            while let Some(message) = link.receive(tick) {
                assert!(matches!(message, Message::Targets(_) | Message::Gripper(_)));
            }
        }
    });
    assert_eq!(allocations, 0, "the link allocated {allocations} times");
}

/// The hand drawn `registration_error_sd_m` off the real one: a persistent offset per trial,
/// invisible in what the robot does (the blind driver's robot moves the same), of the stated
/// spread over trials.
#[test]
fn the_display_draws_each_hand_off_by_the_trials_registration_error() {
    let sd = 0.02;
    let registered = LinkSpec {
        registration_error_sd_m: sd,
        ..LinkSpec::INSTANT
    };
    let (instant, _) = run(LinkSpec::INSTANT);
    let (off, shown) = run(registered);
    same_history(&instant.history, &off.history).unwrap();
    // History samples are every 4th control tick; the scene seen at the same tick.
    let offsets: Vec<Vector3<f64>> = off
        .history
        .iter()
        .map(|sample| {
            let (_, palm, _) = shown
                .seen
                .iter()
                .find(|(t, _, _)| (t - sample.time_s).abs() < 1e-9)
                .expect("seen at every control tick");
            palm.translation.vector - sample.palm.translation.vector
        })
        .collect();
    let first = offsets[0];
    assert!(first.norm() > 1e-4, "{first:?}");
    assert!(offsets.iter().all(|o| (o - first).norm() < 1e-12));
    // Over trials (seeds), each axis spreads by the stated SD.
    let setup = door_world(registered);
    let (_, start) = setup.start("centre").expect("centre start");
    let side = setup.hand_at(start);
    let draws: Vec<f64> = (1..=150)
        .flat_map(|seed| {
            let mut driver = BlindReach::new(side);
            let mut spec = TrialSpec::new("centre", 0.005, seed);
            spec.record.history = true;
            let outcome = run_trial(&setup, &spec, &mut driver).expect("runs");
            let offset =
                driver.seen[0].1.translation.vector - outcome.history[0].palm.translation.vector;
            [offset.x, offset.y, offset.z]
        })
        .collect();
    let n = draws.len() as f64;
    let mean = draws.iter().sum::<f64>() / n;
    let rms = (draws.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    // 450 normal draws: the RMS is within 10 % of σ with probability above 0.99.
    assert!(mean.abs() < 4.0 * sd / n.sqrt(), "mean {mean}");
    assert!((rms / sd - 1.0).abs() < 0.1, "rms {rms} for sd {sd}");
}
