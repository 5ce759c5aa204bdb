//! Every malformed URDF gets its own error variant naming the link or joint, never a panic.

use teleassist::robot::{LoadOptions, Model, UrdfErrorKind};

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

fn link(name: &str) -> String {
    format!(r#"<link name="{name}">{INERTIAL}</link>"#)
}

fn revolute(name: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!("<robot name=\"bad\">{}</robot>", parts.concat())
}

fn error_of(urdf: &str) -> UrdfErrorKind {
    match Model::from_urdf_str(urdf) {
        Ok(_) => panic!("URDF was accepted:\n{urdf}"),
        Err(e) => {
            assert_eq!(e.source_name, "<string>");
            e.kind
        }
    }
}

#[test]
fn valid_base_case_loads() {
    let urdf = robot(&[link("base"), link("arm"), revolute("j", "base", "arm")]);
    assert!(Model::from_urdf_str(&urdf).is_ok());
}

#[test]
fn malformed_xml_is_refused() {
    let kind = error_of(r#"<robot name="x"><link name="a"></robot>"#);
    assert!(
        matches!(kind, UrdfErrorKind::MalformedXml { .. }),
        "{kind:?}"
    );
    let kind = error_of("not xml at all");
    assert!(
        matches!(kind, UrdfErrorKind::MalformedXml { .. }),
        "{kind:?}"
    );
}

#[test]
fn robot_without_links_is_refused() {
    assert_eq!(
        error_of(r#"<robot name="empty"></robot>"#),
        UrdfErrorKind::NoLinks
    );
}

#[test]
fn unknown_parent_link_names_joint_and_link() {
    let urdf = robot(&[link("base"), link("arm"), revolute("j", "ghost", "arm")]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::UnknownParentLink {
            joint: "j".into(),
            link: "ghost".into()
        }
    );
}

#[test]
fn unknown_child_link_names_joint_and_link() {
    let urdf = robot(&[link("base"), revolute("j", "base", "ghost")]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::UnknownChildLink {
            joint: "j".into(),
            link: "ghost".into()
        }
    );
}

#[test]
fn two_roots_are_named() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        link("stray"),
        revolute("j", "base", "arm"),
    ]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::MultipleRoots {
            roots: vec!["base".into(), "stray".into()]
        }
    );
}

#[test]
fn cycle_without_root_is_refused() {
    let urdf = robot(&[
        link("a"),
        link("b"),
        revolute("ab", "a", "b"),
        revolute("ba", "b", "a"),
    ]);
    assert!(matches!(error_of(&urdf), UrdfErrorKind::Cycle { link } if link == "a" || link == "b"));
}

#[test]
fn cycle_beside_a_root_names_a_link_on_it() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        link("x"),
        link("y"),
        revolute("j", "base", "arm"),
        revolute("xy", "x", "y"),
        revolute("yx", "y", "x"),
    ]);
    assert!(matches!(error_of(&urdf), UrdfErrorKind::Cycle { link } if link == "x" || link == "y"));
}

#[test]
fn self_loop_is_a_cycle() {
    let urdf = robot(&[link("base"), link("x"), revolute("loop", "x", "x")]);
    assert_eq!(error_of(&urdf), UrdfErrorKind::Cycle { link: "x".into() });
}

#[test]
fn link_with_two_parents_names_both_joints() {
    let urdf = robot(&[
        link("base"),
        link("a"),
        link("b"),
        revolute("ja", "base", "a"),
        revolute("jb", "base", "b"),
        revolute("jab", "a", "b"),
    ]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::TwoParents {
            link: "b".into(),
            first_joint: "jb".into(),
            second_joint: "jab".into()
        }
    );
}

#[test]
fn floating_and_planar_joints_are_unsupported() {
    for joint_type in ["floating", "planar"] {
        let urdf = robot(&[
            link("world"),
            link("base"),
            format!(
                r#"<joint name="free" type="{joint_type}"><parent link="world"/><child link="base"/></joint>"#
            ),
        ]);
        assert_eq!(
            error_of(&urdf),
            UrdfErrorKind::UnsupportedJointType {
                joint: "free".into(),
                joint_type: joint_type.into()
            }
        );
    }
}

