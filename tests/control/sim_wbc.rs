//! The control chain on the rapier plant (IK 200 Hz → whole-body QP 500 Hz → RapierPlant
//! 1 kHz) stands, reaches with one and both arms, withstands a 40 N push
//! and punches, with joint position, velocity and torque limits holding at every tick; and an
//! infeasible task set yields a reported status and a safe hold.
//!
//! Every figure is measured on the plant at every 1 ms tick by `studies::scripted::run_script`
//! (maxima over the run), so asserting a maximum asserts every tick. `--nocapture` prints the
//! figures.

use nalgebra::DVector;
use teleassist::control::{
    IkTargets, QpStatus, WbcCommand, WbcReferences, WbcSettings, WholeBodyController,
};
use teleassist::operator::Script;
use teleassist::robot::{nadia_urdf_path, nominal_configuration};
use teleassist::sim::PlantBackend;
use teleassist::studies::scripted::{ScriptOptions, run_script};

use crate::support::wbc_checks::*;
use crate::support::{nadia, teleassist};

#[test]
fn stands_ten_seconds_without_drift_slip_or_lift() {
    stands_ten_seconds(PlantBackend::Rapier);
}

#[test]
fn right_palm_reaches_its_goal_and_stays_balanced() {
    reaches_with_the_right_palm(PlantBackend::Rapier);
}

#[test]
fn both_palms_reach_their_goals_and_stay_balanced() {
    reaches_with_both_palms(PlantBackend::Rapier);
}

#[test]
fn a_40_newton_push_on_the_palm_keeps_the_com_inside_without_slip() {
    withstands_a_push(PlantBackend::Rapier);
}

#[test]
fn punch_keeps_balance_and_reaches_the_chest_orientation() {
    punches(PlantBackend::Rapier);
}

/// Contradictory constraints: every friction-pyramid force ≥ 1000 N (ρ_min) demands ≥ 27 kN of
/// ground reaction, i.e. an upward CoM acceleration of ≈ 260 m/s² with the feet held and the
/// joint accelerations bounded — no q̈ meets it. Every tick's QP is infeasible and reported,
/// the gravity-compensating joint hold takes over from the first tick, the robot keeps
/// standing, and nothing panics.
#[test]
fn contradictory_constraints_report_infeasible_and_hold() {
    let options = ScriptOptions {
        duration: Some(1.0),
        wbc: WbcSettings {
            rho_min: 1000.0,
            ..WbcSettings::default()
        },
        ..ScriptOptions::default()
    };
    let f = run_script(Script::Stand, &nadia_urdf_path(), &options).expect("the run starts");
    println!("{}", f.render());
    assert_eq!(f.wbc_failures, f.wbc_ticks, "every tick's QP fails");
    assert!(
        matches!(f.last_wbc_failure, Some(QpStatus::Infeasible)),
        "reported status {:?}",
        f.last_wbc_failure
    );
    assert_eq!(
        f.wbc_joint_hold_ticks, f.wbc_ticks,
        "the joint hold answers every tick"
    );
    assert!(!f.fell);
    assert!(f.pelvis_height_change < STAND_PELVIS_HEIGHT);
    assert_feet_planted(&f);
}

/// A QP that fails after solved ticks (here malformed: a NaN reference) is reported and the
/// last solved torques are held; the next good tick solves again.
#[test]
fn failed_solve_after_solved_ticks_holds_the_last_torques() {
    let model = nadia();
    let q = nominal_configuration(&model);
    let v = DVector::zeros(model.nv());
    let targets = IkTargets::default();
    let mut wbc =
        WholeBodyController::new(&model, WbcSettings::default(), &q).expect("the WBC builds");
    let good = WbcReferences {
        ghost_q: &q,
        ghost_v: &v,
        targets: &targets,
    };
    let solved = wbc.compute_torques(&q, &v, &good).clone();
    assert_eq!(solved.command, WbcCommand::Solved);
    assert!(solved.status.has_solution());

    let mut bad_q = q.clone();
    bad_q[7 + 3] = f64::NAN;
    let bad = WbcReferences {
        ghost_q: &bad_q,
        ghost_v: &v,
        targets: &targets,
    };
    let held = wbc.compute_torques(&q, &v, &bad).clone();
    assert_eq!(held.status, QpStatus::InvalidProblem);
    assert_eq!(held.command, WbcCommand::HoldLast);
    assert_eq!(held.tau, solved.tau);
    assert_eq!(wbc.failures(), 1);

    let again = wbc.compute_torques(&q, &v, &good);
    assert_eq!(again.command, WbcCommand::Solved);
}

