//! Law of the frame acceleration drift: `J̇ v` ([`frame_acceleration_drift`]) is the time
//! derivative of the `LocalWorldAligned` frame twist `J(q) v` along the motion `q(t) = q ⊕ v t`
//! (constant v, i.e. q̈ = 0), checked by central finite differences on nadia.urdf at random
//! configurations and velocities, and against the closed form of a spinning link.

use nalgebra::{DVector, Matrix6xX, Vector3, Vector6};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use teleassist::robot::{
    Data, Model, ReferenceFrame, ccrba_with_drift, compute_acceleration_drift,
    compute_frame_jacobian, frame_acceleration_drift, integrate, randomize_joint_positions,
};

use crate::support::nadia;

/// `J(q ⊕ v t) v` at time `t`.
fn twist_along(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    t: f64,
    frame: usize,
) -> Vector6<f64> {
    let mut qt = q.clone();
    integrate(model, q, v, t, &mut qt);
    let mut j = Matrix6xX::zeros(model.nv());
    compute_frame_jacobian(
        model,
        data,
        &qt,
        frame,
        ReferenceFrame::LocalWorldAligned,
        &mut j,
    );
    let twist = &j * v;
    Vector6::from_iterator(twist.iter().copied())
}

proptest! {
    #[test]
    fn drift_is_the_derivative_of_the_frame_twist(seed in any::<u64>(), frame_pick in 0.0..1.0f64) {
        let model = nadia();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut q = model.neutral_configuration();
        randomize_joint_positions(&model, &mut rng, &mut q);
        let mut v_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        let v = DVector::from_fn(model.nv(), |_, _| rand::RngExt::random_range(&mut v_rng, -1.5..1.5));
        let frame = ((frame_pick * model.frames().len() as f64) as usize).min(model.frames().len() - 1);

        let mut data = Data::new(&model);
        compute_acceleration_drift(&model, &mut data, &q, &v);
        let drift = frame_acceleration_drift(&model, &mut data, frame);

        let h = 1e-5;
        let forward = twist_along(&model, &mut data, &q, &v, h, frame);
        let backward = twist_along(&model, &mut data, &q, &v, -h, frame);
        let numeric = (forward - backward) / (2.0 * h);
        // Central differences: error O(h² |v|³ · lever arms) ≈ 1e-8 here, far below 1e-5.
        let scale = 1.0 + numeric.amax();
        prop_assert!((drift - numeric).amax() < 1e-5 * scale,
            "frame {}: analytic {:?}, numeric {:?}", model.frames()[frame].name, drift, numeric);
    }
}

/// A point at radius r on a link spinning at ω about a fixed axis has the centripetal
/// acceleration ω² r toward the axis and no angular acceleration.
#[test]
fn spinning_link_has_centripetal_drift() {
    let urdf = r#"<robot name="spin">
        <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
        <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
        <link name="tip"/>
        <joint name="spin" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
        <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
    </robot>"#;
    let model = Model::from_urdf_str(urdf).expect("loads");
    let tip = model.frame_index("tip").expect("tip frame");
    let mut data = Data::new(&model);
    let q = model.neutral_configuration();
    let mut v = DVector::zeros(model.nv());
    let omega = 2.0;
    v[6] = omega;
    compute_acceleration_drift(&model, &mut data, &q, &v);
    let drift = frame_acceleration_drift(&model, &mut data, tip);
    let expected_linear = Vector3::new(-omega * omega * 0.5, 0.0, 0.0);
    assert!(
        (drift.fixed_rows::<3>(0) - expected_linear).norm() < 1e-12,
        "{drift:?}"
    );
    assert!(drift.fixed_rows::<3>(3).norm() < 1e-12, "{drift:?}");
}

/// [`ccrba_with_drift`] leaves the drifts [`compute_acceleration_drift`] would, to the bit: the
/// whole-body controller reads every frame's `J̇ v` after it without the second pass.
#[test]
fn centroidal_drift_leaves_the_frame_drifts_of_the_acceleration_drift() {
    let model = nadia();
    let (mut ours, mut theirs) = (Data::new(&model), Data::new(&model));
    for seed in 0..8u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut q = model.neutral_configuration();
        randomize_joint_positions(&model, &mut rng, &mut q);
        let v = DVector::from_fn(model.nv(), |_, _| {
            rand::RngExt::random_range(&mut rng, -1.5..1.5)
        });
        ccrba_with_drift(&model, &mut ours, &q, &v);
        compute_acceleration_drift(&model, &mut theirs, &q, &v);
        for frame in 0..model.frames().len() {
            let (a, b) = (
                frame_acceleration_drift(&model, &mut ours, frame),
                frame_acceleration_drift(&model, &mut theirs, frame),
            );
            let bits = |x: Vector6<f64>| x.map(f64::to_bits);
            assert_eq!(bits(a), bits(b), "seed {seed}, frame {frame}");
        }
    }
}
