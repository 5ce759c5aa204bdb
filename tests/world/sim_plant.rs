//! The rapier plant agrees with the robot model: conventions (q, v, poses) and dynamics
//! (torque pairs, external wrenches, masses and inertias) against `src/robot`, an independent
//! implementation (CRBA, RNEA).

use nalgebra::{DVector, Matrix6xX, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use teleassist::robot::{
    Data, Force, Model, ReferenceFrame, compute_joint_jacobians, crba, frame_jacobian,
    frames_forward_kinematics, nonlinear_effects,
};
use teleassist::sim::{
    GripperCommand, Plant, PlantBackend, PlantConfig, PlantError, RapierPlant, Side, build_plant,
};

use crate::support::nadia_urdf;

/// A random configuration: base anywhere within a metre, any orientation, joints uniform
/// within their limits.
fn random_configuration(model: &Model, rng: &mut ChaCha8Rng, height: f64) -> DVector<f64> {
    let mut q = model.neutral_configuration();
    q[0] = rng.random_range(-1.0..1.0);
    q[1] = rng.random_range(-1.0..1.0);
    q[2] = height + rng.random_range(-0.5..0.5);
    let axis = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let rotation = UnitQuaternion::from_scaled_axis(axis * 1.5);
    q[3] = rotation.i;
    q[4] = rotation.j;
    q[5] = rotation.k;
    q[6] = rotation.w;
    for (i, joint) in model.joints().iter().enumerate() {
        q[7 + i] = rng.random_range(joint.lower_limit..joint.upper_limit);
    }
    q
}

fn random_vector(n: usize, scale: f64, rng: &mut ChaCha8Rng) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.random_range(-scale..scale))
}

/// The default settings on `backend`.
fn on(backend: PlantBackend) -> PlantConfig {
    PlantConfig {
        backend,
        ..PlantConfig::default()
    }
}

#[test]
fn plant_state_and_link_poses_match_model_forward_kinematics() {
    state_and_link_poses_match_model_forward_kinematics(PlantBackend::Rapier);
}

#[cfg(feature = "mujoco")]
#[test]
fn mujoco_state_and_link_poses_match_model_forward_kinematics() {
    state_and_link_poses_match_model_forward_kinematics(PlantBackend::Mujoco);
}

fn state_and_link_poses_match_model_forward_kinematics(backend: PlantBackend) {
    let (model, text) = nadia_urdf();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let q0 = random_configuration(&model, &mut rng, 3.0);
    let (mut plant, _) =
        build_plant(model.clone(), &text, on(backend), &q0, &[]).expect("the plant builds");
    let mut data = Data::new(&model);
    let mut worst_position = 0.0_f64;
    let mut worst_angle = 0.0_f64;
    let mut worst_q = 0.0_f64;
    let mut worst_v = 0.0_f64;
    for _ in 0..20 {
        let q = random_configuration(&model, &mut rng, 3.0);
        let v = random_vector(model.nv(), 2.0, &mut rng);
        plant.reset(&q, &v).expect("a valid state");
        let read_q = plant.configuration();
        // The quaternion may come back with the opposite sign.
        let sign = if read_q.rows(3, 4).dot(&q.rows(3, 4)) < 0.0 {
            -1.0
        } else {
            1.0
        };
        for i in 0..model.nq() {
            let expected = if (3..7).contains(&i) {
                sign * q[i]
            } else {
                q[i]
            };
            worst_q = worst_q.max((read_q[i] - expected).abs());
        }
        worst_v = worst_v.max((plant.velocity() - &v).amax());
        frames_forward_kinematics(&model, &mut data, &q);
        let bodies = (0..model.n_bodies()).map(|k| (data.o_m_i[k], plant.body_pose(k)));
        let frames = (0..model.frames().len()).map(|f| (data.o_m_f[f], plant.frame_pose(f)));
        for (ours, theirs) in bodies.chain(frames) {
            let ours = ours.to_isometry();
            worst_position =
                worst_position.max((ours.translation.vector - theirs.translation.vector).norm());
            worst_angle = worst_angle.max(ours.rotation.angle_to(&theirs.rotation));
        }
    }
    assert!(worst_q < 1e-12, "q read back differs by {worst_q}");
    assert!(worst_v < 1e-12, "v read back differs by {worst_v}");
    assert!(
        worst_position < 1e-9,
        "link positions differ by {worst_position} m"
    );
    assert!(
        worst_angle < 1e-9,
        "link orientations differ by {worst_angle} rad"
    );
}

