//! The IK QP (kinematics streaming, DESIGN §6.2) on nadia.urdf, kinematics only: tracking of
//! minimum-jerk palm references, CoM over the shrunk support polygon, feet fixed, joint limits
//! at every tick, and the safe hold on an infeasible task set.

use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use teleassist::control::ik::{CHEST, LEFT_PALM, RIGHT_PALM, SOLE_CORNERS};
use teleassist::control::{
    FrameTarget, IkSettings, IkSolver, IkTargets, MinimumJerkPose, QpStatus,
};
use teleassist::pose::geodesic_angle;
use teleassist::robot::{
    Data, Model, center_of_mass, frames_forward_kinematics, nominal_configuration,
};

use crate::support::nadia;

fn pose_of(model: &Model, data: &mut Data, q: &DVector<f64>, frame: &str) -> Isometry3<f64> {
    frames_forward_kinematics(model, data, q);
    let index = model.frame_index(frame).expect("frame exists");
    data.o_m_f[index].to_isometry()
}

/// The reach targets: 0.35 m forward of the pelvis on the arm's side at handle
/// height (1.0 m), hand pitched forward (palm still facing medially).
fn reach_target(start: &Isometry3<f64>, side: f64) -> Isometry3<f64> {
    let pitch_forward =
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    Isometry3::from_parts(
        Translation3::new(0.35, 0.25 * side, 1.0),
        pitch_forward * start.rotation,
    )
}

/// Figures of a run, checked at every tick.
#[derive(Debug, Default)]
struct Run {
    max_foot_drift: f64,
    /// Smallest distance of the CoM to the shrunk polygon's boundary (negative = outside).
    min_com_clearance: f64,
    max_position_error_after: f64,
    max_orientation_error_after: f64,
    final_chest_error: f64,
    final_position_error: f64,
    /// Largest angle of the chest from upright (reported, not asserted without a chest task).
    max_chest_tilt: f64,
}

struct Tracked<'a> {
    frame: &'a str,
    reference: Box<dyn Fn(f64) -> FrameTarget + 'a>,
    /// Goal the error is measured against from `settle` on.
    goal: Isometry3<f64>,
    check_orientation: bool,
}

