//! What robots/nadia/README.md states about nadia.urdf, checked on the file itself: the joint
//! list and axes of DESIGN §6.1, inertias equal to those of each link's collision primitive,
//! masses, and the nominal standing pose (soles at z = 0, head top at 1.70 m).

use teleassist::robot::{
    Data, FrameKind, Model, frames_forward_kinematics, nadia_urdf_path, nominal_configuration,
};
use urdf_rs::{Geometry, JointType};

const HEIGHT: f64 = 1.70;

fn design_joint_names() -> Vec<String> {
    let mut names = Vec::new();
    for side in ["LEFT", "RIGHT"] {
        for j in ["HIP_Z", "HIP_X", "HIP_Y", "KNEE_Y", "ANKLE_Y", "ANKLE_X"] {
            names.push(format!("{side}_{j}"));
        }
        for j in [
            "SHOULDER_Y",
            "SHOULDER_X",
            "SHOULDER_Z",
            "ELBOW_Y",
            "WRIST_Z",
            "WRIST_X",
            "WRIST_Y",
        ] {
            names.push(format!("{side}_{j}"));
        }
    }
    names.extend(["SPINE_Z", "SPINE_X", "SPINE_Y", "NECK_Z", "NECK_Y"].map(String::from));
    names.sort();
    names
}

#[test]
fn actuated_joints_are_the_31_of_design_with_axes_named_by_suffix() {
    let robot = urdf_rs::read_file(nadia_urdf_path()).expect("nadia.urdf parses");
    let mut revolute: Vec<String> = Vec::new();
    for joint in &robot.joints {
        match joint.joint_type {
            JointType::Revolute => {
                let expected = match joint.name.rsplit('_').next() {
                    Some("X") => [1.0, 0.0, 0.0],
                    Some("Y") => [0.0, 1.0, 0.0],
                    Some("Z") => [0.0, 0.0, 1.0],
                    other => panic!("joint {} has suffix {other:?}", joint.name),
                };
                assert_eq!(joint.axis.xyz.0, expected, "axis of {}", joint.name);
                assert_eq!(
                    joint.origin.rpy.0, [0.0; 3],
                    "{} frame is rotated",
                    joint.name
                );
                let limit = &joint.limit;
                assert!(
                    limit.lower < 0.0 && 0.0 < limit.upper,
                    "{}: the standing pose (0) must lie inside [{}, {}]",
                    joint.name,
                    limit.lower,
                    limit.upper
                );
                assert!(limit.velocity > 0.0 && limit.effort > 0.0, "{}", joint.name);
                revolute.push(joint.name.clone());
            }
            JointType::Fixed => {}
            ref other => panic!("joint {} has type {other:?}", joint.name),
        }
    }
    revolute.sort();
    assert_eq!(revolute, design_joint_names());
}

/// Principal moments of a uniform primitive, in its own frame (cylinder along local z).
fn primitive_inertia(geometry: &Geometry, mass: f64) -> [f64; 3] {
    match geometry {
        Geometry::Box { size } => {
            let [a, b, c] = size.0;
            [
                mass * (b * b + c * c) / 12.0,
                mass * (a * a + c * c) / 12.0,
                mass * (a * a + b * b) / 12.0,
            ]
        }
        Geometry::Cylinder { radius, length } => {
            let side = mass * (3.0 * radius * radius + length * length) / 12.0;
            [side, side, mass * radius * radius / 2.0]
        }
        Geometry::Sphere { radius } => [2.0 * mass * radius * radius / 5.0; 3],
        other => panic!("not a primitive: {other:?}"),
    }
}

