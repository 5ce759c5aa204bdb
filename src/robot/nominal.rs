//! The nominal Nadia configuration in one place: the repository's URDF, the standing pose
//! (pelvis height, soles on the floor; `robots/nadia/README.md`), standing at a place and
//! heading, the neck turned to look at a point, and the direction a hand's fingers point.

use std::path::PathBuf;

use nalgebra::{DVector, Point3, UnitQuaternion, Vector3};

use super::{FrameIndex, Model, forward_kinematics, update_frame_placement};

/// Pelvis height of the nominal standing pose, soles at z = 0 (robots/nadia/README.md).
pub const NOMINAL_PELVIS_HEIGHT: f64 = 1.001;

/// The head camera frame (the operator's viewpoint) and the neck joints that aim it.
pub const HEAD_CAMERA: &str = "HEAD_CAMERA";
const NECK_YAW: &str = "NECK_Z";
const NECK_PITCH: &str = "NECK_Y";

/// A frame or joint the nominal configuration needs is not in the model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the model has no frame `{0}`, which the scripts need")]
pub struct MissingFrame(pub &'static str);

/// `robots/nadia/nadia.urdf` of this repository.
pub fn nadia_urdf_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/nadia/nadia.urdf")
}

/// The nominal standing configuration at the origin, facing +X.
pub fn nominal_configuration(model: &Model) -> DVector<f64> {
    let mut q = model.neutral_configuration();
    q[2] = NOMINAL_PELVIS_HEIGHT;
    q
}

/// The nominal standing configuration with the pelvis above `position_m` (world x, y), turned
/// by `yaw_rad` about the vertical.
pub fn standing_configuration(model: &Model, position_m: [f64; 2], yaw_rad: f64) -> DVector<f64> {
    let mut q = model.neutral_configuration();
    q[0] = position_m[0];
    q[1] = position_m[1];
    q[2] = NOMINAL_PELVIS_HEIGHT;
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad);
    q[3] = r.i;
    q[4] = r.j;
    q[5] = r.k;
    q[6] = r.w;
    q
}

/// Turns the neck of `q` so that the head camera points at `point` (world): a few fixed-point
/// iterations on yaw and pitch, within the neck's limits.
pub fn gaze_at(
    model: &Model,
    q: &mut DVector<f64>,
    point: &Vector3<f64>,
) -> Result<(), MissingFrame> {
    let camera = model
        .frame_index(HEAD_CAMERA)
        .ok_or(MissingFrame(HEAD_CAMERA))?;
    let yaw = model.joint_index(NECK_YAW).ok_or(MissingFrame(NECK_YAW))?;
    let pitch = model
        .joint_index(NECK_PITCH)
        .ok_or(MissingFrame(NECK_PITCH))?;
    let mut data = super::Data::new(model);
    for _ in 0..8 {
        forward_kinematics(model, &mut data, q);
        let pose = update_frame_placement(model, &mut data, camera).to_isometry();
        let d = pose.inverse_transform_point(&Point3::from(*point));
        let yaw_error = d.y.atan2(d.x);
        let pitch_error = (-d.z).atan2((d.x * d.x + d.y * d.y).sqrt());
        for (j, error) in [(yaw, yaw_error), (pitch, pitch_error)] {
            let joint = &model.joints()[j];
            q[7 + j] = (q[7 + j] + error).clamp(joint.lower_limit, joint.upper_limit);
        }
    }
    Ok(())
}

/// The direction the fingers of a hand point in its palm frame: from the wrist (the origin of
/// the hand's body) through the palm frame, which sits between it and the finger tips.
pub fn fingers_in_palm(model: &Model, palm: FrameIndex) -> Vector3<f64> {
    let placement = model.frames()[palm].placement.to_isometry();
    (placement.rotation.inverse() * placement.translation.vector)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::zeros)
}
