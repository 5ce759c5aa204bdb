//! Laws of rigid-body dynamics checked on random robots and on nadia.urdf.
//!
//! The random robots are trees of 1–10 links with revolute, continuous, prismatic and fixed
//! joints (some fixed links massless), random placements, axes, masses and box-shaped
//! inertias, and joint names drawn so that declaration order differs from the depth-first
//! order. Each law is one function used on both kinds of robot. Independent references:
//! finite differences through `integrate` for the Jacobians and the drift; per-link sums of
//! kinetic energy and momentum from the URDF's own `<inertial>` numbers (read with urdf-rs,
//! not through the merged model).

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use teleassist::pose::so3_log;
use teleassist::robot::{
    Data, FrameKind, JointKind, Model, ReferenceFrame, ccrba, ccrba_with_drift,
    center_of_mass_with_velocity, compute_frame_jacobian, compute_generalized_gravity,
    compute_joint_jacobians, crba, difference, frame_jacobian, frames_forward_kinematics,
    integrate, jacobian_center_of_mass, kinetic_energy, nadia_urdf_path, nonlinear_effects,
    randomize_joint_positions, rnea,
};

use crate::support::root;

// ---------------------------------------------------------------------------------------------
// Random robots

#[derive(Debug, Clone)]
struct LinkSpec {
    parent_fraction: f64,
    joint_type: usize,
    name_key: u16,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    massless_if_fixed: bool,
    mass: f64,
    dims: [f64; 3],
    com: [f64; 3],
    inertial_rpy: [f64; 3],
    lower: f64,
    span: f64,
}

fn vec3(range: std::ops::Range<f64>) -> impl Strategy<Value = [f64; 3]> {
    [range.clone(), range.clone(), range]
}

fn link_spec() -> impl Strategy<Value = LinkSpec> {
    (
        (
            0.0..1.0f64,
            0usize..4,
            any::<u16>(),
            vec3(-0.3..0.3),
            vec3(-3.1..3.1),
        ),
        (
            vec3(-1.0..1.0),
            any::<bool>(),
            0.1..10.0f64,
            vec3(0.02..0.5),
        ),
        (vec3(-0.1..0.1), vec3(-3.1..3.1), -2.0..0.5f64, 0.1..3.0f64),
    )
        .prop_map(
            |(
                (parent_fraction, joint_type, name_key, xyz, rpy),
                (axis, massless_if_fixed, mass, dims),
                (com, inertial_rpy, lower, span),
            )| LinkSpec {
                parent_fraction,
                joint_type,
                name_key,
                xyz,
                rpy,
                axis,
                massless_if_fixed,
                mass,
                dims,
                com,
                inertial_rpy,
                lower,
                span,
            },
        )
}

fn inertial_xml(spec: &LinkSpec) -> String {
    let [a, b, c] = spec.dims;
    let m = spec.mass;
    // Solid box a × b × c.
    let (ixx, iyy, izz) = (
        m * (b * b + c * c) / 12.0,
        m * (a * a + c * c) / 12.0,
        m * (a * a + b * b) / 12.0,
    );
    format!(
        "<inertial><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><mass value=\"{m}\"/>\
         <inertia ixx=\"{ixx}\" ixy=\"0\" ixz=\"0\" iyy=\"{iyy}\" iyz=\"0\" izz=\"{izz}\"/></inertial>",
        spec.com[0],
        spec.com[1],
        spec.com[2],
        spec.inertial_rpy[0],
        spec.inertial_rpy[1],
        spec.inertial_rpy[2]
    )
}