/// Runs the IK at its rate for `duration` s from the nominal pose and asserts, at every tick:
/// solved, feet fixed (< 1e-6 m), joint position and velocity limits, CoM inside the support
/// polygon shrunk by the margin.
fn run(
    model: &Model,
    settings: IkSettings,
    tracked: &[Tracked],
    chest: Option<UnitQuaternion<f64>>,
    duration: f64,
    settle: f64,
) -> Run {
    let mut data = Data::new(model);
    let mut q = nominal_configuration(model);
    let corners0: Vec<Vector3<f64>> = SOLE_CORNERS
        .iter()
        .map(|c| pose_of(model, &mut data, &q, c).translation.vector)
        .collect();
    // Both soles are flat and parallel to the axes at the nominal pose, so the support
    // polygon is the corners' bounding rectangle.
    let min_x =
        corners0.iter().map(|c| c.x).fold(f64::INFINITY, f64::min) + settings.support_margin;
    let max_x = corners0
        .iter()
        .map(|c| c.x)
        .fold(f64::NEG_INFINITY, f64::max)
        - settings.support_margin;
    let min_y =
        corners0.iter().map(|c| c.y).fold(f64::INFINITY, f64::min) + settings.support_margin;
    let max_y = corners0
        .iter()
        .map(|c| c.y)
        .fold(f64::NEG_INFINITY, f64::max)
        - settings.support_margin;
    let dt = settings.dt;
    let mut ik = IkSolver::new(model, settings, &q).expect("IK builds on nadia");
    let ticks = (duration / dt).round() as usize;
    let mut figures = Run {
        min_com_clearance: f64::INFINITY,
        ..Run::default()
    };
    for tick in 0..ticks {
        let t = (tick + 1) as f64 * dt;
        let mut targets = IkTargets {
            chest: chest.map(FrameTarget::orientation),
            ..IkTargets::default()
        };
        for task in tracked {
            let target = Some((task.reference)(t));
            match task.frame {
                LEFT_PALM => targets.left_palm = target,
                RIGHT_PALM => targets.right_palm = target,
                other => panic!("untracked frame {other}"),
            }
        }
        let output = ik.solve_tick(model, &q, &targets);
        assert_eq!(output.status, QpStatus::Solved, "tick {tick}");
        for (j, joint) in model.joints().iter().enumerate() {
            let (qj, vj) = (output.q[7 + j], output.v[6 + j]);
            assert!(
                qj >= joint.lower_limit - 1e-12 && qj <= joint.upper_limit + 1e-12,
                "tick {tick}: {} at {qj} outside [{}, {}]",
                joint.name,
                joint.lower_limit,
                joint.upper_limit
            );
            assert!(
                vj.abs() <= joint.velocity_limit + 1e-12,
                "tick {tick}: {} at {vj} rad/s",
                joint.name
            );
        }
        q.copy_from(&output.q);
        let chest_pose = pose_of(model, &mut data, &q, CHEST);
        figures.max_chest_tilt = figures.max_chest_tilt.max(geodesic_angle(
            &chest_pose.rotation,
            &UnitQuaternion::identity(),
        ));
        for (corner, p0) in SOLE_CORNERS.iter().zip(&corners0) {
            let p = pose_of(model, &mut data, &q, corner).translation.vector;
            figures.max_foot_drift = figures.max_foot_drift.max((p - p0).norm());
        }
        assert!(
            figures.max_foot_drift < 1e-6,
            "tick {tick}: foot drift {}",
            figures.max_foot_drift
        );
        center_of_mass(model, &mut data, &q);
        let c = data.com;
        let clearance = (c.x - min_x)
            .min(max_x - c.x)
            .min(c.y - min_y)
            .min(max_y - c.y);
        figures.min_com_clearance = figures.min_com_clearance.min(clearance);
        // The IK bounds the CoM linearized one tick ahead, `c + J_com q̇ dt`; the true CoM
        // differs by the second-order term (1e-8–1e-6 m measured while the row is active),
        // so the check allows 1e-5 m, a 4500th of the 0.045 m margin.
        assert!(
            clearance > -1e-5,
            "tick {tick}: CoM {c} outside the shrunk polygon by {clearance}"
        );
        for task in tracked {
            let pose = pose_of(model, &mut data, &q, task.frame);
            let position_error = (pose.translation.vector - task.goal.translation.vector).norm();
            let orientation_error = geodesic_angle(&pose.rotation, &task.goal.rotation);
            if t >= settle - 1e-9 {
                figures.max_position_error_after =
                    figures.max_position_error_after.max(position_error);
                if task.check_orientation {
                    figures.max_orientation_error_after =
                        figures.max_orientation_error_after.max(orientation_error);
                }
            }
            if tick + 1 == ticks {
                figures.final_position_error = figures.final_position_error.max(position_error);
            }
        }
        if let (Some(goal), true) = (chest, tick + 1 == ticks) {
            let pose = pose_of(model, &mut data, &q, CHEST);
            figures.final_chest_error = geodesic_angle(&pose.rotation, &goal);
        }
    }
    figures
}

fn min_jerk_target(
    reference: MinimumJerkPose,
    with_orientation: bool,
) -> impl Fn(f64) -> FrameTarget {
    move |t| {
        let sample = reference.sample(t);
        FrameTarget {
            position: Some(sample.pose.translation.vector),
            orientation: with_orientation.then_some(sample.pose.rotation),
            linear_velocity: sample.linear_velocity,
            angular_velocity: if with_orientation {
                sample.angular_velocity
            } else {
                Vector3::zeros()
            },
        }
    }
}

fn reach_task<'a>(model: &Model, frame: &'a str, side: f64) -> Tracked<'a> {
    let mut data = Data::new(model);
    let start = pose_of(model, &mut data, &nominal_configuration(model), frame);
    let goal = reach_target(&start, side);
    let reference = MinimumJerkPose {
        start,
        end: goal,
        duration: 1.5,
    };
    Tracked {
        frame,
        reference: Box::new(min_jerk_target(reference, true)),
        goal,
        check_orientation: true,
    }
}

#[test]
fn right_palm_reach_tracks_to_5_mm_and_0_05_rad_with_com_inside_shrunk_polygon() {
    let model = nadia();
    let tracked = [reach_task(&model, RIGHT_PALM, -1.0)];
    let figures = run(&model, IkSettings::default(), &tracked, None, 3.0, 2.0);
    eprintln!("right reach: {figures:?}");
    assert!(figures.max_position_error_after < 5e-3, "{figures:?}");
    assert!(figures.max_orientation_error_after < 0.05, "{figures:?}");
}

