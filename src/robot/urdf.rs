//! URDF → [`Model`]: parsing through urdf-rs, then the checks urdf-rs does not make.
//!
//! Every check names the offending link or joint. Order of the checks: element nesting depth,
//! XML (urdf-rs), duplicate names, unknown links, joint types, links with two parents, roots
//! and cycles, numbers (finite origins, axes, limits, masses and inertias), then the merged
//! bodies' mass and inertia.
//!
//! Ignored URDF content: visuals, collisions, materials, `<dynamics>` (damping, friction),
//! `<mimic>` (mimicking joints load as independent joints, as in Pinocchio by default),
//! `<calibration>`, `<safety_controller>`.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::model::{AlignedAxis, Body, Frame, FrameKind, Joint, JointKind, Model};
use super::spatial::{Inertia, Motion, Se3, rpy_rotation};

/// A URDF that could not become a [`Model`]; `source_name` is the file path (or `<string>`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}: {kind}")]
pub struct UrdfError {
    pub source_name: String,
    pub kind: UrdfErrorKind,
}

/// What was wrong with the URDF.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfErrorKind {
    #[error("cannot read the file: {message}")]
    Io { message: String },
    #[error("malformed URDF XML: {message}")]
    MalformedXml { message: String },
    #[error("XML elements nest deeper than {limit} levels at line {line} (a URDF needs about 6)")]
    XmlTooDeep { limit: usize, line: usize },
    #[error("the robot has no <link>")]
    NoLinks,
    #[error("link name `{link}` is used twice")]
    DuplicateLink { link: String },
    #[error("joint name `{joint}` is used twice")]
    DuplicateJoint { joint: String },
    #[error("joint `{joint}` names parent link `{link}`, which does not exist")]
    UnknownParentLink { joint: String, link: String },
    #[error("joint `{joint}` names child link `{link}`, which does not exist")]
    UnknownChildLink { joint: String, link: String },
    #[error(
        "joint `{joint}` has type `{joint_type}`; supported: revolute, continuous, prismatic, fixed \
         (the floating base is added by the loader)"
    )]
    UnsupportedJointType { joint: String, joint_type: String },
    #[error("link `{link}` is the child of two joints, `{first_joint}` and `{second_joint}`")]
    TwoParents {
        link: String,
        first_joint: String,
        second_joint: String,
    },
    #[error("the tree has several root links (links that are no joint's child): {roots:?}")]
    MultipleRoots { roots: Vec<String> },
    #[error("the joints form a cycle through link `{link}`")]
    Cycle { link: String },
    #[error("{element} has a non-finite or missing number")]
    NonFinite { element: String },
    #[error("joint `{joint}` has a zero axis")]
    ZeroAxis { joint: String },
    #[error("joint `{joint}` has lower limit {lower} above upper limit {upper}")]
    LowerLimitAboveUpper {
        joint: String,
        lower: f64,
        upper: f64,
    },
    #[error("joint `{joint}` has negative {limit} limit {value}")]
    NegativeLimit {
        joint: String,
        limit: &'static str,
        value: f64,
    },
    #[error(
        "link `{link}` has mass {mass} kg (a missing <inertial> counts as 0): a body moved by a \
         joint or the floating base needs a positive mass, and no link may have a negative one"
    )]
    NonPositiveMass { link: String, mass: f64 },
    #[error(
        "link `{link}` has rotational inertia with principal moments {principal_moments:?}: \
         expected positive definite"
    )]
    NonPositiveDefiniteInertia {
        link: String,
        principal_moments: [f64; 3],
    },
    #[error(
        "link `{link}` has principal moments {principal_moments:?} violating the triangle \
         inequality (the largest must not exceed the sum of the other two)"
    )]
    TriangleInequality {
        link: String,
        principal_moments: [f64; 3],
    },
}