/// URDF text of a random tree: link 0 is the root, link i ≥ 1 hangs from a link < i.
fn random_urdf(root: &LinkSpec, links: &[LinkSpec]) -> String {
    let mut xml = String::from("<robot name=\"random\">\n");
    xml += &format!("<link name=\"l0\">{}</link>\n", inertial_xml(root));
    for (k, spec) in links.iter().enumerate() {
        let i = k + 1;
        let fixed = spec.joint_type == 3;
        if fixed && spec.massless_if_fixed {
            xml += &format!("<link name=\"l{i}\"/>\n");
        } else {
            xml += &format!("<link name=\"l{i}\">{}</link>\n", inertial_xml(spec));
        }
    }
    for (k, spec) in links.iter().enumerate() {
        let i = k + 1;
        let parent = ((spec.parent_fraction * i as f64) as usize).min(i - 1);
        let kind = ["revolute", "continuous", "prismatic", "fixed"][spec.joint_type];
        let mut axis = spec.axis;
        if Vector3::from(axis).norm() < 0.1 {
            axis = [0.0, 0.0, 1.0];
        }
        xml += &format!(
            "<joint name=\"j{:05}_{i}\" type=\"{kind}\"><parent link=\"l{parent}\"/>\
             <child link=\"l{i}\"/><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>\
             <axis xyz=\"{} {} {}\"/><limit lower=\"{}\" upper=\"{}\" effort=\"10\" velocity=\"3\"/>\
             </joint>\n",
            spec.name_key,
            spec.xyz[0],
            spec.xyz[1],
            spec.xyz[2],
            spec.rpy[0],
            spec.rpy[1],
            spec.rpy[2],
            axis[0],
            axis[1],
            axis[2],
            spec.lower,
            spec.lower + spec.span,
        );
    }
    xml + "</robot>\n"
}

fn random_robot() -> impl Strategy<Value = String> {
    (link_spec(), prop::collection::vec(link_spec(), 1..10))
        .prop_map(|(root, links)| random_urdf(&root, &links))
}

/// A state (q, v, a) with joints inside their limits (continuous ones in [−π, π]).
fn random_state(model: &Model, seed: u64) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut q = DVector::zeros(model.nq());
    for i in 0..3 {
        q[i] = rng.random_range(-1.0..1.0);
    }
    let quat = nalgebra::Quaternion::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let quat = if quat.norm() < 0.1 {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::new_normalize(quat)
    };
    q[3] = quat.i;
    q[4] = quat.j;
    q[5] = quat.k;
    q[6] = quat.w;
    randomize_joint_positions(model, &mut rng, &mut q);
    let v = DVector::from_fn(model.nv(), |_, _| rng.random_range(-2.0..2.0));
    let a = DVector::from_fn(model.nv(), |_, _| rng.random_range(-5.0..5.0));
    (q, v, a)
}

/// nadia.urdf as (model, text), or None with a message when the file is absent.
fn nadia() -> Option<(Model, String)> {
    let path = nadia_urdf_path();
    let Ok(text) = std::fs::read_to_string(&path) else {
        eprintln!("skipping: {} not found", path.display());
        return None;
    };
    let model = Model::from_urdf_str(&text).expect("nadia.urdf loads");
    Some((model, text))
}

fn max_abs<'a>(values: impl IntoIterator<Item = &'a f64>) -> f64 {
    values.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

// ---------------------------------------------------------------------------------------------
// Laws

fn mass_matrix_is_symmetric_positive_definite(
    model: &Model,
    seed: u64,
) -> Result<(), TestCaseError> {
    let (q, _, _) = random_state(model, seed);
    let mut data = Data::new(model);
    crba(model, &mut data, &q);
    let m = &data.m;
    prop_assert!((m - m.transpose()).amax() == 0.0, "M not symmetric");
    let eigen = m.clone().symmetric_eigen();
    let min = eigen.eigenvalues.min();
    prop_assert!(min > 0.0, "M has eigenvalue {min}");
    prop_assert!(m.clone().cholesky().is_some(), "Cholesky of M failed");
    Ok(())
}

fn rnea_equals_mass_matrix_times_acceleration_plus_bias(
    model: &Model,
    seed: u64,
) -> Result<(), TestCaseError> {
    let (q, v, a) = random_state(model, seed);
    let mut data = Data::new(model);
    crba(model, &mut data, &q);
    nonlinear_effects(model, &mut data, &q, &v);
    rnea(model, &mut data, &q, &v, &a);
    let expected = &data.m * &a + &data.nle;
    let error = max_abs((&data.tau - &expected).iter());
    prop_assert!(error <= 1e-9, "|RNEA − (M a + h)| = {error:e}");
    Ok(())
}

/// Gravity does work only through the centre of mass: `g(q) = −(m J_com)ᵀ g⃗`, and
/// `h(q, 0) = g(q)`.
fn generalized_gravity_is_weight_through_com_jacobian(
    model: &Model,
    seed: u64,
) -> Result<(), TestCaseError> {
    let (q, _, _) = random_state(model, seed);
    let mut data = Data::new(model);
    compute_generalized_gravity(model, &mut data, &q);
    jacobian_center_of_mass(model, &mut data, &q);
    let weight = model.gravity() * model.total_mass();
    let expected = -(data.jcom.transpose() * weight);
    let scale = 1.0 + expected.amax();
    let error = (&data.g - &expected).amax();
    prop_assert!(error <= 1e-9 * scale, "|g − (−m J_comᵀ g⃗)| = {error:e}");
    nonlinear_effects(model, &mut data, &q, &DVector::zeros(model.nv()));
    let error = (&data.nle - &data.g).amax();
    prop_assert!(error <= 1e-12 * scale, "|h(q, 0) − g(q)| = {error:e}");
    Ok(())
}

/// World placement (rotation, translation) of every frame at q.
fn frame_placements(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Vec<(Matrix3<f64>, Vector3<f64>)> {
    frames_forward_kinematics(model, data, q);
    data.o_m_f
        .iter()
        .map(|m| (m.rotation, m.translation))
        .collect()
}

fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    so3_log(&UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(*r),
    ))
}