#[test]
fn both_palms_reach_tracks_to_5_mm_and_0_05_rad_with_com_inside_shrunk_polygon() {
    let model = nadia();
    let tracked = [
        reach_task(&model, RIGHT_PALM, -1.0),
        reach_task(&model, LEFT_PALM, 1.0),
    ];
    let figures = run(&model, IkSettings::default(), &tracked, None, 3.0, 2.0);
    eprintln!("both reach: {figures:?}");
    assert!(figures.max_position_error_after < 5e-3, "{figures:?}");
    assert!(figures.max_orientation_error_after < 0.05, "{figures:?}");
}

#[test]
fn punch_keeps_the_chest_upright_within_0_05_rad() {
    // Guard (palm at shoulder height in front of the chest) over 1.5 s, hold to 2.0 s, then the
    // punch: 0.4 m forward in 0.4 s; fist orientation left free, chest held upright.
    let model = nadia();
    let mut data = Data::new(&model);
    let start = pose_of(&model, &mut data, &nominal_configuration(&model), LEFT_PALM);
    let guard = Isometry3::from_parts(Translation3::new(0.15, 0.25, 1.15), start.rotation);
    let strike = Isometry3::from_parts(Translation3::new(0.55, 0.25, 1.15), start.rotation);
    let to_guard = min_jerk_target(
        MinimumJerkPose {
            start,
            end: guard,
            duration: 1.5,
        },
        false,
    );
    let punch = min_jerk_target(
        MinimumJerkPose {
            start: guard,
            end: strike,
            duration: 0.4,
        },
        false,
    );
    let tracked = [Tracked {
        frame: LEFT_PALM,
        reference: Box::new(move |t| if t < 2.0 { to_guard(t) } else { punch(t - 2.0) }),
        goal: strike,
        check_orientation: false,
    }];
    let upright = UnitQuaternion::identity();
    let figures = run(
        &model,
        IkSettings::default(),
        &tracked,
        Some(upright),
        2.6,
        2.6,
    );
    eprintln!("punch: {figures:?}");
    assert!(figures.final_chest_error < 0.05, "{figures:?}");
    assert!(figures.final_position_error < 5e-3, "{figures:?}");
}

fn right_reach_targets(model: &Model) -> IkTargets {
    let mut data = Data::new(model);
    let start = pose_of(model, &mut data, &nominal_configuration(model), RIGHT_PALM);
    IkTargets {
        right_palm: Some(FrameTarget::pose(&reach_target(&start, -1.0))),
        ..IkTargets::default()
    }
}

#[test]
fn empty_shrunk_support_polygon_is_infeasible_and_holds() {
    // The feet span 0.258 m front to back, so a 0.2 m margin leaves no polygon.
    let model = nadia();
    let q = nominal_configuration(&model);
    let settings = IkSettings {
        support_margin: 0.2,
        ..IkSettings::default()
    };
    let mut ik = IkSolver::new(&model, settings, &q).expect("IK builds");
    let output = ik.solve_tick(&model, &q, &right_reach_targets(&model));
    assert_eq!(output.status, QpStatus::Infeasible);
    assert!(output.is_hold());
    assert_eq!(output.q, q);
    assert!(output.v.iter().all(|&x| x == 0.0));
}

#[test]
fn unreachable_foot_holds_are_infeasible_then_the_ik_recovers() {
    // Holding the left sole 0.5 m further left within one tick needs 100 m/s: contradictory
    // with the other foot's hold and the joint velocity limits.
    let model = nadia();
    let mut data = Data::new(&model);
    let q = nominal_configuration(&model);
    let left = pose_of(&model, &mut data, &q, "LEFT_SOLE");
    let right = pose_of(&model, &mut data, &q, "RIGHT_SOLE");
    let mut ik = IkSolver::new(&model, IkSettings::default(), &q).expect("IK builds");
    let targets = right_reach_targets(&model);
    ik.hold_feet_at(&(Translation3::new(0.0, 0.5, 0.0) * left), &right);
    let output = ik.solve_tick(&model, &q, &targets);
    assert_eq!(output.status, QpStatus::Infeasible);
    assert_eq!(output.q, q);
    assert!(output.v.iter().all(|&x| x == 0.0));
    ik.hold_feet_at(&left, &right);
    let output = ik.solve_tick(&model, &q, &targets);
    assert_eq!(output.status, QpStatus::Solved);
    assert!(output.v.norm() > 0.0);
}