/// Relative slack on the triangle inequality of principal moments, for inertias rounded when
/// written (a rod's moments satisfy it with equality).
const TRIANGLE_TOLERANCE: f64 = 1e-6;

/// Choices of the loader where URDFs in the wild differ from what a simulator needs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoadOptions {
    /// Accept bodies moved by a joint that have zero mass and zero inertia after merging
    /// (Pinocchio accepts them; M is then singular). Off by default: this project's robots
    /// drive a physics plant, which needs every moving body massive. On for loading
    /// third-party models such as `romeo.urdf`, whose finger links have no `<inertial>`.
    pub allow_massless_bodies: bool,
}

/// The URDF loaders of [`Model`] (here rather than in `model.rs`, so that the model's file
/// knows nothing of URDF).
impl Model {
    /// Builds and validates a model from URDF text with the default (strict) [`LoadOptions`].
    pub fn from_urdf_str(urdf: &str) -> Result<Model, UrdfError> {
        build_model(urdf, "<string>", &LoadOptions::default())
    }

    /// Reads, builds and validates a model from a URDF file with the default (strict)
    /// [`LoadOptions`]; errors name the file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model, UrdfError> {
        Self::from_urdf_file_with(path, &LoadOptions::default())
    }

    /// [`Model::from_urdf_str`] with explicit options.
    pub fn from_urdf_str_with(urdf: &str, options: &LoadOptions) -> Result<Model, UrdfError> {
        build_model(urdf, "<string>", options)
    }

    /// [`Model::from_urdf_file`] with explicit options.
    pub fn from_urdf_file_with(
        path: impl AsRef<Path>,
        options: &LoadOptions,
    ) -> Result<Model, UrdfError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| UrdfError {
            source_name: path.display().to_string(),
            kind: UrdfErrorKind::Io {
                message: e.to_string(),
            },
        })?;
        build_model(&text, &path.display().to_string(), options)
    }
}

fn build_model(text: &str, source_name: &str, options: &LoadOptions) -> Result<Model, UrdfError> {
    build(text, options).map_err(|kind| UrdfError {
        source_name: source_name.to_owned(),
        kind,
    })
}

fn build(text: &str, options: &LoadOptions) -> Result<Model, UrdfErrorKind> {
    check_nesting_depth(text)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfErrorKind::MalformedXml {
        message: e.to_string(),
    })?;
    if robot.links.is_empty() {
        return Err(UrdfErrorKind::NoLinks);
    }
    let tree = check_tree(&robot)?;
    for joint in &robot.joints {
        check_joint_numbers(joint)?;
    }
    let link_inertias = robot
        .links
        .iter()
        .map(check_link_inertial)
        .collect::<Result<Vec<_>, _>>()?;
    assemble(&robot, &tree, &link_inertias, options)
}

/// The kinematic tree of a URDF, links and joints by their index in the file.
struct Tree {
    root: usize,
    /// Per joint: (parent link, child link).
    ends: Vec<(usize, usize)>,
    /// Per link: the joint whose child it is (None for the root).
    parent_joint: Vec<Option<usize>>,
    /// Links in depth-first preorder from the root, siblings by joint name.
    order: Vec<usize>,
}