const STEP: f64 = 1e-6;

fn jacobians_equal_finite_differences(model: &Model, seed: u64) -> Result<(), TestCaseError> {
    let (q, _, _) = random_state(model, seed);
    let nv = model.nv();
    let mut data = Data::new(model);
    let at_q = frame_placements(model, &mut data, &q);
    // Central differences of every frame's placement along each unit velocity, on the group.
    let mut plus = DVector::zeros(model.nq());
    let mut minus = DVector::zeros(model.nq());
    let mut numeric: Vec<Vec<(Vector3<f64>, Vector3<f64>)>> =
        vec![Vec::new(); model.frames().len()];
    for i in 0..nv {
        let mut e = DVector::zeros(nv);
        e[i] = 1.0;
        integrate(model, &q, &e, STEP, &mut plus);
        integrate(model, &q, &e, -STEP, &mut minus);
        let p = frame_placements(model, &mut data, &plus);
        let m = frame_placements(model, &mut data, &minus);
        for f in 0..model.frames().len() {
            let velocity = (p[f].1 - m[f].1) / (2.0 * STEP);
            let omega = rotation_vector(&(p[f].0 * m[f].0.transpose())) / (2.0 * STEP);
            numeric[f].push((velocity, omega));
        }
    }
    compute_joint_jacobians(model, &mut data, &q);
    let mut jacobian = Matrix6xX::zeros(nv);
    for (f, frame_columns) in numeric.iter().enumerate() {
        let (rotation, origin) = at_q[f];
        for reference in [
            ReferenceFrame::Local,
            ReferenceFrame::World,
            ReferenceFrame::LocalWorldAligned,
        ] {
            frame_jacobian(model, &mut data, f, reference, &mut jacobian);
            // The one-frame shortcut computes the same matrix from scratch.
            let mut direct = Matrix6xX::zeros(nv);
            compute_frame_jacobian(model, &mut Data::new(model), &q, f, reference, &mut direct);
            prop_assert!(
                (&direct - &jacobian).amax() == 0.0,
                "compute_frame_jacobian differs"
            );
            for (i, (velocity, omega)) in frame_columns.iter().enumerate() {
                let (linear, angular) = match reference {
                    ReferenceFrame::LocalWorldAligned => (*velocity, *omega),
                    ReferenceFrame::World => (velocity - omega.cross(&origin), *omega),
                    ReferenceFrame::Local => (
                        rotation.transpose() * velocity,
                        rotation.transpose() * omega,
                    ),
                };
                let column = jacobian.column(i);
                let error = (column.fixed_rows::<3>(0) - linear)
                    .amax()
                    .max((column.fixed_rows::<3>(3) - angular).amax());
                prop_assert!(
                    error <= 1e-6,
                    "frame {} {:?} column {i}: |J − finite difference| = {error:e}",
                    model.frames()[f].name,
                    reference
                );
            }
        }
    }
    // CoM Jacobian against the difference of the CoM.
    jacobian_center_of_mass(model, &mut data, &q);
    let jcom = data.jcom.clone();
    for i in 0..nv {
        let mut e = DVector::zeros(nv);
        e[i] = 1.0;
        integrate(model, &q, &e, STEP, &mut plus);
        integrate(model, &q, &e, -STEP, &mut minus);
        jacobian_center_of_mass(model, &mut data, &plus);
        let c_plus = data.com;
        jacobian_center_of_mass(model, &mut data, &minus);
        let c_minus = data.com;
        let error = (jcom.column(i) - (c_plus - c_minus) / (2.0 * STEP)).amax();
        prop_assert!(error <= 1e-6, "CoM Jacobian column {i}: error {error:e}");
    }
    Ok(())
}

