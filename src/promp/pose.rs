//! Pose ProMPs (DESIGN §5.1): a ProMP over a value layout — plain vectors, a pose (position +
//! orientation) or an orientation — learned in a vector space.
//!
//! Orientations are mapped to rotation vectors around a reference orientation `q_ref`, the
//! Karcher mean of every demonstrated orientation: `r = log(q_ref⁻¹ q)`, back by
//! `q = q_ref exp(r)`. Unlike IHMC's raw 4-D quaternion ProMP, every point of the learned
//! space is a valid rotation and distances are geodesic to first order around `q_ref`.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};

use super::condition::ViaPoint;
use super::error::PrompError;
use super::model::{LearnOptions, ProMP};
use crate::pose::{
    Pose, make_sign_continuous, mean_orientation, pose_from_parts, quaternion_from_xyzw, so3_exp,
    so3_log,
};

/// The values of one sample, as written in files and given on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum ValueLayout {
    /// `dims` independent coordinates, learned as they are.
    Plain {
        /// Number of coordinates.
        dims: usize,
    },
    /// `x, y, z, qx, qy, qz, qw`, learned as position + rotation vector (6-D).
    Pose,
    /// `qx, qy, qz, qw`, learned as a rotation vector (3-D).
    Orientation,
}

impl ValueLayout {
    /// Number of values per sample in this layout.
    pub fn value_width(&self) -> usize {
        match self {
            Self::Plain { dims } => *dims,
            Self::Pose => 7,
            Self::Orientation => 4,
        }
    }

    /// Dimension of the learned space.
    pub fn learned_dims(&self) -> usize {
        match self {
            Self::Plain { dims } => *dims,
            Self::Pose => 6,
            Self::Orientation => 3,
        }
    }

    /// Column names of the values.
    pub fn value_names(&self) -> Vec<String> {
        match self {
            Self::Plain { dims } => (0..*dims).map(|d| format!("v{d}")).collect(),
            Self::Pose => ["px", "py", "pz", "qx", "qy", "qz", "qw"]
                .map(String::from)
                .to_vec(),
            Self::Orientation => ["qx", "qy", "qz", "qw"].map(String::from).to_vec(),
        }
    }

    /// Names of the learned coordinates.
    pub fn learned_names(&self) -> Vec<String> {
        match self {
            Self::Plain { dims } => (0..*dims).map(|d| format!("v{d}")).collect(),
            Self::Pose => ["px", "py", "pz", "rx", "ry", "rz"]
                .map(String::from)
                .to_vec(),
            Self::Orientation => ["rx", "ry", "rz"].map(String::from).to_vec(),
        }
    }

    /// Offset of the quaternion within the values, if any.
    pub fn quaternion_offset(&self) -> Option<usize> {
        match self {
            Self::Plain { .. } => None,
            Self::Pose => Some(3),
            Self::Orientation => Some(0),
        }
    }
}

/// A ProMP over a [`ValueLayout`], with the reference orientation of its log map.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseProMP {
    layout: ValueLayout,
    reference: UnitQuaternion<f64>,
    promp: ProMP,
}

/// A learned [`PoseProMP`] with the per-demonstration weights (in the learned space).
#[derive(Debug, Clone, PartialEq)]
pub struct LearnedPose {
    /// The learned model.
    pub model: PoseProMP,
    /// `w_i` of each demonstration in the learned space.
    pub demonstration_weights: Vec<DVector<f64>>,
}

impl PoseProMP {
    /// Learns from demonstrations given in `layout` (`T_i × value_width` matrices). Input
    /// quaternions are made sign-continuous per demonstration; the reference is the Karcher
    /// mean of all of them.
    pub fn learn(
        layout: ValueLayout,
        demonstrations: &[DMatrix<f64>],
        options: &LearnOptions,
    ) -> Result<LearnedPose, PrompError> {
        if demonstrations.is_empty() {
            return Err(PrompError::NoDemonstrations);
        }
        let width = layout.value_width();
        let mut orientations = Vec::with_capacity(demonstrations.len());
        for (index, demo) in demonstrations.iter().enumerate() {
            if demo.ncols() != width {
                return Err(PrompError::DimensionMismatch {
                    index,
                    expected: width,
                    got: demo.ncols(),
                });
            }
            let mut qs = quaternions_of(layout, demo)?;
            make_sign_continuous(&mut qs);
            orientations.push(qs);
        }
        let all: Vec<UnitQuaternion<f64>> = orientations.iter().flatten().copied().collect();
        let reference = mean_orientation(&all).unwrap_or_else(UnitQuaternion::identity);
        let learned: Vec<DMatrix<f64>> = demonstrations
            .iter()
            .map(|demo| learned_rows(layout, &reference, demo))
            .collect::<Result<_, _>>()?;
        let result = ProMP::learn(&learned, options)?;
        Ok(LearnedPose {
            model: Self {
                layout,
                reference,
                promp: result.promp,
            },
            demonstration_weights: result.demonstration_weights,
        })
    }

