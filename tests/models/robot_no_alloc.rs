//! Per-tick calls allocate nothing once `Data` exists: a counting global allocator records
//! the allocations made on this test's thread while every algorithm runs.

use nalgebra::{DVector, Matrix6xX};
use teleassist::robot::{
    Data, Model, ReferenceFrame, ccrba, ccrba_with_drift, center_of_mass,
    center_of_mass_with_velocity, compute_frame_jacobian, compute_generalized_gravity,
    compute_joint_jacobians, crba, difference, forward_kinematics_with_velocity, frame_jacobian,
    frames_forward_kinematics, integrate, jacobian_center_of_mass, kinetic_energy,
    nonlinear_effects, rnea,
};

use crate::support::counting_alloc::allocations_during;
use crate::support::root;

/// One algorithm call on (data, Jacobian buffer, configuration buffer, tangent buffer).
type Call<'a> = dyn Fn(&mut Data, &mut Matrix6xX<f64>, &mut DVector<f64>, &mut DVector<f64>) + 'a;

fn check(model: &Model) {
    // The counter sees allocations at all (Data::new allocates its buffers).
    assert!(allocations_during(|| drop(Data::new(model))) > 0);
    let mut data = Data::new(model);
    let mut q = model.neutral_configuration();
    for i in 7..model.nq() {
        q[i] = 0.1 * ((i % 3) as f64 - 1.0);
    }
    let v = DVector::from_fn(model.nv(), |i, _| 0.05 * i as f64 - 0.3);
    let a = DVector::from_fn(model.nv(), |i, _| 0.3 - 0.02 * i as f64);
    let mut jacobian = Matrix6xX::zeros(model.nv());
    let mut q_next = DVector::zeros(model.nq());
    let mut dv = DVector::zeros(model.nv());
    let frame = model.frames().len() - 1;
    let calls: Vec<(&str, Box<Call<'_>>)> = vec![
        (
            "frames_forward_kinematics",
            Box::new(|d, _, _, _| frames_forward_kinematics(model, d, &q)),
        ),
        (
            "forward_kinematics_with_velocity",
            Box::new(|d, _, _, _| forward_kinematics_with_velocity(model, d, &q, &v)),
        ),
        (
            "compute_joint_jacobians + frame_jacobian",
            Box::new(|d, j, _, _| {
                compute_joint_jacobians(model, d, &q);
                for rf in [
                    ReferenceFrame::Local,
                    ReferenceFrame::World,
                    ReferenceFrame::LocalWorldAligned,
                ] {
                    frame_jacobian(model, d, frame, rf, j);
                }
            }),
        ),
        (
            "compute_frame_jacobian",
            Box::new(|d, j, _, _| {
                compute_frame_jacobian(model, d, &q, frame, ReferenceFrame::Local, j)
            }),
        ),
        ("crba", Box::new(|d, _, _, _| crba(model, d, &q))),
        ("rnea", Box::new(|d, _, _, _| rnea(model, d, &q, &v, &a))),
        (
            "nonlinear_effects",
            Box::new(|d, _, _, _| nonlinear_effects(model, d, &q, &v)),
        ),
        (
            "compute_generalized_gravity",
            Box::new(|d, _, _, _| compute_generalized_gravity(model, d, &q)),
        ),
        (
            "center_of_mass",
            Box::new(|d, _, _, _| center_of_mass(model, d, &q)),
        ),
        (
            "center_of_mass_with_velocity",
            Box::new(|d, _, _, _| center_of_mass_with_velocity(model, d, &q, &v)),
        ),
        (
            "jacobian_center_of_mass",
            Box::new(|d, _, _, _| jacobian_center_of_mass(model, d, &q)),
        ),
        ("ccrba", Box::new(|d, _, _, _| ccrba(model, d, &q, &v))),
        (
            "ccrba_with_drift",
            Box::new(|d, _, _, _| ccrba_with_drift(model, d, &q, &v)),
        ),
        (
            "kinetic_energy",
            Box::new(|d, _, _, _| {
                kinetic_energy(model, d, &q, &v);
            }),
        ),
        (
            "integrate + difference",
            Box::new(|_, _, qn, dv| {
                integrate(model, &q, &v, 0.01, qn);
                difference(model, &q, qn, dv);
            }),
        ),
    ];
    for (name, call) in &calls {
        let count = allocations_during(|| call(&mut data, &mut jacobian, &mut q_next, &mut dv));
        assert_eq!(count, 0, "{name} allocated {count} times");
    }
}

#[test]
fn per_tick_algorithms_allocate_nothing() {
    let root = root();
    let branched =
        Model::from_urdf_file(root.join("tests/data/urdf/branched.urdf")).expect("branched.urdf");
    check(&branched);
    let nadia = root.join("robots/nadia/nadia.urdf");
    match Model::from_urdf_file(&nadia) {
        Ok(model) => check(&model),
        Err(e) => eprintln!("skipping nadia: {e}"),
    }
}