/// Names unique and known, joint types supported, one parent per link, one root, no cycle.
fn check_tree(robot: &urdf_rs::Robot) -> Result<Tree, UrdfErrorKind> {
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, link) in robot.links.iter().enumerate() {
        if link_index.insert(link.name.as_str(), i).is_some() {
            return Err(UrdfErrorKind::DuplicateLink {
                link: link.name.clone(),
            });
        }
    }
    let mut joint_names = HashSet::new();
    for joint in &robot.joints {
        if !joint_names.insert(joint.name.as_str()) {
            return Err(UrdfErrorKind::DuplicateJoint {
                joint: joint.name.clone(),
            });
        }
    }
    let mut ends = Vec::with_capacity(robot.joints.len());
    for joint in &robot.joints {
        let parent = *link_index.get(joint.parent.link.as_str()).ok_or_else(|| {
            UrdfErrorKind::UnknownParentLink {
                joint: joint.name.clone(),
                link: joint.parent.link.clone(),
            }
        })?;
        let child = *link_index.get(joint.child.link.as_str()).ok_or_else(|| {
            UrdfErrorKind::UnknownChildLink {
                joint: joint.name.clone(),
                link: joint.child.link.clone(),
            }
        })?;
        ends.push((parent, child));
    }

    for joint in &robot.joints {
        use urdf_rs::JointType as T;
        match joint.joint_type {
            T::Revolute | T::Continuous | T::Prismatic | T::Fixed => {}
            ref other => {
                return Err(UrdfErrorKind::UnsupportedJointType {
                    joint: joint.name.clone(),
                    joint_type: format!("{other:?}").to_lowercase(),
                });
            }
        }
    }

    // Tree structure: each link has at most one parent joint, exactly one link has none, and
    // every link is reached from it.
    let n_links = robot.links.len();
    let mut parent_joint: Vec<Option<usize>> = vec![None; n_links];
    for (j, &(_, child)) in ends.iter().enumerate() {
        if let Some(first) = parent_joint[child] {
            return Err(UrdfErrorKind::TwoParents {
                link: robot.links[child].name.clone(),
                first_joint: robot.joints[first].name.clone(),
                second_joint: robot.joints[j].name.clone(),
            });
        }
        parent_joint[child] = Some(j);
    }
    let roots: Vec<usize> = (0..n_links)
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    if roots.is_empty() {
        return Err(UrdfErrorKind::Cycle {
            link: robot.links[link_on_cycle(0, &parent_joint, &ends)]
                .name
                .clone(),
        });
    }
    if roots.len() > 1 {
        return Err(UrdfErrorKind::MultipleRoots {
            roots: roots.iter().map(|&l| robot.links[l].name.clone()).collect(),
        });
    }
    let root = roots[0];

    // Children of each link ordered by joint name (byte order), as urdfdom's std::map, so the
    // depth-first joint order equals Pinocchio's.
    let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); n_links];
    for (j, &(parent, _)) in ends.iter().enumerate() {
        child_joints[parent].push(j);
    }
    for list in &mut child_joints {
        list.sort_by(|&a, &b| robot.joints[a].name.cmp(&robot.joints[b].name));
    }

    // Preorder depth-first traversal with an explicit stack (no recursion on deep chains).
    let mut order: Vec<usize> = Vec::with_capacity(n_links);
    let mut stack = vec![root];
    while let Some(link) = stack.pop() {
        order.push(link);
        for &j in child_joints[link].iter().rev() {
            stack.push(ends[j].1);
        }
    }
    if order.len() < n_links {
        let mut reached = vec![false; n_links];
        for &l in &order {
            reached[l] = true;
        }
        let stray = (0..n_links).find(|&l| !reached[l]).unwrap_or(0);
        return Err(UrdfErrorKind::Cycle {
            link: robot.links[link_on_cycle(stray, &parent_joint, &ends)]
                .name
                .clone(),
        });
    }
    Ok(Tree {
        root,
        ends,
        parent_joint,
        order,
    })
}

