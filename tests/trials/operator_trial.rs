//! Trials of synthetic operators on the default plant (src/studies/operator_trial.rs): the same
//! seed gives the same trial byte for byte, different operators differ, and an assisted trial
//! goes through the real path — recognition, conditioning, preview, joystick, blending,
//! template — with the operator and the assistance sealed from ground truth.

use std::sync::OnceLock;

use teleassist::assist::{AssistState, LogEntry};
use teleassist::operator::{
    CognitionParams, Method, OperatorAction, OperatorProfile, load_profile,
};
use teleassist::runtime::truth::sealed_calls;
use teleassist::studies::operator_trial::operator_trial_spec;
use teleassist::studies::operator_trial::{OperatorTrial, OperatorTrialSpec, run_operator_trial};
use teleassist::studies::profile::profile_table;

use crate::support::feasibility_setup::setup;
use crate::support::root;

fn expert() -> OperatorProfile {
    load_profile(&root().join("operators/expert.toml")).expect("expert profile")
}

/// A trial with its time history, short enough for a debug test.
fn spec(operator: u64, start: &str, method: Method, limit_s: f64) -> OperatorTrialSpec {
    OperatorTrialSpec {
        time_limit_s: Some(limit_s),
        record_history: true,
        ..operator_trial_spec(&expert(), operator, start, method)
    }
}

/// Everything of an outcome that is simulated (not the wall-clock figures).
fn simulated(trial: &OperatorTrial) -> String {
    let o = &trial.outcome;
    format!(
        "{}{:?}{:?}{:?}{}{}",
        o.history_csv(),
        o.attempts,
        trial.operator_log,
        o.assistance,
        o.time_on_task_s,
        o.completed
    )
}

#[test]
fn same_seed_same_trial_byte_for_byte_and_other_operators_differ() {
    let a = run_operator_trial(setup(), &spec(1, "right", Method::Direct, 6.0)).expect("trial");
    let b = run_operator_trial(setup(), &spec(1, "right", Method::Direct, 6.0)).expect("trial");
    assert!(!a.outcome.history.is_empty());
    assert_eq!(simulated(&a), simulated(&b));
    let c = run_operator_trial(setup(), &spec(2, "right", Method::Direct, 6.0)).expect("trial");
    assert_ne!(a.outcome.history_csv(), c.outcome.history_csv());
    // The history is the full 50 Hz record of the trial.
    assert_eq!(a.outcome.history.len(), 300);
    assert!(
        a.outcome
            .history
            .windows(2)
            .all(|w| w[1].time_s > w[0].time_s)
    );
}

/// Expert 1's DC-AA trial from the right (with each WBC tick's wall time), run once for the
/// tests that read it, and how many sealed calls it made.
fn assisted() -> &'static (OperatorTrial, u64) {
    static TRIAL: OnceLock<(OperatorTrial, u64)> = OnceLock::new();
    TRIAL.get_or_init(|| {
        let seals_before = sealed_calls();
        let spec = OperatorTrialSpec {
            record_tick_times: true,
            ..spec(1, "right", Method::Assisted, 25.0)
        };
        let trial = run_operator_trial(setup(), &spec).expect("trial");
        (trial, sealed_calls() - seals_before)
    })
}

#[test]
fn assisted_trial_goes_through_the_real_path_sealed_from_ground_truth() {
    let (trial, seals) = assisted();
    let o = &trial.outcome;
    let assistance = o.assistance.as_ref().expect("the assistance ran");
    // Every control tick ran the operator and the assistance sealed (a read of the door's
    // ground truth inside would have panicked): 200 Hz over the trial.
    let ticks = (o.figures.simulated_seconds * 200.0).floor() as u64;
    assert!(*seals >= ticks, "{seals} seals for {ticks} ticks");
    assert!(o.completed, "{}", trial.render());
    assert!(!trial.fell_back_to_dc, "{}", trial.render());
    // The interface went Available → Armed → Generating → Previewing → Executing → Affordance.
    let states: Vec<AssistState> = assistance.events.iter().map(|e| e.to).collect();
    for state in [
        AssistState::Available,
        AssistState::Armed,
        AssistState::Generating,
        AssistState::Previewing,
        AssistState::Executing,
        AssistState::Affordance,
    ] {
        assert!(states.contains(&state), "{state:?} missing: {states:?}");
    }
    // Recognized the lever task (index 0 of the door's library) from the operator's motion...
    let recognized = assistance
        .log
        .iter()
        .find_map(|e| match e {
            LogEntry::Recognized(r) => Some(r.clone()),
            _ => None,
        })
        .expect("a recognition");
    assert_eq!(recognized.task, 0);
    assert!(recognized.observed_samples >= 2);
    // ...the operator judged the preview and accepted it, then drove the joystick...
    assert!(
        trial
            .operator_log
            .iter()
            .any(|e| matches!(e.action, OperatorAction::AcceptPreview { .. }))
    );
    assert!(o.history.iter().any(|h| h.state == AssistState::Executing));
    // ...and the template closed the hand on the lever, which opened the door.
    assert!(
        assistance
            .log
            .iter()
            .any(|e| matches!(e, LogEntry::Gripper { .. }))
    );
    assert_eq!(o.attempts.len(), 1);
    assert!(o.attempts[0].grasped && o.attempts[0].opened_door);
    // The operator's hand stood still while the robot executed: the robot's motion came from
    // the reference, not from the hand.
    let executing: Vec<_> = o
        .history
        .iter()
        .filter(|h| h.state == AssistState::Affordance)
        .collect();
    assert!(executing.len() > 10);
    let hand_travel = (executing[executing.len() - 1].hand.translation.vector
        - executing[0].hand.translation.vector)
        .norm();
    let palm_travel = (executing[executing.len() - 1].palm.translation.vector
        - executing[0].palm.translation.vector)
        .norm();
    assert!(
        hand_travel < 0.01 && palm_travel > 0.1,
        "hand {hand_travel} m, palm {palm_travel} m"
    );
}