/// One step from rest in the air: the plant's velocity change must be the model's
/// `Δv = dt (M + A + dt D)⁻¹ (τ_gen − h)`, where A is the armature and D the joint damping
/// (rapier, and MuJoCo's implicitfast integrator, integrate damping implicitly). At rest `h`
/// is gravity alone, so this checks the torques, the external wrench, every mass, centre of
/// mass, inertia and joint axis of the plant's model (rapier's bodies, MuJoCo's MJCF).
#[test]
fn one_step_velocity_change_matches_model_dynamics() {
    one_step_velocity_change_matches_model_dynamics_on(PlantBackend::Rapier);
}

#[cfg(feature = "mujoco")]
#[test]
fn mujoco_one_step_velocity_change_matches_model_dynamics() {
    one_step_velocity_change_matches_model_dynamics_on(PlantBackend::Mujoco);
}

fn one_step_velocity_change_matches_model_dynamics_on(backend: PlantBackend) {
    let (model, text) = nadia_urdf();
    let config = on(backend);
    let dt = config.dt;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = model.n_joints();
    let mut data = Data::new(&model);
    let mut jacobian = Matrix6xX::zeros(model.nv());
    let hand = model
        .frame_index("RIGHT_HAND")
        .expect("the model has RIGHT_HAND");
    let hand_body = model.frames()[hand].body;
    let mut worst = 0.0_f64;
    let mut largest = 0.0_f64;
    for case in 0..5 {
        let q = random_configuration(&model, &mut rng, 5.0);
        let (mut plant, _) =
            build_plant(model.clone(), &text, config.clone(), &q, &[]).expect("the plant builds");
        let tau = DVector::from_fn(n, |i, _| {
            let limit = model.joints()[i].effort_limit;
            rng.random_range(-0.2 * limit..0.2 * limit)
        });
        plant.set_joint_torques(&tau).expect("valid torques");
        let wrench = Force {
            linear: Vector3::new(30.0, -20.0, 10.0 * case as f64),
            angular: Vector3::new(1.0, 2.0, -3.0),
        };
        plant
            .set_external_wrench(hand_body, wrench)
            .expect("valid wrench");
        plant.step();

        // τ_gen = [0; τ] + J_handᵀ w (LocalWorldAligned at the body origin).
        let zero = DVector::zeros(model.nv());
        nonlinear_effects(&model, &mut data, &q, &zero);
        compute_joint_jacobians(&model, &mut data, &q);
        let body_frame = model
            .frames()
            .iter()
            .position(|f| f.body == hand_body && f.placement.translation.norm() == 0.0)
            .expect("a frame at the hand body's origin");
        frame_jacobian(
            &model,
            &mut data,
            body_frame,
            ReferenceFrame::LocalWorldAligned,
            &mut jacobian,
        );
        let mut w = DVector::zeros(6);
        w.fixed_rows_mut::<3>(0).copy_from(&wrench.linear);
        w.fixed_rows_mut::<3>(3).copy_from(&wrench.angular);
        let mut generalized = jacobian.transpose() * w - &data.nle;
        for i in 0..n {
            generalized[6 + i] += tau[i];
        }
        crba(&model, &mut data, &q);
        let mut mass = data.m.clone();
        for i in 0..n {
            mass[(6 + i, 6 + i)] += config.armature + dt * config.joint_damping;
        }
        let expected = mass
            .lu()
            .solve(&(generalized * dt))
            .expect("M is positive definite");
        // Base linear rows: the plant reports the origin velocity in the base frame *after* the
        // step (new orientation), the model the one at the old orientation. What an engine
        // integrates is one world velocity of the base — rapier its centre of mass's, MuJoCo
        // its frame origin's — and the other one then differs at second order in dt (through
        // the turn of the base during the step); each is compared where it is the state.
        let c = model.body_inertia(0).com;
        let world_velocity =
            |v: &DVector<f64>, rotation: &UnitQuaternion<f64>, point: &Vector3<f64>| {
                let linear = Vector3::new(v[0], v[1], v[2]);
                let angular = Vector3::new(v[3], v[4], v[5]);
                rotation * (linear + angular.cross(point))
            };
        let integrated_point = match backend {
            PlantBackend::Rapier => c,
            PlantBackend::Mujoco => Vector3::zeros(),
        };
        let old =
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
        let new = plant.body_pose(0).rotation;
        let measured = plant.velocity();
        let base_error = (world_velocity(measured, &new, &integrated_point)
            - world_velocity(&expected, &old, &integrated_point))
        .amax();
        let rest_error =
            (measured.rows(3, model.nv() - 3) - expected.rows(3, model.nv() - 3)).amax();
        let error = base_error.max(rest_error);
        worst = worst.max(error);
        largest = largest.max(expected.amax());
    }
    assert!(
        worst < 1e-9 * largest.max(1.0),
        "velocity change differs from the model's by {worst} (largest entry {largest})"
    );
}