/// Bodies, joints and frames in traversal order: fixed joints merge their child link into the
/// parent's body; every moving body must then have mass (unless `options` allow none) and a
/// positive-definite inertia.
fn assemble(
    robot: &urdf_rs::Robot,
    tree: &Tree,
    link_inertia: &[Inertia],
    options: &LoadOptions,
) -> Result<Model, UrdfErrorKind> {
    let Tree {
        root,
        ends,
        parent_joint,
        order,
    } = tree;
    let n_links = robot.links.len();
    let mut body_of_link = vec![0usize; n_links];
    let mut placement_in_body = vec![Se3::identity(); n_links];
    let mut bodies: Vec<Body> = Vec::new();
    let mut body_link: Vec<usize> = Vec::new();
    let mut joints: Vec<Joint> = Vec::new();
    let mut frames: Vec<Frame> = Vec::new();
    for &link in order {
        let name = &robot.links[link].name;
        match parent_joint[link] {
            None => {
                bodies.push(Body {
                    parent: 0,
                    inertia: Inertia::zero(),
                    motion_subspace: Motion::zero(),
                    subtree_end: 1,
                    aligned_axis: None,
                });
                body_link.push(link);
                body_of_link[link] = 0;
                frames.push(Frame {
                    name: name.clone(),
                    kind: FrameKind::Link,
                    body: 0,
                    placement: Se3::identity(),
                });
            }
            Some(j) => {
                let joint = &robot.joints[j];
                let parent_link = ends[j].0;
                let parent_body = body_of_link[parent_link];
                let origin = Se3::new(
                    rpy_rotation(joint.origin.rpy.0),
                    Vector3::from(joint.origin.xyz.0),
                );
                let placement = placement_in_body[parent_link].compose(&origin);
                use urdf_rs::JointType as T;
                let kind = match joint.joint_type {
                    T::Fixed => None,
                    T::Prismatic => Some(JointKind::Prismatic),
                    _ => Some(JointKind::Revolute),
                };
                match kind {
                    None => {
                        body_of_link[link] = parent_body;
                        placement_in_body[link] = placement;
                        for (frame_name, frame_kind) in [
                            (&joint.name, FrameKind::FixedJoint),
                            (name, FrameKind::Link),
                        ] {
                            frames.push(Frame {
                                name: frame_name.clone(),
                                kind: frame_kind,
                                body: parent_body,
                                placement,
                            });
                        }
                    }
                    Some(kind) => {
                        let body = bodies.len();
                        let axis = Vector3::from(joint.axis.xyz.0).normalize();
                        let motion_subspace = match kind {
                            JointKind::Revolute => Motion::new(Vector3::zeros(), axis),
                            JointKind::Prismatic => Motion::new(axis, Vector3::zeros()),
                        };
                        bodies.push(Body {
                            parent: parent_body,
                            inertia: Inertia::zero(),
                            motion_subspace,
                            subtree_end: body + 1,
                            aligned_axis: AlignedAxis::of(&axis),
                        });
                        body_link.push(link);
                        body_of_link[link] = body;
                        placement_in_body[link] = Se3::identity();
                        let continuous = joint.joint_type == T::Continuous;
                        joints.push(Joint {
                            name: joint.name.clone(),
                            kind,
                            axis,
                            parent_body,
                            placement,
                            lower_limit: if continuous {
                                f64::NEG_INFINITY
                            } else {
                                joint.limit.lower
                            },
                            upper_limit: if continuous {
                                f64::INFINITY
                            } else {
                                joint.limit.upper
                            },
                            velocity_limit: joint.limit.velocity,
                            effort_limit: joint.limit.effort,
                            armature: 0.0,
                            child_link: name.clone(),
                        });
                        for (frame_name, frame_kind) in
                            [(&joint.name, FrameKind::Joint), (name, FrameKind::Link)]
                        {
                            frames.push(Frame {
                                name: frame_name.clone(),
                                kind: frame_kind,
                                body,
                                placement: Se3::identity(),
                            });
                        }
                    }
                }
            }
        }
        let body = body_of_link[link];
        let placed = placement_in_body[link].act_inertia(&link_inertia[link]);
        bodies[body].inertia = bodies[body].inertia.add(&placed);
    }

    // Every moving body (the base included) must be physical after merging.
    for (body, b) in bodies.iter().enumerate() {
        let link = &robot.links[body_link[body]].name;
        if options.allow_massless_bodies && b.inertia.mass == 0.0 && body > 0 {
            continue;
        }
        if !is_positive(b.inertia.mass) {
            return Err(UrdfErrorKind::NonPositiveMass {
                link: link.clone(),
                mass: b.inertia.mass,
            });
        }
        let moments = principal_moments(&b.inertia.rotational);
        if !is_positive(moments[0]) {
            return Err(UrdfErrorKind::NonPositiveDefiniteInertia {
                link: link.clone(),
                principal_moments: moments,
            });
        }
    }

    for k in (1..bodies.len()).rev() {
        let (parent, end) = (bodies[k].parent, bodies[k].subtree_end);
        bodies[parent].subtree_end = bodies[parent].subtree_end.max(end);
    }
    let frame_at_body_origin = frames
        .iter()
        .map(|f| f.placement == Se3::identity())
        .collect();
    let total_mass = bodies.iter().map(|b| b.inertia.mass).sum();
    let joint_names = joints.iter().map(|j| j.name.clone()).collect();
    Ok(Model {
        name: robot.name.clone(),
        root_link: robot.links[*root].name.clone(),
        joints,
        joint_names,
        bodies,
        frames,
        frame_at_body_origin,
        total_mass,
    })
}