#[test]
fn the_profile_splits_the_trial_at_the_grasp_and_its_parts_nest_in_the_ticks() {
    let (trial, _) = assisted();
    let o = &trial.outcome;
    let (free, holding, whole) = (o.profile.free, o.profile.holding, o.profile.total());
    // The hand held the lever for part of the trial, and the phases tile it.
    assert!(
        free.simulated_s > 1.0 && holding.simulated_s > 0.5,
        "{free:?} {holding:?}"
    );
    assert!((whole.simulated_s - o.figures.simulated_seconds).abs() < 1e-9);
    // Every WBC tick is counted in its phase, with its fallbacks and its wall time.
    assert_eq!(whole.wbc_ticks, o.figures.wbc_ticks);
    assert_eq!(whole.wbc_full_qp_ticks, o.figures.wbc_full_qp_solves);
    assert_eq!(o.figures.wbc_tick_seconds.len() as u64, o.figures.wbc_ticks);
    // The parts are disjoint stretches of each tick, the WBC's phases stretches of its ticks,
    // IK and WBC stretches of the control chain.
    for phase in [free, holding] {
        assert!(phase.other_s() >= 0.0, "{phase:?}");
        assert!(
            phase.ik_s + phase.wbc.total_s() <= phase.control_s,
            "{phase:?}"
        );
        assert!(phase.plant_s > 0.0 && phase.wbc.assembly_s > 0.0 && phase.metrics_s > 0.0);
    }
    let wbc = whole.wbc.total_s();
    assert!(
        wbc <= o.figures.wbc_wall_seconds,
        "{wbc} > {}",
        o.figures.wbc_wall_seconds
    );
    assert!(whole.assistance_s > 0.0 && whole.operator_s > 0.0);
    let table = profile_table(&o.profile, &o.figures.wbc_tick_seconds);
    for row in [
        "| plant step |",
        "| WBC: full QP (fallback) |",
        "| **total** |",
        "p99",
    ] {
        assert!(table.contains(row), "{row} missing:\n{table}");
    }
}

/// Expert 3 from the right by `method` for `limit_s`, its times exactly their means (no
/// trial-to-trial variability), deciding and orienting as `cognition` says.
fn expert_3(method: Method, limit_s: f64, cognition: CognitionParams) -> OperatorTrial {
    let mut spec = spec(3, "right", method, limit_s);
    spec.operator.timing.trial_variability_cv = 0.0;
    spec.operator.cognition = cognition;
    run_operator_trial(setup(), &spec).expect("trial")
}

/// When the operator first did `action`, s.
fn first(trial: &OperatorTrial, action: fn(&OperatorAction) -> bool) -> f64 {
    trial
        .operator_log
        .iter()
        .find(|e| action(&e.action))
        .unwrap_or_else(|| panic!("not in {:?}", trial.operator_log))
        .time_s
}

#[test]
fn a_seen_failure_costs_one_mental_preparation_before_the_retry() {
    // Expert 3's first grasp from the right misses; it sees that at about 6.3 s.
    let quick = expert_3(Method::Direct, 8.0, CognitionParams::NONE);
    let m = 1.35;
    let slow = expert_3(
        Method::Direct,
        8.0,
        CognitionParams {
            mental_preparation_s: m,
            ..CognitionParams::NONE
        },
    );
    let seen = |t: &OperatorTrial| first(t, |a| *a == OperatorAction::SawMissedGrasp);
    let retry = |t: &OperatorTrial| {
        let seen = seen(t);
        t.operator_log
            .iter()
            .find(|e| e.time_s >= seen && matches!(e.action, OperatorAction::Reach(_)))
            .expect("a move after the failure")
            .time_s
    };
    // The same trial up to the failure, then the retry one preparation later (to the 5 ms
    // control tick at or after it).
    assert_eq!(seen(&quick), seen(&slow));
    let before = |t: &OperatorTrial| {
        let at = t
            .operator_log
            .iter()
            .position(|e| e.action == OperatorAction::SawMissedGrasp)
            .expect("seen");
        t.operator_log[..=at].to_vec()
    };
    assert_eq!(before(&quick), before(&slow));
    assert_eq!(retry(&quick), seen(&quick));
    let delay = retry(&slow) - seen(&slow);
    assert!(
        (m..m + 0.005 + 1e-9).contains(&delay),
        "retry {delay} s after the failure"
    );
}