    /// A pose ProMP from its parts; the ProMP's dimension must be the layout's learned one.
    pub fn from_parts(
        layout: ValueLayout,
        reference: UnitQuaternion<f64>,
        promp: ProMP,
    ) -> Result<Self, PrompError> {
        if promp.dims() != layout.learned_dims() {
            return Err(PrompError::InvalidModel {
                field: "dims".into(),
                reason: format!(
                    "{} dimensions, but the layout is learned in {}",
                    promp.dims(),
                    layout.learned_dims()
                ),
            });
        }
        Ok(Self {
            layout,
            reference,
            promp,
        })
    }

    /// The value layout.
    pub fn layout(&self) -> ValueLayout {
        self.layout
    }

    /// Reference orientation `q_ref` of the log map (identity for plain layouts).
    pub fn reference(&self) -> &UnitQuaternion<f64> {
        &self.reference
    }

    /// The ProMP in the learned space.
    pub fn promp(&self) -> &ProMP {
        &self.promp
    }

    /// One sample in the layout to the learned space; the quaternion is validated.
    pub fn to_learned(&self, values: &[f64]) -> Result<DVector<f64>, PrompError> {
        let width = self.layout.value_width();
        if values.len() != width {
            return Err(PrompError::ViaPointLength {
                index: 0,
                expected: width,
                got: values.len(),
            });
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(PrompError::NonFinite {
                what: "value".into(),
            });
        }
        let row = DMatrix::from_row_slice(1, width, values);
        Ok(self.to_learned_rows(&row)?.row(0).transpose())
    }

    /// Rows in the layout (`T × value_width`) to rows in the learned space.
    pub fn to_learned_rows(&self, values: &DMatrix<f64>) -> Result<DMatrix<f64>, PrompError> {
        learned_rows(self.layout, &self.reference, values)
    }

    /// A learned-space vector back to the layout (`q = q_ref exp(r)`, written `[x, y, z, w]`
    /// with `w ≥ 0`).
    pub fn from_learned(&self, learned: &[f64]) -> Vec<f64> {
        let Some(offset) = self.layout.quaternion_offset() else {
            return learned.to_vec();
        };
        let r = Vector3::new(learned[offset], learned[offset + 1], learned[offset + 2]);
        let mut q = self.reference * so3_exp(&r);
        if q.w < 0.0 {
            q = UnitQuaternion::new_unchecked(-q.into_inner());
        }
        let mut out = learned[..offset].to_vec();
        out.extend_from_slice(&[q.i, q.j, q.k, q.w]);
        out
    }

    /// Mean trajectory in the layout, `T × value_width`.
    pub fn mean_values(&self, phases: &[f64]) -> DMatrix<f64> {
        let learned = self.promp.mean_trajectory(phases);
        let width = self.layout.value_width();
        let mut out = DMatrix::zeros(phases.len(), width);
        for t in 0..phases.len() {
            let row: Vec<f64> = learned.row(t).iter().copied().collect();
            for (c, v) in self.from_learned(&row).into_iter().enumerate() {
                out[(t, c)] = v;
            }
        }
        out
    }

    /// Mean pose at phase `z` for per-tick playback, without allocating: `scratch` holds `m`
    /// basis values. `None` unless the layout is [`ValueLayout::Pose`].
    pub fn mean_pose_at(&self, z: f64, scratch: &mut [f64]) -> Option<Pose> {
        if self.layout != ValueLayout::Pose {
            return None;
        }
        let mut learned = [0.0; 6];
        self.promp.mean_at_into(z, scratch, &mut learned);
        let rotation = self.reference * so3_exp(&Vector3::new(learned[3], learned[4], learned[5]));
        Some(pose_from_parts(
            Vector3::new(learned[0], learned[1], learned[2]),
            rotation,
        ))
    }

    /// Standard deviation per learned coordinate, `T × learned_dims`.
    pub fn std_learned(&self, phases: &[f64]) -> DMatrix<f64> {
        self.promp.std_trajectory(phases)
    }