/// Deepest element nesting accepted. urdf-rs (its XML printer and serde) recurses per level,
/// so a document nested 100 000 deep would overflow the stack — an abort, not an error.
const MAX_XML_DEPTH: usize = 100;

/// Refuses documents whose elements nest deeper than [`MAX_XML_DEPTH`], scanning the text
/// once without recursion. Comments, CDATA, declarations and quoted attribute values are
/// skipped; an overestimate is harmless (such text is malformed anyway).
fn check_nesting_depth(text: &str) -> Result<(), UrdfErrorKind> {
    let bytes = text.as_bytes();
    let too_deep = |at: usize| UrdfErrorKind::XmlTooDeep {
        limit: MAX_XML_DEPTH,
        line: 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count(),
    };
    let find = |from: usize, pattern: &[u8]| -> usize {
        bytes[from.min(bytes.len())..]
            .windows(pattern.len())
            .position(|w| w == pattern)
            .map_or(bytes.len(), |p| from + p + pattern.len())
    };
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &bytes[i + 1..];
        if rest.starts_with(b"!--") {
            i = find(i + 4, b"-->");
        } else if rest.starts_with(b"![CDATA[") {
            i = find(i + 9, b"]]>");
        } else if rest.starts_with(b"?") {
            i = find(i + 2, b"?>");
        } else if rest.starts_with(b"!") {
            i = find(i + 2, b">");
        } else if rest.starts_with(b"/") {
            depth = depth.saturating_sub(1);
            i = find(i + 2, b">");
        } else {
            // A start tag: find its end outside quoted attribute values.
            let start = i;
            let mut quote = None;
            i += 1;
            while i < bytes.len() {
                match (quote, bytes[i]) {
                    (None, b'"' | b'\'') => quote = Some(bytes[i]),
                    (Some(q), b) if b == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                i += 1;
            }
            let self_closing = i > 0 && i < bytes.len() && bytes[i - 1] == b'/';
            if !self_closing {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(too_deep(start));
                }
            }
            i += 1;
        }
    }
    Ok(())
}

/// Follows parent joints from `start` until a link repeats; that link lies on a cycle.
fn link_on_cycle(start: usize, parent_joint: &[Option<usize>], ends: &[(usize, usize)]) -> usize {
    let mut visited = vec![false; parent_joint.len()];
    let mut link = start;
    while !visited[link] {
        visited[link] = true;
        match parent_joint[link] {
            Some(j) => link = ends[j].0,
            None => return start,
        }
    }
    link
}

/// `x > 0`, false for NaN.
fn is_positive(x: f64) -> bool {
    x > 0.0
}

fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

