//! Laws of the assistance interface's state machine over random input sequences (DESIGN §5.5).

use proptest::prelude::*;
use teleassist::assist::{
    AssistState, AssistanceInterface, Cause, ReferenceLength, Signal, is_allowed_transition,
};

/// One tick of operator and robot input: maybe a signal, always a joystick tilt.
#[derive(Debug, Clone)]
struct Tick {
    signal: Option<Signal>,
    tilt: f64,
}

fn reference() -> impl Strategy<Value = ReferenceLength> {
    (0usize..300, 0usize..200, 0.0f64..5.0).prop_map(|(promp, template, rate)| ReferenceLength {
        promp_samples: promp,
        template_samples: template,
        samples_per_tick: rate,
    })
}

fn signal() -> impl Strategy<Value = Signal> {
    // Weighted toward the forward path so that sequences reach execution and the end
    // (`random_sequences_cover_every_state` checks that they do).
    prop_oneof![
        3 => Just(Signal::ObjectDetected),
        1 => Just(Signal::ObjectLost),
        3 => Just(Signal::AssistPressed),
        3 => Just(Signal::MotionStarted),
        3 => reference().prop_map(Signal::PredictionReady),
        1 => Just(Signal::Ambiguous),
        3 => Just(Signal::Accept),
        1 => Just(Signal::Reject),
        1 => Just(Signal::Exit),
    ]
}

fn ticks() -> impl Strategy<Value = Vec<Tick>> {
    let tilt = prop_oneof![
        Just(0.0),
        Just(1.0),
        0.0f64..1.0,
        -1.0f64..2.0,
        Just(f64::NAN)
    ];
    // Signals are sparse, as in a trial: most ticks only move the joystick.
    let tick = (proptest::option::weighted(0.3, signal()), tilt)
        .prop_map(|(signal, tilt)| Tick { signal, tilt });
    proptest::collection::vec(tick, 0..400)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn only_design_transitions_happen_and_progress_is_monotone(ticks in ticks()) {
        let mut interface = AssistanceInterface::new();
        for (k, input) in ticks.iter().enumerate() {
            let tick = k as u64;
            let before = (interface.state(), interface.progress(), interface.reference_index());
            if let Some(signal) = input.signal {
                let _ = interface.signal(tick, signal);
            }
            let after_signal = interface.progress();
            let reference_before = interface.reference_index();
            interface.advance(tick, input.tilt);
            let progress = interface.progress();
            prop_assert!((0.0..=1.0).contains(&progress), "progress {}", progress);
            // Progress only moves forward while the same reference plays (a reset happens
            // only with a new prediction or an exit, both through a signal).
            if input.signal.is_none() && interface.state() == before.0 {
                prop_assert!(progress >= before.1, "progress fell from {} to {}", before.1, progress);
            }
            prop_assert!(progress >= after_signal || interface.state() == AssistState::Disengaged);
            // Zero (or invalid) tilt holds the reference still.
            let holds_still = input.tilt.is_nan() || input.tilt <= 0.0;
            if holds_still && reference_before.is_some() {
                prop_assert_eq!(interface.reference_index(), reference_before);
            }
        }
        for event in interface.events() {
            prop_assert!(
                is_allowed_transition(event.from, event.to),
                "{:?} → {:?} ({:?})", event.from, event.to, event.cause
            );
        }
        // Ticks of events never go back in time.
        prop_assert!(interface.events().windows(2).all(|w| w[0].tick <= w[1].tick));
    }

    #[test]
    fn exit_always_reaches_disengaged(ticks in ticks()) {
        let mut interface = AssistanceInterface::new();
        for (k, input) in ticks.iter().enumerate() {
            if let Some(signal) = input.signal {
                let _ = interface.signal(k as u64, signal);
            }
            interface.advance(k as u64, input.tilt);
        }
        let _ = interface.signal(ticks.len() as u64, Signal::Exit);
        prop_assert_eq!(interface.state(), AssistState::Disengaged);
        prop_assert_eq!(interface.progress(), 0.0);
        prop_assert!(interface.reference_index().is_none());
    }

    #[test]
    fn full_tilt_plays_the_reference_in_its_own_time(
        promp in 1usize..300,
        template in 0usize..200,
        rate in 0.05f64..3.0,
    ) {
        let mut interface = AssistanceInterface::new();
        let reference = ReferenceLength { promp_samples: promp, template_samples: template, samples_per_tick: rate };
        for signal in [
            Signal::ObjectDetected,
            Signal::AssistPressed,
            Signal::MotionStarted,
            Signal::PredictionReady(reference),
            Signal::Accept,
        ] {
            prop_assert!(interface.signal(0, signal).is_ok_and(|e| e.is_some()), "{:?}", signal);
        }
        let mut tick = 1;
        while interface.state() != AssistState::Done && tick < 100_000 {
            interface.advance(tick, 1.0);
            tick += 1;
        }
        prop_assert_eq!(interface.state(), AssistState::Done);
        // The play head covers total − 1 samples at `rate` per tick, plus at most one tick for
        // passing through `Affordance`.
        let expected = ((promp + template - 1) as f64 / rate).ceil();
        let taken = (tick - 1) as f64;
        prop_assert!(taken >= expected && taken <= expected + 2.0, "{} ticks, expected {}", taken, expected);
        let went_through_template = interface.events().iter().any(|e| e.cause == Cause::ReachedTemplate);
        prop_assert_eq!(went_through_template, template > 0);
    }
}