    /// A via-point from values in the layout, with isotropic learned-space noise `variance`.
    pub fn via_point(
        &self,
        phase: f64,
        values: &[f64],
        variance: f64,
    ) -> Result<ViaPoint, PrompError> {
        Ok(ViaPoint::new(phase, self.to_learned(values)?, variance))
    }

    /// Same model with `κ I` added to the weight covariance (see
    /// [`ProMP::with_added_weight_variance`]).
    pub fn with_added_weight_variance(&self, kappa: f64) -> Result<Self, PrompError> {
        Ok(Self {
            promp: self.promp.with_added_weight_variance(kappa)?,
            ..self.clone()
        })
    }

    /// Posterior given via-points in the learned space (see [`ProMP::condition_on_via_points`]).
    pub fn condition_on_via_points(&self, via_points: &[ViaPoint]) -> Result<Self, PrompError> {
        // Field by field: `..self.clone()` would copy the prior's Σ_w only to drop it.
        Ok(Self {
            promp: self.promp.condition_on_via_points(via_points)?,
            layout: self.layout,
            reference: self.reference,
        })
    }
}

/// The orientations of rows in `layout` (identity for plain layouts, which have none).
fn quaternions_of(
    layout: ValueLayout,
    values: &DMatrix<f64>,
) -> Result<Vec<UnitQuaternion<f64>>, PrompError> {
    let Some(offset) = layout.quaternion_offset() else {
        return Ok(Vec::new());
    };
    (0..values.nrows())
        .map(|t| {
            let xyzw = [0, 1, 2, 3].map(|c| values[(t, offset + c)]);
            quaternion_from_xyzw(xyzw)
                .map_err(|source| PrompError::InvalidQuaternion { row: t, source })
        })
        .collect()
}

/// Rows in `layout` to the learned space around `reference`.
fn learned_rows(
    layout: ValueLayout,
    reference: &UnitQuaternion<f64>,
    values: &DMatrix<f64>,
) -> Result<DMatrix<f64>, PrompError> {
    let width = layout.value_width();
    if values.ncols() != width {
        return Err(PrompError::DimensionMismatch {
            index: 0,
            expected: width,
            got: values.ncols(),
        });
    }
    let Some(offset) = layout.quaternion_offset() else {
        return Ok(values.clone());
    };
    let qs = quaternions_of(layout, values)?;
    let inverse_reference = reference.inverse();
    let mut out = DMatrix::zeros(values.nrows(), layout.learned_dims());
    for (t, q) in qs.iter().enumerate() {
        for c in 0..offset {
            out[(t, c)] = values[(t, c)];
        }
        // r = log(q_ref⁻¹ q); so3_log is sign-invariant, q and −q give the same r.
        let r = so3_log(&(inverse_reference * q));
        for c in 0..3 {
            out[(t, offset + c)] = r[c];
        }
    }
    Ok(out)
}

/// The ProMPs of several body parts for one task (e.g. `left_hand` pose, `left_forearm`
/// orientation, `chest` orientation), keyed by part name in a deterministic order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BodyPartSet {
    /// Model of each body part, by name.
    pub parts: BTreeMap<String, PoseProMP>,
}

impl BodyPartSet {
    /// Learns one ProMP per part from `(layout, demonstrations)`; every part must have the
    /// same number of demonstrations (they are the same recorded motions).
    pub fn learn(
        demonstrations: &BTreeMap<String, (ValueLayout, Vec<DMatrix<f64>>)>,
        options: &LearnOptions,
    ) -> Result<Self, PrompError> {
        let mut counts = demonstrations.values().map(|(_, d)| d.len());
        if let Some(first) = counts.next()
            && counts.any(|c| c != first)
        {
            return Err(PrompError::InvalidArgument {
                what: "body parts".into(),
                reason: "parts have different numbers of demonstrations".into(),
            });
        }
        let mut parts = BTreeMap::new();
        for (name, (layout, demos)) in demonstrations {
            parts.insert(
                name.clone(),
                PoseProMP::learn(*layout, demos, options)?.model,
            );
        }
        Ok(Self { parts })
    }