/// Same inputs, bit-identical outputs (DESIGN §4): two runs of a short reach.
#[test]
fn scripted_runs_are_deterministic() {
    let options = ScriptOptions {
        duration: Some(0.3),
        ..ScriptOptions::default()
    };
    let run = || {
        let mut f = run_script(Script::Reach, &nadia_urdf_path(), &options).expect("runs");
        // Wall-clock figures are the only ones allowed to differ.
        (f.wall_seconds, f.real_time_factor, f.wbc_wall_seconds) = (0.0, 0.0, 0.0);
        f
    };
    let (a, b) = (run(), run());
    assert!(a.com_drift > 0.0 && a.wbc_ticks == 150);
    // Bit-identical: f64 equality of every figure (none is NaN).
    assert_eq!(a, b);
}

/// The planned motion obeys Newton's law for the whole robot, `Σ f_contact + F_ext + m g =
/// d/dt(linear momentum) = A_G,lin q̈ + (Ȧ_G v)_lin`, exactly (it is the QP's floating-base
/// equality), with and without a known 40 N push on the right palm; the push is carried by the
/// ground (the planned contact forces change by −F_ext up to the momentum change).
#[test]
fn planned_forces_obey_newtons_law_with_a_known_push() {
    use nalgebra::Vector3;
    use teleassist::control::ik::RIGHT_PALM;
    use teleassist::robot::{Data, Force, ccrba_with_drift};

    let model = nadia();
    let q = nominal_configuration(&model);
    let v = DVector::zeros(model.nv());
    let targets = IkTargets::default();
    let references = WbcReferences {
        ghost_q: &q,
        ghost_v: &v,
        targets: &targets,
    };
    let palm = model.frame_index(RIGHT_PALM).expect("palm frame");
    let mut wbc = WholeBodyController::new(&model, WbcSettings::default(), &q).expect("builds");
    let mut data = Data::new(wbc.model());
    let weight = Vector3::new(0.0, 0.0, -9.81 * model.total_mass());
    let mut sums = Vec::new();
    for push in [Vector3::zeros(), Vector3::new(-40.0, 0.0, 0.0)] {
        wbc.set_known_external_wrench(Some((
            palm,
            Force {
                linear: push,
                angular: Vector3::zeros(),
            },
        )));
        let out = wbc.compute_torques(&q, &v, &references).clone();
        assert_eq!(out.command, WbcCommand::Solved);
        ccrba_with_drift(wbc.model(), &mut data, &q, &v);
        let momentum_rate =
            (&data.ag * &out.qdd).fixed_rows::<3>(0).into_owned() + data.dag_v.fixed_rows::<3>(0);
        let contact: Vector3<f64> = out.contact_forces.iter().sum();
        let residual = contact + push + weight - momentum_rate;
        assert!(
            residual.norm() < 1e-4,
            "Newton residual {residual:?} N with push {push:?}"
        );
        sums.push(contact);
    }
    // Standing still with the CoM on target, the ground takes the push.
    assert!(
        (sums[1].x - sums[0].x - 40.0).abs() < 5.0,
        "contact x {} → {}",
        sums[0].x,
        sums[1].x
    );
}

