//! Conversions between nalgebra, the project's math, and the glam-based math of parry (and of
//! rapier, which re-exports it): component copies, no arithmetic, so a value crosses between
//! the two libraries unchanged. Both plants and the target tests go through these.

use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::parry::math::{Pose, Vector as GlamVector};

pub(crate) fn glam(v: &Vector3<f64>) -> GlamVector {
    GlamVector::new(v.x, v.y, v.z)
}

pub(crate) fn na(v: GlamVector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub(crate) fn pose(iso: &Isometry3<f64>) -> Pose {
    (*iso).into()
}

pub(crate) fn isometry(pose: &Pose) -> Isometry3<f64> {
    (*pose).into()
}