#[test]
fn commands_are_validated_and_saturated() {
    let (model, text) = nadia_urdf();
    let q = model.neutral_configuration();
    let mut plant =
        RapierPlant::new(model.clone(), &text, PlantConfig::default(), &q).expect("builds");
    let n = model.n_joints();
    assert!(matches!(
        plant.set_joint_torques(&DVector::zeros(n - 1)),
        Err(PlantError::WrongLength { .. })
    ));
    let mut tau = DVector::zeros(n);
    tau[3] = f64::NAN;
    assert!(matches!(
        plant.set_joint_torques(&tau),
        Err(PlantError::NotFinite { index: 3, .. })
    ));
    tau[3] = 1e6;
    tau[4] = -1e6;
    plant.set_joint_torques(&tau).expect("finite torques");
    assert_eq!(plant.joint_torques()[3], model.joints()[3].effort_limit);
    assert_eq!(plant.joint_torques()[4], -model.joints()[4].effort_limit);
    assert!(matches!(
        plant.set_external_wrench(model.n_bodies(), Force::zero()),
        Err(PlantError::NoSuchBody { .. })
    ));
    plant.set_gripper(Side::Right, GripperCommand::Closed);
    assert_eq!(plant.gripper(Side::Right), GripperCommand::Closed);
    assert_eq!(plant.gripper(Side::Left), GripperCommand::Open);
    let bad = PlantConfig {
        dt: 0.0,
        ..PlantConfig::default()
    };
    assert!(matches!(
        RapierPlant::new(model, &text, bad, &q),
        Err(PlantError::InvalidConfig { field: "dt", .. })
    ));
}