#[test]
fn random_sequences_cover_every_state() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    );
    let mut reached = std::collections::BTreeSet::new();
    for _ in 0..200 {
        let ticks = ticks().new_tree(&mut runner).unwrap().current();
        let mut interface = AssistanceInterface::new();
        for (k, input) in ticks.iter().enumerate() {
            if let Some(signal) = input.signal {
                let _ = interface.signal(k as u64, signal);
            }
            interface.advance(k as u64, input.tilt);
            reached.insert(interface.state());
        }
    }
    assert_eq!(reached.len(), 8, "states reached: {reached:?}");
}

#[test]
fn reject_returns_to_generating_and_a_new_prediction_previews_again() {
    let reference = ReferenceLength {
        promp_samples: 50,
        template_samples: 10,
        samples_per_tick: 1.0,
    };
    let mut interface = AssistanceInterface::new();
    for signal in [
        Signal::ObjectDetected,
        Signal::AssistPressed,
        Signal::MotionStarted,
        Signal::Ambiguous,
        Signal::PredictionReady(reference),
        Signal::Reject,
    ] {
        interface.signal(3, signal).ok();
    }
    assert_eq!(interface.state(), AssistState::Generating);
    assert!(interface.signal(4, Signal::Accept).is_err());
    interface
        .signal(5, Signal::PredictionReady(reference))
        .unwrap();
    assert_eq!(interface.state(), AssistState::Previewing);
    let states: Vec<_> = interface.events().iter().map(|e| e.to).collect();
    assert_eq!(
        states,
        [
            AssistState::Available,
            AssistState::Armed,
            AssistState::Generating,
            AssistState::Previewing,
            AssistState::Generating,
            AssistState::Previewing,
        ]
    );
}

#[test]
fn an_empty_prediction_is_refused_and_the_machine_keeps_collecting() {
    let mut interface = AssistanceInterface::new();
    for signal in [
        Signal::ObjectDetected,
        Signal::AssistPressed,
        Signal::MotionStarted,
    ] {
        interface.signal(0, signal).unwrap();
    }
    let empty = ReferenceLength {
        promp_samples: 0,
        template_samples: 0,
        samples_per_tick: 1.0,
    };
    assert!(interface.signal(1, Signal::PredictionReady(empty)).is_err());
    let frozen = ReferenceLength {
        promp_samples: 10,
        template_samples: 0,
        samples_per_tick: 0.0,
    };
    assert!(
        interface
            .signal(1, Signal::PredictionReady(frozen))
            .is_err()
    );
    assert_eq!(interface.state(), AssistState::Generating);
}