#[test]
fn same_targets_give_bit_identical_ghost_trajectories() {
    let model = nadia();
    let targets = right_reach_targets(&model);
    let trajectory = || {
        let mut q = nominal_configuration(&model);
        let mut ik = IkSolver::new(&model, IkSettings::default(), &q).expect("IK builds");
        let mut all = Vec::new();
        for _ in 0..40 {
            q = ik.solve_tick(&model, &q, &targets).q.clone();
            all.extend(q.iter().map(|x| x.to_bits()));
        }
        all
    };
    assert_eq!(trajectory(), trajectory());
}

#[test]
fn unreachable_forward_target_leans_until_the_com_reaches_the_shrunk_front_edge() {
    // A palm target 1.3 m in front of the pelvis is beyond the arm: the IK leans the body
    // forward until the CoM constraint stops it (`run` asserts the CoM at every tick).
    let model = nadia();
    let mut data = Data::new(&model);
    let start = pose_of(
        &model,
        &mut data,
        &nominal_configuration(&model),
        RIGHT_PALM,
    );
    let goal = Isometry3::from_parts(Translation3::new(1.3, -0.25, 1.0), start.rotation);
    let reference = MinimumJerkPose {
        start,
        end: goal,
        duration: 1.5,
    };
    let tracked = [Tracked {
        frame: RIGHT_PALM,
        reference: Box::new(min_jerk_target(reference, false)),
        goal,
        check_orientation: false,
    }];
    let figures = run(&model, IkSettings::default(), &tracked, None, 2.5, 2.5);
    eprintln!("far reach: {figures:?}");
    assert!(
        figures.min_com_clearance < 1e-4,
        "the CoM row never became active: {figures:?}"
    );
    assert!(
        figures.final_position_error > 0.01,
        "the target was reachable after all: {figures:?}"
    );
}

#[test]
fn bad_settings_and_postures_are_refused_with_the_field_named() {
    let model = nadia();
    let q = nominal_configuration(&model);
    let settings = IkSettings {
        dt: -0.005,
        ..IkSettings::default()
    };
    let error = IkSolver::new(&model, settings, &q)
        .err()
        .expect("negative dt is refused");
    assert!(error.to_string().contains("`dt`"), "{error}");
    let settings = IkSettings {
        support_margin: f64::NAN,
        ..IkSettings::default()
    };
    let error = IkSolver::new(&model, settings, &q)
        .err()
        .expect("NaN margin is refused");
    assert!(error.to_string().contains("`support_margin`"), "{error}");
    let mut ik = IkSolver::new(&model, IkSettings::default(), &q).expect("IK builds");
    assert!(ik.set_privileged_posture(&[0.0; 3]).is_err());
    let mut posture = vec![0.0; model.n_joints()];
    posture[4] = f64::INFINITY;
    assert!(ik.set_privileged_posture(&posture).is_err());
    posture[4] = 0.0;
    assert!(ik.set_privileged_posture(&posture).is_ok());
}

#[test]
fn a_model_without_the_ik_frames_is_refused_with_the_frame_named() {
    let urdf = r#"<robot name="stub"><link name="PELVIS"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link></robot>"#;
    let model = Model::from_urdf_str(urdf).expect("a one-link model loads");
    let q = model.neutral_configuration();
    let error = IkSolver::new(&model, IkSettings::default(), &q)
        .err()
        .expect("no soles");
    assert!(
        error.to_string().contains("LEFT_SOLE_FRONT_LEFT"),
        "{error}"
    );
}

#[test]
fn without_tasks_the_arm_moves_toward_the_privileged_posture() {
    let model = nadia();
    let mut q = nominal_configuration(&model);
    let elbow = model.joint_index("LEFT_ELBOW_Y").expect("elbow joint");
    let mut posture = vec![0.0; model.n_joints()];
    posture[elbow] = -0.5;
    let mut ik = IkSolver::new(&model, IkSettings::default(), &q).expect("IK builds");
    ik.set_privileged_posture(&posture).expect("valid posture");
    let mut previous = q[7 + elbow];
    for _ in 0..200 {
        q = ik.solve_tick(&model, &q, &IkTargets::default()).q.clone();
        let now = q[7 + elbow];
        assert!(now <= previous + 1e-12 && now >= -0.5, "elbow at {now}");
        previous = now;
    }
    eprintln!("elbow after 1 s: {previous}");
    assert!(previous < -0.05, "elbow barely moved: {previous}");
}