#[test]
fn same_inputs_give_bit_identical_trajectories() {
    let (model, text) = nadia_urdf();
    let mut q = model.neutral_configuration();
    q[2] = 1.03;
    let run = || {
        let mut plant =
            RapierPlant::new(model.clone(), &text, PlantConfig::default(), &q).expect("builds");
        let tau = DVector::from_fn(model.n_joints(), |i, _| 0.5 * (i as f64).sin());
        plant.set_joint_torques(&tau).expect("valid torques");
        for _ in 0..200 {
            plant.step();
        }
        (plant.configuration().clone(), plant.velocity().clone())
    };
    let (q1, v1) = run();
    let (q2, v2) = run();
    assert!(
        q1.iter()
            .zip(q2.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
    assert!(
        v1.iter()
            .zip(v2.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
}

/// Rapier's joint limits are the mechanical stops: a joint driven at full effort toward its
/// upper stop reaches it and stays there (robot in free fall, no contact).
#[test]
fn joint_limits_stop_a_joint_driven_at_full_effort() {
    let (model, text) = nadia_urdf();
    let elbow = model
        .joint_index("RIGHT_ELBOW_Y")
        .expect("the model has RIGHT_ELBOW_Y");
    let joint = &model.joints()[elbow];
    let mut q = model.neutral_configuration();
    q[2] = 5.0;
    q[7 + elbow] = joint.lower_limit + 0.5;
    let mut plant =
        RapierPlant::new(model.clone(), &text, PlantConfig::default(), &q).expect("builds");
    let mut tau = DVector::zeros(model.n_joints());
    tau[elbow] = joint.effort_limit;
    plant.set_joint_torques(&tau).expect("valid torques");
    let mut highest = f64::NEG_INFINITY;
    for _ in 0..500 {
        plant.step();
        highest = highest.max(plant.configuration()[7 + elbow]);
    }
    let last = plant.configuration()[7 + elbow];
    assert!(
        highest < joint.upper_limit + 0.01,
        "the elbow passed its stop at {} rad by {} rad",
        joint.upper_limit,
        highest - joint.upper_limit
    );
    assert!(
        (last - joint.upper_limit).abs() < 0.01,
        "the elbow rests at {last} rad, not at its stop {} rad",
        joint.upper_limit
    );
}

#[test]
fn unusable_collisions_and_missing_feet_are_reported() {
    let (model, text) = nadia_urdf();
    let q = model.neutral_configuration();
    // A mesh collision on the left foot.
    let start = text
        .find("<link name=\"LEFT_FOOT\">")
        .expect("nadia.urdf has LEFT_FOOT");
    let collision = start
        + text[start..]
            .find("<collision>")
            .expect("LEFT_FOOT has a collision");
    let geometry = collision
        + text[collision..]
            .find("<geometry>")
            .expect("the collision has a geometry");
    let end = geometry
        + text[geometry..]
            .find("</geometry>")
            .expect("closed geometry");
    let mesh = format!(
        "{}<geometry><mesh filename=\"foot.stl\"/>{}",
        &text[..geometry],
        &text[end..]
    );
    match RapierPlant::new(model.clone(), &mesh, PlantConfig::default(), &q) {
        Err(PlantError::UnsupportedCollision { link, reason }) => {
            assert_eq!(link, "LEFT_FOOT");
            assert!(reason.contains("foot.stl"), "{reason}");
        }
        other => panic!("expected UnsupportedCollision, got {:?}", other.err()),
    }
    let config = PlantConfig {
        foot_links: ["LEFT_HOOF".into(), "RIGHT_FOOT".into()],
        ..PlantConfig::default()
    };
    match RapierPlant::new(model, &text, config, &q) {
        Err(PlantError::NoSuchLink { name, .. }) => assert_eq!(name, "LEFT_HOOF"),
        other => panic!("expected NoSuchLink, got {:?}", other.err()),
    }
}

/// In flight every joint sees its lightest load, where explicit PD damping is closest to its
/// stability limit (DESIGN §6.3): the hold controller's gain rule must still settle a
/// perturbed posture (±0.1 rad on every joint) without chatter. (Damping sized on the
/// heavier `M_ii` instead puts an eigenvalue of `dt M⁻¹ K_d` at 3.2, past the limit of 2.)
#[test]
fn hold_controller_settles_a_perturbed_posture_in_flight() {
    use teleassist::control::{JointHold, JointHoldGains};
    let (model, text) = nadia_urdf();
    let config = PlantConfig::default();
    let mut q_ref = model.neutral_configuration();
    q_ref[2] = 6.0;
    let gains = JointHoldGains::from_effort_limits(&model, &q_ref, config.armature, 0.1, 1.0)
        .expect("valid gain rule");
    let mut controller = JointHold::new(&model, q_ref.clone(), gains, ["LEFT_SOLE", "RIGHT_SOLE"])
        .expect("the model has both soles");
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut q = q_ref.clone();
    for (i, joint) in model.joints().iter().enumerate() {
        q[7 + i] = (q[7 + i] + rng.random_range(-0.1..0.1))
            .clamp(joint.lower_limit + 0.01, joint.upper_limit - 0.01);
    }
    let mut plant = RapierPlant::new(model.clone(), &text, config, &q).expect("builds");
    let mut worst_limit_ratio = 0.0_f64;
    let mut late_rate = 0.0_f64;
    for tick in 0..600 {
        // The feedforward assumes support by the soles, which flight lacks: PD only here.
        let tau = controller.torques(&model, plant.configuration(), plant.velocity());
        let mut pd = tau.clone();
        for i in 0..model.n_joints() {
            let gains = controller.gains();
            pd[i] = gains.kp[i] * (q_ref[7 + i] - plant.configuration()[7 + i])
                - gains.kd[i] * plant.velocity()[6 + i];
        }
        plant.set_joint_torques(&pd).expect("finite torques");
        plant.step();
        for (i, joint) in model.joints().iter().enumerate() {
            worst_limit_ratio =
                worst_limit_ratio.max(plant.velocity()[6 + i].abs() / joint.velocity_limit);
        }
        if tick >= 500 {
            late_rate = late_rate.max(plant.velocity().rows(6, model.n_joints()).amax());
        }
    }
    let error =
        (plant.configuration().rows(7, model.n_joints()) - q_ref.rows(7, model.n_joints())).amax();
    assert!(
        worst_limit_ratio <= 1.0,
        "a joint reached {worst_limit_ratio} of its velocity limit"
    );
    assert!(
        late_rate < 0.1,
        "joint rates still reach {late_rate} rad/s after 0.5 s"
    );
    assert!(error < 0.005, "posture error {error} rad after 0.6 s");
}

/// Without the `mujoco` feature, asking for the MuJoCo plant is refused with what to do.
#[cfg(not(feature = "mujoco"))]
#[test]
fn the_mujoco_plant_needs_the_feature_and_says_how() {
    let (model, text) = nadia_urdf();
    let q = model.neutral_configuration();
    let error = match build_plant(model, &text, on(PlantBackend::Mujoco), &q, &[]) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a build without the feature made a MuJoCo plant"),
    };
    assert!(
        error.contains("`mujoco` feature") && error.contains("--no-default-features"),
        "{error}"
    );
}