#[test]
fn orientation_delays_the_first_action_by_either_method() {
    let oriented = CognitionParams {
        orientation_s: 3.0,
        ..CognitionParams::NONE
    };
    for (method, action) in [
        (
            Method::Direct,
            (|a: &OperatorAction| matches!(a, OperatorAction::Reach(_)))
                as fn(&OperatorAction) -> bool,
        ),
        (Method::Assisted, |a: &OperatorAction| {
            *a == OperatorAction::PressAssist
        }),
    ] {
        let now = first(&expert_3(method, 4.5, CognitionParams::NONE), action);
        let later = first(&expert_3(method, 4.5, oriented), action);
        let delay = later - now;
        assert!(
            (3.0 - 0.005 - 1e-9..3.0 + 0.005 + 1e-9).contains(&delay),
            "{method:?}: first action {now} s, oriented {later} s"
        );
    }
}

#[test]
fn a_preview_that_plays_first_is_accepted_after_the_ghost_played_it() {
    use teleassist::assist::{AssistState, Cause, Signal};
    let trial_with = |plays_first: bool| {
        let mut world = setup().clone();
        world
            .scenario
            .as_mut()
            .expect("scenario")
            .assistance
            .preview_plays_first = plays_first;
        run_operator_trial(&world, &spec(3, "right", Method::Assisted, 30.0)).expect("trial")
    };
    let entered = |trial: &OperatorTrial, state: AssistState| {
        let events = &trial.outcome.assistance.as_ref().expect("assisted").events;
        events
            .iter()
            .find(|e| e.to == state)
            .unwrap_or_else(|| panic!("never {state:?}: {events:?}"))
            .tick as f64
            * 1e-3
    };
    let (at_once, played) = (trial_with(false), trial_with(true));
    for trial in [&at_once, &played] {
        assert!(trial.outcome.completed, "{:?}", trial.operator_log);
    }
    // The same until the preview shows.
    let previewing = entered(&at_once, AssistState::Previewing);
    assert_eq!(previewing, entered(&played, AssistState::Previewing));
    let accepted_after = |t: &OperatorTrial| entered(t, AssistState::Executing) - previewing;
    // The reference the preview shows, and how long it plays at its recorded speed (one
    // sample period per 1 / samples_per_tick control ticks of 5 ms).
    let events = &played.outcome.assistance.as_ref().expect("assisted").events;
    let reference = events
        .iter()
        .find_map(|e| match e.cause {
            Cause::Signal(Signal::PredictionReady(r)) => Some(r),
            _ => None,
        })
        .expect("a prediction");
    let plays_for = (reference.promp_samples + reference.template_samples - 1) as f64
        / reference.samples_per_tick
        * 0.005;
    assert!(
        accepted_after(&played) >= plays_for - 0.005,
        "accepted {} s after the preview showed; it plays for {plays_for} s",
        accepted_after(&played)
    );
    assert!(accepted_after(&played) > accepted_after(&at_once) + 1.0);
}

#[test]
fn each_decision_of_the_assisted_workflow_costs_one_mental_preparation() {
    let m = 1.35;
    let quick = expert_3(Method::Assisted, 14.0, CognitionParams::NONE);
    let slow = expert_3(
        Method::Assisted,
        14.0,
        CognitionParams {
            mental_preparation_s: m,
            ..CognitionParams::NONE
        },
    );
    let press = |t: &OperatorTrial| first(t, |a| *a == OperatorAction::PressAssist);
    let accept =
        |t: &OperatorTrial| first(t, |a| matches!(a, OperatorAction::AcceptPreview { .. }));
    // One preparation before the press (to the control tick at or after it) ...
    let pressed_later = press(&slow) - press(&quick);
    assert!(
        (m..m + 0.005 + 1e-9).contains(&pressed_later),
        "pressed {pressed_later} s later"
    );
    // ... and one more before the accept; the motion between them only shifts (its
    // observations are sampled every 50 ms).
    let accepted_later = accept(&slow) - accept(&quick);
    assert!(
        (accepted_later - 2.0 * m).abs() < 0.06,
        "accepted {accepted_later} s later"
    );
}
