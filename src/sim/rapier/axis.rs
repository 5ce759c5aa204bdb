//! Rapier's revolute joints turn about the local X axis of their frames: the rotation that puts
//! X onto a joint's axis, the one way the robot's joints and the doors' hinges are aligned.

use nalgebra::{UnitQuaternion, Vector3};

/// Rotation taking the X axis onto the unit `axis`.
pub(super) fn x_onto(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        // axis = −X: a half turn about Z.
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}