/// An interface with `options` driven to a fresh preview of `reference`.
fn previewing(
    options: teleassist::assist::AssistanceSpec,
    reference: ReferenceLength,
) -> AssistanceInterface {
    let mut interface = AssistanceInterface::with_options(options);
    for signal in [
        Signal::ObjectDetected,
        Signal::AssistPressed,
        Signal::MotionStarted,
        Signal::PredictionReady(reference),
    ] {
        interface.signal(0, signal).expect("forward path");
    }
    assert_eq!(interface.state(), AssistState::Previewing);
    interface
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Play/pause: any forward tilt plays at the recorded speed, none holds; proportional: the
    /// tilt is the rate. Both never run backward.
    #[test]
    fn the_joystick_mode_sets_the_play_rate(tilts in proptest::collection::vec(-1.0f64..2.0, 1..200)) {
        use teleassist::assist::{AssistanceSpec, Joystick};
        let reference = ReferenceLength { promp_samples: 400, template_samples: 100, samples_per_tick: 0.5 };
        for joystick in [Joystick::Proportional, Joystick::PlayPause] {
            let options = AssistanceSpec { joystick, preview_plays_first: false };
            let mut interface = previewing(options, reference);
            interface.signal(1, Signal::Accept).expect("accepted at once");
            let mut played = 0.0;
            for (k, &tilt) in tilts.iter().enumerate() {
                interface.advance(k as u64 + 2, tilt);
                let expected = match joystick {
                    Joystick::Proportional => tilt.clamp(0.0, 1.0),
                    Joystick::PlayPause => if tilt > 0.0 { 1.0 } else { 0.0 },
                };
                played = (played + expected * reference.samples_per_tick).min(500.0);
                let index = interface.reference_index().expect("executing");
                prop_assert!((index - played.min(499.0)).abs() < 1e-9, "{joystick:?} tick {k}: {index} vs {played}");
            }
        }
    }

    /// A preview that plays first cannot be accepted before the ghost has played all of it at
    /// the recorded speed; then it can. A reject is taken at any time.
    #[test]
    fn a_preview_that_plays_first_is_accepted_only_once_played(
        promp in 2usize..300, template in 0usize..100, rate in 0.05f64..3.0
    ) {
        use teleassist::assist::{Ignored, AssistanceSpec, Joystick};
        let reference = ReferenceLength { promp_samples: promp, template_samples: template, samples_per_tick: rate };
        let options = AssistanceSpec { joystick: Joystick::Proportional, preview_plays_first: true };
        let mut interface = previewing(options, reference);
        // The ghost plays the whole reference at `rate` samples a tick.
        let ticks_to_play = (promp + template - 1) as f64 / rate;
        let mut ticks = 0u64;
        while interface.preview_shown().expect("previewing") < 1.0 {
            let refused = interface.signal(ticks, Signal::Accept);
            prop_assert!(matches!(refused, Err(Ignored::PreviewPlaying { .. })), "{refused:?}");
            interface.advance_preview();
            ticks += 1;
            prop_assert!(ticks as f64 <= ticks_to_play + 1.0, "still playing after {ticks} ticks");
        }
        prop_assert!(ticks as f64 >= ticks_to_play - 1.0, "played in {ticks} ticks");
        prop_assert!(interface.signal(ticks, Signal::Accept).is_ok());
        prop_assert_eq!(interface.state(), AssistState::Executing);
        // Reject while it plays.
        let mut again = previewing(options, reference);
        again.advance_preview();
        prop_assert!(again.signal(1, Signal::Reject).is_ok());
        prop_assert_eq!(again.state(), AssistState::Generating);
    }
}
