//! The plant-level stand checks, as functions of the plant backend, with their thresholds:
//! tests/world/sim_stand.rs runs them on rapier, tests/mujoco/mujoco_plant.rs on MuJoCo.

use std::time::Instant;

use teleassist::control::{JointHold, JointHoldGains};
use teleassist::robot::{
    Data, Model, NOMINAL_PELVIS_HEIGHT, center_of_mass, frames_forward_kinematics,
    nominal_configuration,
};
use teleassist::sim::{Plant, PlantBackend, PlantConfig, Side, build_plant};
/// Position error at which the hold PD reaches a joint's effort limit, rad.
pub const SATURATION_ERROR: f64 = 0.1;
/// Damping ratio of the hold PD on the lightest load of each joint.
pub const DAMPING_RATIO: f64 = 1.0;
/// A sole corner higher than this above its start has lifted, m.
pub const LIFT_THRESHOLD: f64 = 1e-3;
/// Slack on the position limits for rapier's limit constraints (they are solved, not exact).
pub const LIMIT_SLACK: f64 = 1e-3;

pub const CORNERS: [&str; 4] = [
    "SOLE_FRONT_LEFT",
    "SOLE_FRONT_RIGHT",
    "SOLE_BACK_LEFT",
    "SOLE_BACK_RIGHT",
];

#[derive(Debug, Default)]
pub struct StandReport {
    seconds: f64,
    wall_seconds: f64,
    com_drift: f64,
    pelvis_height_change: f64,
    foot_slip: f64,
    foot_lift: f64,
    min_normal_force: f64,
    /// Mean over the last second of (total vertical contact force / weight − 1).
    support_error: f64,
    /// Largest distance of a foot's centre of pressure outside its sole rectangle, m.
    cop_outside: f64,
    worst_position_violation: f64,
    worst_velocity_ratio: f64,
    worst_torque_ratio: f64,
}

/// nadia at the nominal pose on the ground, with the joint hold that keeps it there.
pub fn standing_robot(backend: PlantBackend) -> (Model, Box<dyn Plant>, JointHold) {
    let (model, text) = super::nadia_urdf();
    let config = PlantConfig {
        backend,
        ..PlantConfig::default()
    };
    let q0 = nominal_configuration(&model);
    let gains = JointHoldGains::from_effort_limits(
        &model,
        &q0,
        config.armature,
        SATURATION_ERROR,
        DAMPING_RATIO,
    )
    .expect("valid gain rule");
    let controller = JointHold::new(&model, q0.clone(), gains, ["LEFT_SOLE", "RIGHT_SOLE"])
        .expect("the model has both soles");
    let (plant, _) = build_plant(model.clone(), &text, config, &q0, &[]).expect("the plant builds");
    (model, plant, controller)
}