#[test]
fn every_inertia_is_that_of_the_link_collision_primitive() {
    let robot = urdf_rs::read_file(nadia_urdf_path()).expect("nadia.urdf parses");
    let mut massive = 0;
    for link in &robot.links {
        let inertial = &link.inertial;
        if inertial.mass.value == 0.0 {
            assert!(
                link.collision.is_empty(),
                "{} has a shape but no mass",
                link.name
            );
            continue;
        }
        massive += 1;
        assert_eq!(
            link.collision.len(),
            1,
            "{}: one primitive per link",
            link.name
        );
        assert_eq!(link.visual.len(), 1, "{}: visual = collision", link.name);
        let shape = &link.collision[0];
        assert_eq!(
            format!("{:?}", link.visual[0].geometry),
            format!("{:?}", shape.geometry),
            "{}",
            link.name
        );
        // the inertial frame is the primitive's frame: centroid and principal axes
        assert_eq!(
            inertial.origin.xyz.0, shape.origin.xyz.0,
            "{} centroid",
            link.name
        );
        assert_eq!(
            inertial.origin.rpy.0, shape.origin.rpy.0,
            "{} axes",
            link.name
        );
        let expected = primitive_inertia(&shape.geometry, inertial.mass.value);
        let i = &inertial.inertia;
        for (got, want) in [i.ixx, i.iyy, i.izz].iter().zip(expected) {
            assert!(
                (got - want).abs() <= 1e-15 * want.abs().max(1.0),
                "{}: inertia {got} vs primitive {want}",
                link.name
            );
        }
        assert_eq!(
            [i.ixy, i.ixz, i.iyz],
            [0.0; 3],
            "{}: principal axes",
            link.name
        );
    }
    assert_eq!(massive, 32, "pelvis + 31 moving links carry mass");
}

#[test]
fn masses_are_physical_and_total_within_the_class() {
    let robot = urdf_rs::read_file(nadia_urdf_path()).expect("nadia.urdf parses");
    let moving: Vec<&str> = robot
        .joints
        .iter()
        .filter(|j| matches!(j.joint_type, JointType::Revolute))
        .map(|j| j.child.link.as_str())
        .collect();
    for link in &robot.links {
        if moving.contains(&link.name.as_str()) {
            // the rapier plant needs every moving link massive (DESIGN §6.3)
            assert!(link.inertial.mass.value >= 0.5, "{} too light", link.name);
        }
    }
    let model = Model::from_urdf_file(nadia_urdf_path()).expect("strict loader accepts nadia.urdf");
    assert!(
        (90.0..=110.0).contains(&model.total_mass()),
        "{}",
        model.total_mass()
    );
}

#[test]
fn standing_pose_puts_the_soles_on_the_ground_and_the_head_at_full_height() {
    let model = Model::from_urdf_file(nadia_urdf_path()).expect("nadia.urdf loads");
    let q = nominal_configuration(&model);
    let mut data = Data::new(&model);
    frames_forward_kinematics(&model, &mut data, &q);
    let z = |name: &str| {
        let f = model
            .frame_index_of_kind(name, FrameKind::Link)
            .unwrap_or_else(|| panic!("no frame {name}"));
        (data.o_m_f[f].translation.z, data.o_m_f[f].rotation)
    };
    for side in ["LEFT", "RIGHT"] {
        let (sole, rotation) = z(&format!("{side}_SOLE"));
        assert!(sole.abs() < 1e-12, "{side}_SOLE at z = {sole}");
        assert!((rotation - nalgebra::Matrix3::identity()).abs().max() < 1e-15);
        for corner in ["FRONT_LEFT", "FRONT_RIGHT", "BACK_LEFT", "BACK_RIGHT"] {
            let (c, _) = z(&format!("{side}_SOLE_{corner}"));
            assert!(c.abs() < 1e-12, "{side}_SOLE_{corner} at z = {c}");
        }
    }
    // head top: the HEAD sphere's centre plus its radius
    let robot = urdf_rs::read_file(nadia_urdf_path()).expect("nadia.urdf parses");
    let head = robot
        .links
        .iter()
        .find(|l| l.name == "HEAD")
        .expect("HEAD link");
    let Geometry::Sphere { radius } = head.collision[0].geometry else {
        panic!("HEAD is not a sphere");
    };
    let (head_z, _) = z("HEAD");
    let top = head_z + head.collision[0].origin.xyz.0[2] + radius;
    assert!((top - HEIGHT).abs() < 1e-12, "head top at {top}");
}