#[test]
fn unknown_joint_type_is_malformed() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        r#"<joint name="j" type="hinge"><parent link="base"/><child link="arm"/></joint>"#.into(),
    ]);
    assert!(matches!(
        error_of(&urdf),
        UrdfErrorKind::MalformedXml { .. }
    ));
}

#[test]
fn moving_link_without_inertial_has_no_mass() {
    let urdf = robot(&[
        link("base"),
        r#"<link name="arm"/>"#.into(),
        revolute("j", "base", "arm"),
    ]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::NonPositiveMass {
            link: "arm".into(),
            mass: 0.0
        }
    );
    // Pinocchio's semantics on request: a massless moving body is accepted.
    let options = LoadOptions {
        allow_massless_bodies: true,
    };
    assert!(Model::from_urdf_str_with(&urdf, &options).is_ok());
}

#[test]
fn massless_root_is_refused_even_with_options() {
    let urdf = robot(&[
        r#"<link name="base"/>"#.into(),
        link("arm"),
        revolute("j", "base", "arm"),
    ]);
    let options = LoadOptions {
        allow_massless_bodies: true,
    };
    for result in [
        Model::from_urdf_str(&urdf),
        Model::from_urdf_str_with(&urdf, &options),
    ] {
        assert_eq!(
            result.map(|_| ()).map_err(|e| e.kind),
            Err(UrdfErrorKind::NonPositiveMass {
                link: "base".into(),
                mass: 0.0
            })
        );
    }
}

#[test]
fn massless_fixed_frame_link_is_accepted() {
    let urdf = robot(&[
        link("base"),
        r#"<link name="sole"/>"#.into(),
        r#"<joint name="sole_joint" type="fixed"><parent link="base"/><child link="sole"/><origin xyz="0 0 -0.1"/></joint>"#.into(),
    ]);
    let model = Model::from_urdf_str(&urdf).expect("frame link loads");
    assert!(model.frame_index("sole").is_some());
}

#[test]
fn zero_and_negative_mass_are_refused() {
    for mass in ["0", "-2"] {
        let urdf = robot(&[
            link("base"),
            format!(
                r#"<link name="arm"><inertial><mass value="{mass}"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#
            ),
            revolute("j", "base", "arm"),
        ]);
        let kind = error_of(&urdf);
        assert!(
            matches!(&kind, UrdfErrorKind::NonPositiveMass { link, .. } if link == "arm"),
            "{kind:?}"
        );
    }
    // Negative mass stays an error under the lenient options.
    let urdf = robot(&[
        link("base"),
        r#"<link name="arm"><inertial><mass value="-2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#.into(),
        revolute("j", "base", "arm"),
    ]);
    let options = LoadOptions {
        allow_massless_bodies: true,
    };
    assert!(Model::from_urdf_str_with(&urdf, &options).is_err());
}

fn link_with_inertia(name: &str, ixx: f64, iyy: f64, izz: f64, ixy: f64) -> String {
    format!(
        r#"<link name="{name}"><inertial><mass value="1"/><inertia ixx="{ixx}" ixy="{ixy}" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial></link>"#
    )
}

#[test]
fn non_positive_definite_inertia_is_refused() {
    for (ixx, iyy, izz, ixy) in [
        (-0.01, 0.01, 0.01, 0.0),
        (0.0, 0.01, 0.01, 0.0),
        (0.01, 0.01, 0.01, 0.02),
    ] {
        let urdf = robot(&[
            link("base"),
            link_with_inertia("arm", ixx, iyy, izz, ixy),
            revolute("j", "base", "arm"),
        ]);
        let kind = error_of(&urdf);
        assert!(
            matches!(&kind, UrdfErrorKind::NonPositiveDefiniteInertia { link, .. } if link == "arm"),
            "{kind:?}"
        );
    }
}