/// Mass, centre of mass (link frame) and rotational inertia about it (link axes) of each URDF
/// link, straight from its `<inertial>`, keyed by link name.
fn urdf_link_inertias(urdf: &str) -> Vec<(String, f64, Vector3<f64>, Matrix3<f64>)> {
    let robot = urdf_rs::read_from_string(urdf).expect("test URDF parses");
    robot
        .links
        .iter()
        .map(|link| {
            let i = &link.inertial;
            let t = &i.inertia;
            let local = Matrix3::new(
                t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
            );
            let [r, p, y] = i.origin.rpy.0;
            let rot = *Rotation3::from_euler_angles(r, p, y).matrix();
            (
                link.name.clone(),
                i.mass.value,
                Vector3::from(i.origin.xyz.0),
                rot * local * rot.transpose(),
            )
        })
        .collect()
}

/// Per link: world rotation, world origin, and twist at its origin in world axes.
fn link_motions(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    name: &str,
) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let f = model
        .frame_index_of_kind(name, FrameKind::Link)
        .expect("every link is a frame");
    let mut j = Matrix6xX::zeros(model.nv());
    compute_joint_jacobians(model, data, q);
    frame_jacobian(model, data, f, ReferenceFrame::LocalWorldAligned, &mut j);
    let twist = &j * v;
    let placement = data.o_m_f[f];
    (
        placement.rotation,
        placement.translation,
        twist.fixed_rows::<3>(0).into_owned(),
        twist.fixed_rows::<3>(3).into_owned(),
    )
}

fn kinetic_energy_equals_sum_over_links(
    model: &Model,
    urdf: &str,
    seed: u64,
) -> Result<(), TestCaseError> {
    let (q, v, _) = random_state(model, seed);
    let mut data = Data::new(model);
    crba(model, &mut data, &q);
    let quadratic = 0.5 * v.dot(&(&data.m * &v));
    let mut sum = 0.0;
    for (name, mass, com, inertia) in urdf_link_inertias(urdf) {
        let (r, _, v_origin, omega) = link_motions(model, &mut data, &q, &v, &name);
        let v_com = v_origin + omega.cross(&(r * com));
        let omega_local = r.transpose() * omega;
        sum += 0.5 * mass * v_com.norm_squared() + 0.5 * omega_local.dot(&(inertia * omega_local));
    }
    let from_data = kinetic_energy(model, &mut data, &q, &v);
    let scale = 1.0 + quadratic.abs();
    prop_assert!(
        (quadratic - sum).abs() <= 1e-9 * scale,
        "½vᵀMv {quadratic} vs Σ links {sum}"
    );
    prop_assert!(
        (from_data - sum).abs() <= 1e-9 * scale,
        "kinetic_energy {from_data} vs Σ links {sum}"
    );
    Ok(())
}

