//! The robot's collision primitives from its URDF, as parry shapes on model bodies: what both
//! plants collide with the environment and what the punch-target tests check. Box, cylinder,
//! sphere and capsule only; a mesh is refused with its link. Shapes keep parry's conventions
//! (cylinders and capsules along their Y axis), each engine converts from there.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::parry::shape::SharedShape;

use crate::robot::{FrameIndex, FrameKind, Model};
use crate::sim::PlantError;

/// One `<collision>` of the URDF on the model body that carries its link.
pub(crate) struct RobotCollision {
    pub shape: SharedShape,
    /// Model frame of the URDF link.
    pub link: FrameIndex,
    /// Model body carrying the link.
    pub body: usize,
    /// The link frame in the body frame.
    pub link_in_body: Isometry3<f64>,
    /// The shape's frame in the link frame.
    pub in_link: Isometry3<f64>,
}

/// Every `<collision>` of the URDF text, links in file order and collisions in link order. The
/// URDF's link names must be the model's.
pub(crate) fn robot_collisions(
    model: &Model,
    urdf: &str,
) -> Result<Vec<RobotCollision>, PlantError> {
    let robot = urdf_rs::read_from_string(urdf).map_err(|e| PlantError::Urdf {
        message: e.to_string(),
    })?;
    let mut collisions = Vec::new();
    for link in &robot.links {
        if link.collision.is_empty() {
            continue;
        }
        let frame_index = model
            .frame_index_of_kind(&link.name, FrameKind::Link)
            .ok_or_else(|| PlantError::NoSuchLink {
                name: link.name.clone(),
                purpose: "URDF link with a <collision>",
            })?;
        let frame = &model.frames()[frame_index];
        let link_in_body = frame.placement.to_isometry();
        for collision in &link.collision {
            let (shape, in_link) = collision_shape(&link.name, collision)?;
            collisions.push(RobotCollision {
                shape,
                link: frame_index,
                body: frame.body,
                link_in_body,
                in_link,
            });
        }
    }
    Ok(collisions)
}

/// One collider shape and its pose in the link frame from a URDF `<collision>`.
fn collision_shape(
    link: &str,
    collision: &urdf_rs::Collision,
) -> Result<(SharedShape, Isometry3<f64>), PlantError> {
    let unsupported = |reason: String| PlantError::UnsupportedCollision {
        link: link.to_string(),
        reason,
    };
    let [x, y, z] = collision.origin.xyz.0;
    let [roll, pitch, yaw] = collision.origin.rpy.0;
    let origin = Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    );
    let positive = |name: &str, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(unsupported(format!("{name} is {value}, expected > 0")))
        }
    };
    // URDF cylinders and capsules lie along their Z axis, parry's along Y: Rx(π/2) maps Y to Z.
    let y_to_z = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    match &collision.geometry {
        urdf_rs::Geometry::Box { size } => {
            let [a, b, c] = size.0;
            Ok((
                SharedShape::cuboid(
                    positive("box size x", a)? / 2.0,
                    positive("box size y", b)? / 2.0,
                    positive("box size z", c)? / 2.0,
                ),
                origin,
            ))
        }
        urdf_rs::Geometry::Sphere { radius } => Ok((
            SharedShape::ball(positive("sphere radius", *radius)?),
            origin,
        )),
        urdf_rs::Geometry::Cylinder { radius, length } => Ok((
            SharedShape::cylinder(
                positive("cylinder length", *length)? / 2.0,
                positive("cylinder radius", *radius)?,
            ),
            origin * y_to_z,
        )),
        urdf_rs::Geometry::Capsule { radius, length } => Ok((
            SharedShape::capsule_y(
                positive("capsule length", *length)? / 2.0,
                positive("capsule radius", *radius)?,
            ),
            origin * y_to_z,
        )),
        urdf_rs::Geometry::Mesh { filename, .. } => Err(unsupported(format!(
            "mesh `{filename}` (only box, cylinder, sphere and capsule primitives)"
        ))),
    }
}