pub fn run_stand(seconds: f64, backend: PlantBackend) -> StandReport {
    let (model, mut plant, mut controller) = standing_robot(backend);
    let q0 = nominal_configuration(&model);

    let mut data = Data::new(&model);
    let corner_frames: Vec<usize> = ["LEFT", "RIGHT"]
        .iter()
        .flat_map(|side| CORNERS.iter().map(move |c| format!("{side}_{c}")))
        .map(|name| {
            model
                .frame_index(&name)
                .expect("the model has every sole corner")
        })
        .collect();
    frames_forward_kinematics(&model, &mut data, &q0);
    let corner_start: Vec<_> = corner_frames
        .iter()
        .map(|&f| data.o_m_f[f].translation)
        .collect();
    center_of_mass(&model, &mut data, &q0);
    let com_start = data.com;
    let sole_frames = ["LEFT_SOLE", "RIGHT_SOLE"]
        .map(|name| &model.frames()[model.frame_index(name).expect("the model has both soles")]);
    let sole_bodies = sole_frames.map(|f| f.body);
    let sole_placements = sole_frames.map(|f| f.placement);

    let steps = (seconds / plant.dt()).round() as u64;
    let last_second = (1.0 / plant.dt()).round() as u64;
    let weight = model.total_mass() * -model.gravity().z;
    let mut report = StandReport {
        seconds,
        min_normal_force: f64::INFINITY,
        cop_outside: f64::NEG_INFINITY,
        ..StandReport::default()
    };
    let mut support_sum = 0.0;
    let mut support_count = 0.0_f64;
    let start = Instant::now();
    for tick in 0..steps {
        let tau = controller.torques(&model, plant.configuration(), plant.velocity());
        for (i, joint) in model.joints().iter().enumerate() {
            report.worst_torque_ratio = report
                .worst_torque_ratio
                .max(tau[i].abs() / joint.effort_limit);
        }
        plant.set_joint_torques(tau).expect("finite torques");
        plant.step();

        let q = plant.configuration();
        let v = plant.velocity();
        for (i, joint) in model.joints().iter().enumerate() {
            let violation = (joint.lower_limit - q[7 + i]).max(q[7 + i] - joint.upper_limit);
            report.worst_position_violation = report.worst_position_violation.max(violation);
            report.worst_velocity_ratio = report
                .worst_velocity_ratio
                .max(v[6 + i].abs() / joint.velocity_limit);
        }
        center_of_mass(&model, &mut data, q);
        let com = data.com;
        report.com_drift = report.com_drift.max((com - com_start).xy().norm());
        report.pelvis_height_change = report
            .pelvis_height_change
            .max((q[2] - NOMINAL_PELVIS_HEIGHT).abs());
        frames_forward_kinematics(&model, &mut data, q);
        for (&f, start) in corner_frames.iter().zip(&corner_start) {
            let p = data.o_m_f[f].translation;
            report.foot_slip = report.foot_slip.max((p - start).xy().norm());
            report.foot_lift = report.foot_lift.max(p.z - start.z);
        }
        let mut vertical = 0.0;
        for side in Side::BOTH {
            let contact = plant.foot_contact(side);
            // Centre of pressure from the wrench about the sole origin, against the corners.
            let sole = plant.body_pose(sole_bodies[side.index()])
                * sole_placements[side.index()].to_isometry();
            let o = sole.translation.vector;
            let m = contact.wrench.angular;
            let fz = contact.wrench.linear.z;
            if fz > 0.0 {
                let cop = nalgebra::Vector2::new(o.x - m.y / fz, o.y + m.x / fz);
                let corners = &corner_frames[4 * side.index()..4 * side.index() + 4];
                let xs = corners.iter().map(|&f| data.o_m_f[f].translation.x);
                let ys = corners.iter().map(|&f| data.o_m_f[f].translation.y);
                let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                });
                let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                    (a.min(y), b.max(y))
                });
                let outside = (x0 - cop.x).max(cop.x - x1).max(y0 - cop.y).max(cop.y - y1);
                report.cop_outside = report.cop_outside.max(outside);
            }
            report.min_normal_force = report.min_normal_force.min(contact.normal_force);
            vertical += contact.wrench.linear.z;
        }
        if tick + last_second >= steps {
            support_sum += vertical / weight - 1.0;
            support_count += 1.0;
        }
    }
    report.wall_seconds = start.elapsed().as_secs_f64();
    report.support_error = support_sum / support_count.max(1.0);
    eprintln!(
        "{backend}: stand {:.1} s (wall {:.2} s, real-time factor {:.2}): CoM drift {:.3} mm, pelvis height \
         change {:.3} mm, foot slip {:.3} mm, foot lift {:.3} mm, min normal force {:.1} N, \
         support force error {:+.4}, centre of pressure {:+.1} mm outside the soles, worst position-limit violation {:.2e} rad, velocity {:.3} \
         and torque {:.3} of their limits",
        report.seconds,
        report.wall_seconds,
        report.seconds / report.wall_seconds,
        report.com_drift * 1e3,
        report.pelvis_height_change * 1e3,
        report.foot_slip * 1e3,
        report.foot_lift * 1e3,
        report.min_normal_force,
        report.support_error,
        report.cop_outside * 1e3,
        report.worst_position_violation,
        report.worst_velocity_ratio,
        report.worst_torque_ratio,
    );
    report
}