fn centroidal_momentum_equals_sum_over_links(
    model: &Model,
    urdf: &str,
    seed: u64,
) -> Result<(), TestCaseError> {
    let (q, v, _) = random_state(model, seed);
    let mut data = Data::new(model);
    let links = urdf_link_inertias(urdf);
    let mut parts = Vec::new();
    let (mut total_mass, mut weighted) = (0.0, Vector3::zeros());
    for (name, mass, com, inertia) in &links {
        let (r, p, v_origin, omega) = link_motions(model, &mut data, &q, &v, name);
        let c = p + r * com;
        let linear = (v_origin + omega.cross(&(r * com))) * *mass;
        let spin = r * inertia * r.transpose() * omega;
        total_mass += mass;
        weighted += c * *mass;
        parts.push((c, linear, spin));
    }
    let g = weighted / total_mass;
    let (mut linear, mut angular) = (Vector3::zeros(), Vector3::zeros());
    for (c, l, spin) in parts {
        linear += l;
        angular += spin + (c - g).cross(&l);
    }
    ccrba(model, &mut data, &q, &v);
    let hg = &data.ag * &v;
    let scale = 1.0 + linear.amax().max(angular.amax());
    prop_assert!(
        (data.com - g).amax() <= 1e-9 * (1.0 + g.amax()),
        "CoM {} vs {}",
        data.com,
        g
    );
    prop_assert!(
        (hg.fixed_rows::<3>(0) - linear).amax() <= 1e-9 * scale,
        "linear momentum"
    );
    prop_assert!(
        (hg.fixed_rows::<3>(3) - angular).amax() <= 1e-9 * scale,
        "angular momentum"
    );
    prop_assert!((data.hg - hg).amax() <= 1e-12 * scale, "data.hg ≠ A_G v");
    prop_assert!(
        (data.vcom - linear / total_mass).amax() <= 1e-9 * scale,
        "CoM velocity"
    );
    let (com, vcom) = (data.com, data.vcom);
    center_of_mass_with_velocity(model, &mut data, &q, &v);
    prop_assert!(
        (data.com - com).amax() <= 1e-12 * (1.0 + g.amax()),
        "center_of_mass ≠ ccrba's"
    );
    prop_assert!(
        (data.vcom - vcom).amax() <= 1e-12 * scale,
        "center_of_mass_with_velocity ≠ ccrba's"
    );
    Ok(())
}

/// `Ȧ_G v` is the rate of `h_G = A_G(q) v` along `q(t) = q ⊕ t v` at constant v.
fn centroidal_drift_equals_finite_difference(
    model: &Model,
    seed: u64,
) -> Result<(), TestCaseError> {
    let (q, v, _) = random_state(model, seed);
    let mut data = Data::new(model);
    ccrba_with_drift(model, &mut data, &q, &v);
    let drift = data.dag_v;
    let scale = 1.0 + data.hg.amax();
    let mut plus = DVector::zeros(model.nq());
    let mut minus = DVector::zeros(model.nq());
    integrate(model, &q, &v, STEP, &mut plus);
    integrate(model, &q, &v, -STEP, &mut minus);
    ccrba(model, &mut data, &plus, &v);
    let h_plus = data.hg;
    ccrba(model, &mut data, &minus, &v);
    let h_minus = data.hg;
    let error = (drift - (h_plus - h_minus) / (2.0 * STEP)).amax();
    prop_assert!(
        error <= 1e-6 * scale,
        "|Ȧ_G v − finite difference| = {error:e}"
    );
    Ok(())
}