#[test]
fn inertia_violating_triangle_inequality_is_refused() {
    let urdf = robot(&[
        link("base"),
        link_with_inertia("arm", 0.01, 0.01, 0.03, 0.0),
        revolute("j", "base", "arm"),
    ]);
    let kind = error_of(&urdf);
    assert!(
        matches!(&kind, UrdfErrorKind::TriangleInequality { link, .. } if link == "arm"),
        "{kind:?}"
    );
}

#[test]
fn lower_limit_above_upper_names_joint() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        r#"<joint name="knee" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#.into(),
    ]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::LowerLimitAboveUpper {
            joint: "knee".into(),
            lower: 1.0,
            upper: -1.0
        }
    );
}

#[test]
fn negative_velocity_limit_names_joint() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        r#"<joint name="knee" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="-3"/></joint>"#.into(),
    ]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::NegativeLimit {
            joint: "knee".into(),
            limit: "velocity",
            value: -3.0
        }
    );
}

#[test]
fn duplicate_link_name_is_refused() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        link("arm"),
        revolute("j", "base", "arm"),
    ]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::DuplicateLink { link: "arm".into() }
    );
}

#[test]
fn duplicate_joint_name_is_refused() {
    let urdf = robot(&[
        link("base"),
        link("a"),
        link("b"),
        revolute("j", "base", "a"),
        revolute("j", "a", "b"),
    ]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::DuplicateJoint { joint: "j".into() }
    );
}

#[test]
fn zero_axis_names_joint() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        r#"<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#.into(),
    ]);
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::ZeroAxis { joint: "j".into() }
    );
}

#[test]
fn non_finite_numbers_name_their_element() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        r#"<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 NaN 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#.into(),
    ]);
    let kind = error_of(&urdf);
    assert!(
        matches!(&kind, UrdfErrorKind::NonFinite { element } if element.contains("`j`")),
        "{kind:?}"
    );
    let urdf = robot(&[
        link("base"),
        r#"<link name="arm"><inertial><origin xyz="inf 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#.into(),
        revolute("j", "base", "arm"),
    ]);
    let kind = error_of(&urdf);
    assert!(
        matches!(&kind, UrdfErrorKind::NonFinite { element } if element.contains("`arm`")),
        "{kind:?}"
    );
}

#[test]
fn file_errors_name_the_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let missing = dir.path().join("missing.urdf");
    let err = Model::from_urdf_file(&missing).expect_err("missing file");
    assert!(matches!(err.kind, UrdfErrorKind::Io { .. }));
    assert!(err.to_string().contains("missing.urdf"), "{err}");

    let bad = dir.path().join("bad.urdf");
    std::fs::write(
        &bad,
        robot(&[link("base"), link("arm"), revolute("j", "ghost", "arm")]),
    )
    .expect("write");
    let err = Model::from_urdf_file(&bad).expect_err("bad file");
    let message = err.to_string();
    assert!(
        message.contains("bad.urdf") && message.contains("`j`") && message.contains("`ghost`"),
        "{message}"
    );
}

#[test]
fn deeply_nested_xml_is_refused_without_overflowing_the_stack() {
    let depth = 100_000;
    let urdf = format!(
        "<robot name=\"r\">\n<link name=\"a\">{}{}</link></robot>",
        "<x>".repeat(depth),
        "</x>".repeat(depth)
    );
    assert_eq!(
        error_of(&urdf),
        UrdfErrorKind::XmlTooDeep {
            limit: 100,
            line: 2
        }
    );
}

#[test]
fn comments_and_quoted_brackets_do_not_count_as_nesting() {
    let comment = format!("<!-- {} -->", "<x>".repeat(500));
    let urdf = robot(&[
        comment,
        link("base"),
        link("arm"),
        revolute("j", "base", "arm"),
        r#"<material name="a>b"/>"#.into(),
    ]);
    assert!(Model::from_urdf_str(&urdf).is_ok());
}