pub fn assert_stands(report: &StandReport) {
    assert!(
        report.com_drift < 5e-3,
        "CoM drifted {} m horizontally",
        report.com_drift
    );
    assert!(
        report.pelvis_height_change < 1e-2,
        "pelvis height changed by {} m",
        report.pelvis_height_change
    );
    assert!(
        report.foot_slip < 2e-3,
        "a foot slipped {} m",
        report.foot_slip
    );
    assert!(
        report.foot_lift < LIFT_THRESHOLD,
        "a sole corner lifted {} m",
        report.foot_lift
    );
    assert!(
        report.min_normal_force > 0.0,
        "a foot lost contact (normal force {} N)",
        report.min_normal_force
    );
    // The contact wrenches carry the weight (checks their read-out).
    assert!(
        report.support_error.abs() < 0.01,
        "feet carry {} of the weight on average over the last second",
        1.0 + report.support_error
    );
    assert!(
        report.cop_outside <= 0.0,
        "a centre of pressure left its sole by {} m",
        report.cop_outside
    );
    assert!(
        report.worst_position_violation < LIMIT_SLACK,
        "a joint left its position range by {} rad",
        report.worst_position_violation
    );
    assert!(
        report.worst_velocity_ratio <= 1.0,
        "a joint reached {} of its velocity limit",
        report.worst_velocity_ratio
    );
    assert!(
        report.worst_torque_ratio <= 1.0,
        "the controller asked {} of a joint's effort limit",
        report.worst_torque_ratio
    );
}

/// The per-foot contact wrenches carry the tangential load too: under a steady horizontal
/// push on the pelvis the friction forces of both feet and the push add up to the rate of
/// the robot's horizontal momentum (Newton, over one second; the robot sways a little under
/// the compliant hold, so the momentum term is measured, not assumed zero).
pub fn contact_friction_balances_a_steady_push(backend: PlantBackend) {
    let (model, mut plant, mut controller) = standing_robot(backend);
    let push = nalgebra::Vector3::new(30.0, -20.0, 0.0);
    plant
        .set_external_wrench(
            0,
            teleassist::robot::Force {
                linear: push,
                angular: nalgebra::Vector3::zeros(),
            },
        )
        .expect("a finite wrench");
    let mut data = Data::new(&model);
    let dt = plant.dt();
    let mut com = |plant: &dyn Plant| {
        center_of_mass(&model, &mut data, plant.configuration());
        data.com
    };
    let (first, last) = (1000, 2000);
    let mut friction_sum = nalgebra::Vector3::zeros();
    let mut samples = 0.0;
    let mut previous = com(&*plant);
    let mut com_velocity = [nalgebra::Vector3::zeros(); 2];
    for tick in 1..=last {
        let tau = controller.torques(&model, plant.configuration(), plant.velocity());
        plant.set_joint_torques(tau).expect("finite torques");
        plant.step();
        let now = com(&*plant);
        // The CoM velocity over the step just taken.
        let velocity = (now - previous) / dt;
        previous = now;
        if tick == first {
            com_velocity[0] = velocity;
        } else if tick > first {
            for side in Side::BOTH {
                friction_sum += plant.foot_contact(side).wrench.linear;
            }
            samples += 1.0;
        }
        if tick == last {
            com_velocity[1] = velocity;
        }
    }
    let mean = friction_sum / samples;
    let momentum_rate = model.total_mass() * (com_velocity[1] - com_velocity[0]) / (samples * dt);
    let error = (mean.xy() + push.xy() - momentum_rate.xy()).norm();
    println!(
        "{backend}: mean contact force {:?} N, push {:?} N, momentum rate {:?} N",
        mean.xy(),
        push.xy(),
        momentum_rate.xy()
    );
    assert!(
        error < 0.02 * push.norm(),
        "mean horizontal contact force {:?} N and the push {:?} N do not make the momentum rate {:?} N",
        mean.xy(),
        push.xy(),
        momentum_rate.xy()
    );
}
