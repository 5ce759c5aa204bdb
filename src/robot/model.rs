//! The immutable kinematic tree built from a URDF (Pinocchio's `Model`); the loaders
//! (`Model::from_urdf_str`, `Model::from_urdf_file` …) live with the parser in `urdf.rs`.
//!
//! Bodies are numbered in depth-first order from the floating base: body 0 is the base (the
//! URDF root link and everything fixed to it), body `k ≥ 1` is moved by actuated joint `k − 1`,
//! whose position is `q[7 + k − 1]` and rate `v[6 + k − 1]`. A parent always has a smaller index
//! than its children, which the recursive algorithms rely on.

use nalgebra::Vector3;

use super::spatial::{Inertia, Motion, Se3};

/// Gravity in the world frame, m/s² (Z up).
pub const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

/// Index of a frame in [`Model::frames`].
pub type FrameIndex = usize;

/// The motion one actuated joint allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// URDF `revolute` or `continuous`: rotation about the unit axis (continuous joints have
    /// infinite position limits and one coordinate, unlike Pinocchio's cos/sin pair).
    Revolute,
    /// URDF `prismatic`: translation along the unit axis.
    Prismatic,
}

/// One actuated joint with its constants.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Unit axis in the joint (= child body) frame.
    pub axis: Vector3<f64>,
    /// Body the joint hangs from (0 = base).
    pub parent_body: usize,
    /// Placement of the joint frame at q = 0 in the parent body frame.
    pub placement: Se3,
    pub lower_limit: f64,
    pub upper_limit: f64,
    pub velocity_limit: f64,
    pub effort_limit: f64,
    /// Rotor inertia reflected to the joint, added to M's diagonal (default 0).
    pub armature: f64,
    /// URDF name of the link this joint moves.
    pub child_link: String,
}

/// What a frame marks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameKind {
    /// A URDF link (merged links included).
    Link,
    /// A URDF fixed joint (same placement as its child link).
    FixedJoint,
    /// An actuated joint's frame (the child link's frame, so identity on the child body).
    Joint,
}

/// A named frame rigidly attached to a body (Pinocchio's `Frame`).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub name: String,
    pub kind: FrameKind,
    /// Body carrying the frame (0 = base).
    pub body: usize,
    /// Placement of the frame in the body frame.
    pub placement: Se3,
}

/// Per-body constants used by the recursive algorithms.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Body {
    /// Parent body (unused for the base).
    pub parent: usize,
    /// Spatial inertia in the body frame (merged fixed children included).
    pub inertia: Inertia,
    /// Motion subspace `S` in the body frame (unit twist of the joint); unused for the base.
    pub motion_subspace: Motion,
    /// One past the last body of this body's subtree: the subtree is `k..subtree_end`, its
    /// DoFs are contiguous (depth-first numbering).
    pub subtree_end: usize,
    /// The joint axis when it is a signed coordinate axis, for the cheaper joint transform.
    pub aligned_axis: Option<AlignedAxis>,
}

/// A joint axis equal to `sign · e_index`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AlignedAxis {
    pub index: usize,
    pub sign: f64,
}

impl AlignedAxis {
    pub fn of(axis: &Vector3<f64>) -> Option<AlignedAxis> {
        (0..3).find_map(|index| {
            let others_zero = (0..3).all(|i| i == index || axis[i] == 0.0);
            (others_zero && axis[index].abs() == 1.0).then_some(AlignedAxis {
                index,
                sign: axis[index],
            })
        })
    }
}

/// An articulated rigid-body tree with a free-flyer base. Immutable once built.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) root_link: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) joint_names: Vec<String>,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    /// Per frame: its placement in the body is the identity (joint and link frames of bodies).
    pub(crate) frame_at_body_origin: Vec<bool>,
    pub(crate) total_mass: f64,
}

impl Model {
    /// Returns the model with the given armature per actuated joint (in joint order).
    pub fn with_armature(mut self, armature: &[f64]) -> Result<Model, ArmatureError> {
        if armature.len() != self.joints.len() {
            return Err(ArmatureError::WrongLength {
                expected: self.joints.len(),
                found: armature.len(),
            });
        }
        for (joint, &value) in self.joints.iter_mut().zip(armature) {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ArmatureError::Invalid {
                    joint: joint.name.clone(),
                    value,
                });
            }
            joint.armature = value;
        }
        Ok(self)
    }

    /// The `<robot name>` of the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The URDF root link, carried by the free flyer.
    pub fn root_link(&self) -> &str {
        &self.root_link
    }

    /// Configuration size, `7 + n`.
    pub fn nq(&self) -> usize {
        7 + self.joints.len()
    }

    /// Velocity size, `6 + n`.
    pub fn nv(&self) -> usize {
        6 + self.joints.len()
    }

    /// Number of actuated joints `n` (the free flyer excluded).
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// Number of bodies, `n + 1` (the base included).
    pub fn n_bodies(&self) -> usize {
        self.bodies.len()
    }

    /// Actuated joints in q/v order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Names of the actuated joints in q/v order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Index of an actuated joint by name; its position is `q[7 + i]`, its rate `v[6 + i]`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_names.iter().position(|n| n == name)
    }

    /// Every frame: for each body in order, its joint frame (if actuated) and link frame, then
    /// the fixed joints and links merged into it.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// The first frame with this name (link names are unique, joint names are unique; a link
    /// and a joint sharing a name resolve to whichever comes first in [`Model::frames`]).
    pub fn frame_index(&self, name: &str) -> Option<FrameIndex> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// The frame with this name and kind.
    pub fn frame_index_of_kind(&self, name: &str, kind: FrameKind) -> Option<FrameIndex> {
        self.frames
            .iter()
            .position(|f| f.name == name && f.kind == kind)
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Spatial inertia of body `k` in its frame (merged fixed links included).
    pub fn body_inertia(&self, body: usize) -> &Inertia {
        &self.bodies[body].inertia
    }

    /// Parent body of body `k ≥ 1` (`None` for the base).
    pub fn body_parent(&self, body: usize) -> Option<usize> {
        (body > 0).then(|| self.bodies[body].parent)
    }

    /// Gravity in the world frame.
    pub fn gravity(&self) -> Vector3<f64> {
        GRAVITY
    }

    /// Base at the origin with identity orientation, every joint at 0 (Pinocchio's `neutral`).
    pub fn neutral_configuration(&self) -> nalgebra::DVector<f64> {
        let mut q = nalgebra::DVector::zeros(self.nq());
        q[6] = 1.0;
        q
    }

    /// Velocity index of body `k`'s single degree of freedom (`k ≥ 1`).
    #[inline]
    pub(crate) fn dof(body: usize) -> usize {
        5 + body
    }
}

/// Why [`Model::with_armature`] refused its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmatureError {
    #[error("armature has {found} entries, expected one per actuated joint ({expected})")]
    WrongLength { expected: usize, found: usize },
    #[error("armature of joint `{joint}` is {value}, expected a finite value ≥ 0")]
    Invalid { joint: String, value: f64 },
}