    /// Conditions each named part on its via-points; parts without via-points are kept.
    pub fn condition(
        &self,
        via_points: &BTreeMap<String, Vec<ViaPoint>>,
    ) -> Result<Self, PrompError> {
        for name in via_points.keys() {
            if !self.parts.contains_key(name) {
                return Err(PrompError::InvalidArgument {
                    what: "body part".into(),
                    reason: format!("no part named {name:?}"),
                });
            }
        }
        let mut parts = BTreeMap::new();
        for (name, model) in &self.parts {
            let updated = match via_points.get(name) {
                Some(v) => model.condition_on_via_points(v)?,
                None => model.clone(),
            };
            parts.insert(name.clone(), updated);
        }
        Ok(Self { parts })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::geodesic_angle;
    use crate::promp::model::linspace_phases;

    fn pose_demo(yaw: f64, len: usize) -> DMatrix<f64> {
        DMatrix::from_fn(len, 7, |t, c| {
            let z = t as f64 / (len - 1) as f64;
            let q = so3_exp(&Vector3::new(0.0, 0.0, yaw * z + 2.5));
            match c {
                0..=2 => z * (c as f64 + 1.0),
                3 => q.i,
                4 => q.j,
                5 => q.k,
                _ => q.w,
            }
        })
    }

    #[test]
    fn mean_orientation_follows_the_demonstrations() {
        let demos = vec![pose_demo(0.4, 30), pose_demo(0.6, 34), pose_demo(0.5, 32)];
        let model = PoseProMP::learn(ValueLayout::Pose, &demos, &LearnOptions::default())
            .unwrap()
            .model;
        let mean = model.mean_values(&linspace_phases(32));
        let expected = pose_demo(0.5, 32);
        for t in 0..32 {
            let q = |m: &DMatrix<f64>| {
                quaternion_from_xyzw([m[(t, 3)], m[(t, 4)], m[(t, 5)], m[(t, 6)]]).unwrap()
            };
            assert!(geodesic_angle(&q(&mean), &q(&expected)) < 1e-3);
        }
    }

    #[test]
    fn body_part_set_conditions_only_the_named_part() {
        let hand: Vec<DMatrix<f64>> = (0..3)
            .map(|k| pose_demo(0.4 + 0.1 * k as f64, 30))
            .collect();
        let chest: Vec<DMatrix<f64>> = hand.iter().map(|d| d.columns(3, 4).into_owned()).collect();
        let mut parts = BTreeMap::new();
        parts.insert("right_hand".to_string(), (ValueLayout::Pose, hand));
        parts.insert("chest".to_string(), (ValueLayout::Orientation, chest));
        let set = BodyPartSet::learn(&parts, &LearnOptions::default()).unwrap();
        assert_eq!(set.parts["chest"].promp().dims(), 3);
        let goal = set.parts["right_hand"]
            .via_point(
                1.0,
                &pose_demo(0.45, 30)
                    .row(29)
                    .iter()
                    .copied()
                    .collect::<Vec<_>>(),
                1e-8,
            )
            .unwrap();
        let mut via = BTreeMap::new();
        via.insert("right_hand".to_string(), vec![goal]);
        let conditioned = set.condition(&via).unwrap();
        assert_eq!(conditioned.parts["chest"], set.parts["chest"]);
        assert_ne!(conditioned.parts["right_hand"], set.parts["right_hand"]);
        let mut unknown = BTreeMap::new();
        unknown.insert("left_foot".to_string(), Vec::new());
        assert!(set.condition(&unknown).is_err());
    }

    #[test]
    fn mean_pose_matches_mean_values() {
        let demos = vec![pose_demo(0.4, 30), pose_demo(0.6, 34)];
        let model = PoseProMP::learn(ValueLayout::Pose, &demos, &LearnOptions::default())
            .unwrap()
            .model;
        let mut scratch = vec![0.0; model.promp().basis().count()];
        let values = model.mean_values(&[0.42]);
        let pose = model.mean_pose_at(0.42, &mut scratch).unwrap();
        let q = quaternion_from_xyzw([
            values[(0, 3)],
            values[(0, 4)],
            values[(0, 5)],
            values[(0, 6)],
        ])
        .unwrap();
        assert!(
            (pose.translation.vector
                - Vector3::new(values[(0, 0)], values[(0, 1)], values[(0, 2)]))
            .norm()
                < 1e-15
        );
        assert!(geodesic_angle(&pose.rotation, &q) < 1e-12);
    }

    #[test]
    fn zero_quaternion_is_refused() {
        let mut demo = pose_demo(0.4, 10);
        for c in 3..7 {
            demo[(4, c)] = 0.0;
        }
        let err =
            PoseProMP::learn(ValueLayout::Pose, &[demo], &LearnOptions::default()).unwrap_err();
        assert!(matches!(err, PrompError::InvalidQuaternion { row: 4, .. }));
    }
}