fn check_joint_numbers(joint: &urdf_rs::Joint) -> Result<(), UrdfErrorKind> {
    use urdf_rs::JointType as T;
    let name = &joint.name;
    if !all_finite(&joint.origin.xyz.0) || !all_finite(&joint.origin.rpy.0) {
        return Err(UrdfErrorKind::NonFinite {
            element: format!("joint `{name}` <origin>"),
        });
    }
    if joint.joint_type == T::Fixed {
        return Ok(());
    }
    let axis = joint.axis.xyz.0;
    if !all_finite(&axis) {
        return Err(UrdfErrorKind::NonFinite {
            element: format!("joint `{name}` <axis>"),
        });
    }
    let norm = Vector3::from(axis).norm();
    if !is_positive(norm - 1e-9) || !norm.is_finite() {
        return Err(UrdfErrorKind::ZeroAxis {
            joint: name.clone(),
        });
    }
    let limit = &joint.limit;
    for (value, what) in [(limit.velocity, "velocity"), (limit.effort, "effort")] {
        if value.is_nan() {
            return Err(UrdfErrorKind::NonFinite {
                element: format!("joint `{name}` <limit {what}>"),
            });
        }
        if value < 0.0 {
            return Err(UrdfErrorKind::NegativeLimit {
                joint: name.clone(),
                limit: what,
                value,
            });
        }
    }
    if joint.joint_type != T::Continuous {
        if limit.lower.is_nan() || limit.upper.is_nan() {
            return Err(UrdfErrorKind::NonFinite {
                element: format!("joint `{name}` <limit lower/upper>"),
            });
        }
        if limit.lower > limit.upper {
            return Err(UrdfErrorKind::LowerLimitAboveUpper {
                joint: name.clone(),
                lower: limit.lower,
                upper: limit.upper,
            });
        }
    }
    Ok(())
}

/// The link's own inertia in its frame, after checking its numbers.
fn check_link_inertial(link: &urdf_rs::Link) -> Result<Inertia, UrdfErrorKind> {
    let name = &link.name;
    let inertial = &link.inertial;
    let i = &inertial.inertia;
    if !all_finite(&inertial.origin.xyz.0)
        || !all_finite(&inertial.origin.rpy.0)
        || !all_finite(&[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz])
        || inertial.mass.value.is_nan()
        || inertial.mass.value.is_infinite()
    {
        return Err(UrdfErrorKind::NonFinite {
            element: format!("link `{name}` <inertial>"),
        });
    }
    let mass = inertial.mass.value;
    if mass < 0.0 {
        return Err(UrdfErrorKind::NonPositiveMass {
            link: name.clone(),
            mass,
        });
    }
    let local = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let moments = principal_moments(&local);
    let scale = moments[2].abs().max(f64::MIN_POSITIVE);
    if mass > 0.0 {
        if !is_positive(moments[0]) {
            return Err(UrdfErrorKind::NonPositiveDefiniteInertia {
                link: name.clone(),
                principal_moments: moments,
            });
        }
        if moments[2] > (moments[0] + moments[1]) * (1.0 + TRIANGLE_TOLERANCE) {
            return Err(UrdfErrorKind::TriangleInequality {
                link: name.clone(),
                principal_moments: moments,
            });
        }
    } else if moments[0] < -1e-12 * scale {
        // A massless frame link may carry a zero inertia, never a negative one.
        return Err(UrdfErrorKind::NonPositiveDefiniteInertia {
            link: name.clone(),
            principal_moments: moments,
        });
    }
    let rotation = rpy_rotation(inertial.origin.rpy.0);
    Ok(Inertia {
        mass,
        com: Vector3::from(inertial.origin.xyz.0),
        rotational: rotation * local * rotation.transpose(),
    })
}

/// Eigenvalues of a symmetric 3×3 matrix in increasing order.
fn principal_moments(m: &Matrix3<f64>) -> [f64; 3] {
    let mut e: [f64; 3] = SymmetricEigen::new(*m).eigenvalues.into();
    e.sort_by(|a, b| a.total_cmp(b));
    e
}