/// A setting outside its range is refused with its name, not used.
#[test]
fn invalid_settings_are_refused_by_name() {
    use teleassist::control::WbcError;
    let model = nadia();
    let q = nominal_configuration(&model);
    for (settings, field) in [
        (
            WbcSettings {
                dt: 0.0,
                ..WbcSettings::default()
            },
            "dt",
        ),
        (
            WbcSettings {
                friction_coefficient: f64::NAN,
                ..WbcSettings::default()
            },
            "friction_coefficient",
        ),
        (
            WbcSettings {
                posture_kp: -1.0,
                ..WbcSettings::default()
            },
            "posture_kp",
        ),
    ] {
        match WholeBodyController::new(&model, settings, &q) {
            Err(WbcError::InvalidSetting { field: f, .. }) => assert_eq!(f, field),
            Err(other) => panic!("unexpected error {other}"),
            Ok(_) => panic!("`{field}` out of range was accepted"),
        }
    }
}

/// `teleassist trial` prints the figures; a bad duration is an error naming it, nothing else.
#[test]
fn trial_command_prints_figures_and_refuses_a_bad_duration() {
    let ok = teleassist(&["trial", "--script", "stand", "--duration", "0.05"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let stdout = String::from_utf8_lossy(&ok.stdout);
    for line in [
        "CoM horizontal drift",
        "foot slip / lift",
        "QP failures",
        "real-time factor",
    ] {
        assert!(stdout.contains(line), "missing `{line}` in\n{stdout}");
    }
    let bad = teleassist(&["trial", "--script", "stand", "--duration", "-1"]);
    assert!(!bad.status.success());
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("duration -1"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    let unknown = teleassist(&["trial", "--script", "walk"]);
    assert!(!unknown.status.success());
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("unknown script `walk`"));
}

/// The lazy constraint rows give the full QP's answer: with the right arm held forward the
/// shoulder needs a torque; halving the torque limits below it makes the relaxed solution
/// break a torque row, so the full QP is solved, the limit holds, and the torques agree with
/// the non-lazy controller's to solver tolerance.
#[test]
fn lazy_torque_rows_enforce_the_limits_like_the_full_qp() {
    let model = nadia();
    let mut q = nominal_configuration(&model);
    let shoulder = model
        .joint_index("RIGHT_SHOULDER_Y")
        .expect("shoulder joint");
    q[7 + shoulder] = -1.2; // arm swung forward
    let v = DVector::zeros(model.nv());
    let targets = IkTargets::default();
    let references = WbcReferences {
        ghost_q: &q,
        ghost_v: &v,
        targets: &targets,
    };
    let free = WholeBodyController::new(&model, WbcSettings::default(), &q)
        .expect("builds")
        .compute_torques(&q, &v, &references)
        .clone();
    assert!(!free.full_qp_solved);
    let needed = free.effort_ratio;
    assert!(
        needed > 0.05,
        "the forward arm needs torque (ratio {needed})"
    );

    let limited = |lazy| {
        let settings = WbcSettings {
            torque_limit_fraction: needed / 2.0,
            lazy_constraints: lazy,
            ..WbcSettings::default()
        };
        WholeBodyController::new(&model, settings, &q)
            .expect("builds")
            .compute_torques(&q, &v, &references)
            .clone()
    };
    let (lazy, full) = (limited(true), limited(false));
    for out in [&lazy, &full] {
        assert_eq!(out.command, WbcCommand::Solved);
        assert!(out.full_qp_solved);
        assert!(
            out.effort_ratio <= needed / 2.0 + 1e-6,
            "ratio {} > {}",
            out.effort_ratio,
            needed / 2.0
        );
    }
    for (j, joint) in model.joints().iter().enumerate() {
        let difference = (lazy.tau[j] - full.tau[j]).abs() / joint.effort_limit;
        assert!(
            difference < 1e-6,
            "{}: {} vs {}",
            joint.name,
            lazy.tau[j],
            full.tau[j]
        );
    }
}
