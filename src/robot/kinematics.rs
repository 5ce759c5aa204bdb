//! Forward kinematics: body and frame placements from q (Featherstone §4.1; Pinocchio
//! `forwardKinematics`, `updateFramePlacements`).

use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3};

use super::data::Data;
use super::model::{AlignedAxis, FrameIndex, JointKind, Model};
use super::spatial::{Motion, Se3, axis_angle_rotation};

/// Placement of the free-flyer base in the world from `q[0..7] = [x, y, z, qx, qy, qz, qw]`.
/// The quaternion is normalized here, so a slightly non-unit q (integration drift) is safe.
#[inline]
pub(crate) fn base_placement(q: &DVector<f64>) -> Se3 {
    let rotation = UnitQuaternion::new_normalize(Quaternion::new(q[6], q[3], q[4], q[5]));
    Se3::new(
        *rotation.to_rotation_matrix().matrix(),
        Vector3::new(q[0], q[1], q[2]),
    )
}

/// Placement of body `k ≥ 1` in its parent's frame at joint position `qj`.
#[inline]
pub(crate) fn joint_transform(model: &Model, body: usize, qj: f64) -> Se3 {
    let joint = &model.joints[body - 1];
    let p = &joint.placement;
    match joint.kind {
        JointKind::Revolute => match model.bodies[body].aligned_axis {
            // P · R_i(θ) only mixes the two columns of P orthogonal to axis i.
            Some(AlignedAxis { index, sign }) => {
                let (s, c) = (qj * sign).sin_cos();
                let (a, b) = ((index + 1) % 3, (index + 2) % 3);
                let (pa, pb) = (p.rotation.column(a), p.rotation.column(b));
                let mut rotation = p.rotation;
                rotation.set_column(a, &(pa * c + pb * s));
                rotation.set_column(b, &(pb * c - pa * s));
                Se3::new(rotation, p.translation)
            }
            None => Se3::new(
                p.rotation * axis_angle_rotation(&joint.axis, qj),
                p.translation,
            ),
        },
        JointKind::Prismatic => Se3::new(p.rotation, p.translation + p.rotation * joint.axis * qj),
    }
}

/// Fills `data.li_m_i` and `data.o_m_i` for configuration `q` (length nq).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &DVector<f64>) {
    assert_eq!(q.len(), model.nq(), "q has the wrong length");
    let base = base_placement(q);
    data.li_m_i[0] = base;
    data.o_m_i[0] = base;
    for k in 1..model.n_bodies() {
        let li_m_i = joint_transform(model, k, q[6 + k]);
        data.li_m_i[k] = li_m_i;
        data.o_m_i[k] = data.o_m_i[model.bodies[k].parent].compose(&li_m_i);
    }
}

/// Fills `data.o_m_f` from `data.o_m_i` (call [`forward_kinematics`] first).
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for ((o_m_f, frame), &at_origin) in data
        .o_m_f
        .iter_mut()
        .zip(&model.frames)
        .zip(&model.frame_at_body_origin)
    {
        *o_m_f = if at_origin {
            data.o_m_i[frame.body]
        } else {
            data.o_m_i[frame.body].compose(&frame.placement)
        };
    }
}

/// [`forward_kinematics`] then [`update_frame_placements`].
pub fn frames_forward_kinematics(model: &Model, data: &mut Data, q: &DVector<f64>) {
    forward_kinematics(model, data, q);
    update_frame_placements(model, data);
}

/// Placement of one frame in the world from `data.o_m_i` (after [`forward_kinematics`]);
/// also stored in `data.o_m_f[frame]`.
pub fn update_frame_placement(model: &Model, data: &mut Data, frame: FrameIndex) -> Se3 {
    let f = &model.frames[frame];
    let o_m_f = data.o_m_i[f.body].compose(&f.placement);
    data.o_m_f[frame] = o_m_f;
    o_m_f
}

/// Body twist from velocity `v`: base `[v_lin; ω]` in the base frame, joints by rate.
#[inline]
pub(crate) fn base_twist(v: &DVector<f64>) -> Motion {
    Motion::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    )
}

/// [`forward_kinematics`], then the body twists `data.v` (body frames) for velocity `v`.
pub fn forward_kinematics_with_velocity(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) {
    forward_kinematics(model, data, q);
    propagate_velocities(model, data, v);
}

/// `data.v` from `data.li_m_i` and `v`: `v_k = li_m_k⁻¹ v_parent + S_k q̇_k` (Featherstone
/// eq. 5.7).
pub(crate) fn propagate_velocities(model: &Model, data: &mut Data, v: &DVector<f64>) {
    assert_eq!(v.len(), model.nv(), "v has the wrong length");
    data.v[0] = base_twist(v);
    for k in 1..model.n_bodies() {
        let parent = model.bodies[k].parent;
        data.v[k] = data.li_m_i[k].act_inv_motion(&data.v[parent])
            + model.bodies[k].motion_subspace * v[Model::dof(k)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aligned_axis_transform_equals_general_formula() {
        let link = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;
        let mut urdf = format!(r#"<robot name="axes"><link name="l0">{link}</link>"#);
        for (i, axis) in ["1 0 0", "0 1 0", "0 0 -1", "0 -1 0"].iter().enumerate() {
            urdf += &format!(
                r#"<link name="l{}">{link}</link><joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{}"/><origin xyz="0.1 0.2 0.3" rpy="0.4 -0.5 0.6"/><axis xyz="{axis}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>"#,
                i + 1,
                i + 1
            );
        }
        urdf += "</robot>";
        let model = Model::from_urdf_str(&urdf).expect("loads");
        for k in 1..model.n_bodies() {
            assert!(model.bodies[k].aligned_axis.is_some());
            let joint = &model.joints[k - 1];
            let fast = joint_transform(&model, k, 0.83);
            let general = joint.placement.rotation * axis_angle_rotation(&joint.axis, 0.83);
            assert!(
                (fast.rotation - general).amax() < 1e-15,
                "joint {}",
                joint.name
            );
            assert_eq!(fast.translation, joint.placement.translation);
        }
    }
}