fn integrate_keeps_quaternion_unit_and_inverts_difference(
    model: &Model,
    seed: u64,
) -> Result<(), TestCaseError> {
    let (q, v, _) = random_state(model, seed);
    let mut out = DVector::zeros(model.nq());
    let mut current = q.clone();
    // Many large steps: the norm must not drift.
    for _ in 0..200 {
        integrate(model, &current, &(&v * 10.0), 0.05, &mut out);
        current.copy_from(&out);
        let norm = current.fixed_rows::<4>(3).norm();
        prop_assert!((norm - 1.0).abs() <= 1e-12, "quaternion norm {norm}");
    }
    // difference(q, q ⊕ v) = v while the rotation stays below π.
    let v = &v * 0.5; // |ω| ≤ √3 < π
    integrate(model, &q, &v, 1.0, &mut out);
    let mut back = DVector::zeros(model.nv());
    difference(model, &q, &out, &mut back);
    let error = (&back - &v).amax();
    prop_assert!(error <= 1e-9, "difference(q, q ⊕ v) ≠ v: {error:e}");
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Runners

fn load(urdf: &str) -> Result<Model, TestCaseError> {
    Model::from_urdf_str(urdf)
        .map_err(|e| TestCaseError::fail(format!("generated URDF refused: {e}")))
}

proptest! {
    #[test]
    fn random_robot_mass_matrix_is_symmetric_positive_definite(urdf in random_robot(), seed in any::<u64>()) {
        mass_matrix_is_symmetric_positive_definite(&load(&urdf)?, seed)?;
    }

    #[test]
    fn random_robot_rnea_equals_m_a_plus_h(urdf in random_robot(), seed in any::<u64>()) {
        rnea_equals_mass_matrix_times_acceleration_plus_bias(&load(&urdf)?, seed)?;
    }

    #[test]
    fn random_robot_generalized_gravity_is_weight_through_com_jacobian(urdf in random_robot(), seed in any::<u64>()) {
        generalized_gravity_is_weight_through_com_jacobian(&load(&urdf)?, seed)?;
    }

    #[test]
    fn random_robot_jacobians_equal_finite_differences(urdf in random_robot(), seed in any::<u64>()) {
        jacobians_equal_finite_differences(&load(&urdf)?, seed)?;
    }

    #[test]
    fn random_robot_kinetic_energy_equals_sum_over_links(urdf in random_robot(), seed in any::<u64>()) {
        kinetic_energy_equals_sum_over_links(&load(&urdf)?, &urdf, seed)?;
    }

    #[test]
    fn random_robot_centroidal_momentum_equals_sum_over_links(urdf in random_robot(), seed in any::<u64>()) {
        centroidal_momentum_equals_sum_over_links(&load(&urdf)?, &urdf, seed)?;
    }

    #[test]
    fn random_robot_centroidal_drift_equals_finite_difference(urdf in random_robot(), seed in any::<u64>()) {
        centroidal_drift_equals_finite_difference(&load(&urdf)?, seed)?;
    }

    #[test]
    fn random_robot_integrate_keeps_quaternion_unit(urdf in random_robot(), seed in any::<u64>()) {
        integrate_keeps_quaternion_unit_and_inverts_difference(&load(&urdf)?, seed)?;
    }
}

proptest! {
    #[test]
    fn nadia_mass_matrix_is_symmetric_positive_definite(seed in any::<u64>()) {
        if let Some((model, _)) = nadia() { mass_matrix_is_symmetric_positive_definite(&model, seed)?; }
    }

    #[test]
    fn nadia_rnea_equals_m_a_plus_h(seed in any::<u64>()) {
        if let Some((model, _)) = nadia() { rnea_equals_mass_matrix_times_acceleration_plus_bias(&model, seed)?; }
    }

    #[test]
    fn nadia_generalized_gravity_is_weight_through_com_jacobian(seed in any::<u64>()) {
        if let Some((model, _)) = nadia() { generalized_gravity_is_weight_through_com_jacobian(&model, seed)?; }
    }

    #[test]
    fn nadia_jacobians_equal_finite_differences(seed in any::<u64>()) {
        if let Some((model, _)) = nadia() { jacobians_equal_finite_differences(&model, seed)?; }
    }

    #[test]
    fn nadia_kinetic_energy_equals_sum_over_links(seed in any::<u64>()) {
        if let Some((model, text)) = nadia() { kinetic_energy_equals_sum_over_links(&model, &text, seed)?; }
    }

    #[test]
    fn nadia_centroidal_momentum_equals_sum_over_links(seed in any::<u64>()) {
        if let Some((model, text)) = nadia() { centroidal_momentum_equals_sum_over_links(&model, &text, seed)?; }
    }

    #[test]
    fn nadia_centroidal_drift_equals_finite_difference(seed in any::<u64>()) {
        if let Some((model, _)) = nadia() { centroidal_drift_equals_finite_difference(&model, seed)?; }
    }

    #[test]
    fn nadia_integrate_keeps_quaternion_unit(seed in any::<u64>()) {
        if let Some((model, _)) = nadia() { integrate_keeps_quaternion_unit_and_inverts_difference(&model, seed)?; }
    }
}

// ---------------------------------------------------------------------------------------------
// Structure

fn branched() -> Model {
    let path = root().join("tests/data/urdf/branched.urdf");
    Model::from_urdf_file(&path).expect("branched.urdf loads")
}

#[test]
fn joint_order_is_depth_first_with_siblings_by_name() {
    // torso's children: `axle`'s parent `rail` < `shoulder` by name, so the slider branch first.
    let model = branched();
    assert_eq!(model.joint_names(), ["rail", "axle", "shoulder", "elbow"]);
    assert_eq!(model.nq(), 11);
    assert_eq!(model.nv(), 10);
    assert_eq!(model.joint_index("elbow"), Some(3));
    assert_eq!(model.joints()[0].kind, JointKind::Prismatic);
    assert!(model.joints()[1].upper_limit.is_infinite());
}

#[test]
fn fixed_links_are_merged_and_remain_frames() {
    let model = branched();
    // torso, slider, wheel, upper_arm, forearm (+ hand, palm merged).
    assert_eq!(model.n_bodies(), 5);
    let expected_mass = 10.0 + 2.0 + 1.5 + 0.4 + 0.8 + 1.2;
    assert!((model.total_mass() - expected_mass).abs() < 1e-12);
    let palm = model.frame_index("palm").expect("palm frame");
    let hand = model.frame_index("hand").expect("hand frame");
    let forearm = model.frame_index("forearm").expect("forearm frame");
    let frames = model.frames();
    assert_eq!(frames[palm].body, frames[forearm].body);
    assert_eq!(frames[hand].body, frames[forearm].body);
    assert_eq!(
        model
            .frame_index_of_kind("palm_frame", FrameKind::FixedJoint)
            .map(|i| frames[i].body),
        Some(frames[forearm].body)
    );
    // Palm sits 0.08 m below the hand along the hand's z axis.
    let mut data = Data::new(&model);
    let q = model.neutral_configuration();
    frames_forward_kinematics(&model, &mut data, &q);
    let offset = data.o_m_f[hand].rotation.transpose()
        * (data.o_m_f[palm].translation - data.o_m_f[hand].translation);
    assert!((offset - Vector3::new(0.0, 0.0, -0.08)).norm() < 1e-12);
}

#[test]
fn nadia_joint_order_equals_pinocchio_order() {
    let fixture = root().join("fixtures/pinocchio_nadia.json");
    let (Some((model, _)), Ok(text)) = (nadia(), std::fs::read_to_string(&fixture)) else {
        eprintln!("skipping: nadia.urdf or {} missing", fixture.display());
        return;
    };
    let json: serde_json::Value = serde_json::from_str(&text).expect("fixture is JSON");
    let names: Vec<&str> = json["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|n| n.as_str().expect("name"))
        .collect();
    assert_eq!(model.joint_names(), names.as_slice());
}

#[test]
fn armature_adds_to_the_diagonal_and_keeps_rnea_consistent() {
    let plain = branched();
    let armature = [0.02, 0.01, 0.03, 0.04];
    let geared = plain
        .clone()
        .with_armature(&armature)
        .expect("valid armature");
    let (q, v, a) = random_state(&plain, 3);
    let (mut d0, mut d1) = (Data::new(&plain), Data::new(&geared));
    crba(&plain, &mut d0, &q);
    crba(&geared, &mut d1, &q);
    let mut added = DVector::zeros(plain.nv());
    added.rows_mut(6, 4).copy_from_slice(&armature);
    assert!((&d1.m - &d0.m - DMatrix::from_diagonal(&added)).amax() < 1e-15);
    nonlinear_effects(&geared, &mut d1, &q, &v);
    rnea(&geared, &mut d1, &q, &v, &a);
    assert!((&d1.tau - (&d1.m * &a + &d1.nle)).amax() < 1e-9);
    assert!(plain.clone().with_armature(&[0.1]).is_err());
    assert!(plain.with_armature(&[0.1, -1.0, 0.0, 0.0]).is_err());
}
