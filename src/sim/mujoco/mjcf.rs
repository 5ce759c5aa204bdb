//! The MJCF scene of a MuJoCo plant, written from the [`Model`], the URDF's collision
//! primitives and the scenario's objects: model body `k` is MJCF body `b{k}`, joint `i` hinge
//! `j{i}`, door `d` bodies `door{d}_leaf` / `door{d}_handle` with joints `door{d}_hinge` /
//! `door{d}_lever` and the equality `door{d}_latch`, hand `h`'s weld to it `grasp{h}_door{d}`,
//! target `t` geom `target{t}`; the plant finds its ids by these names. Numbers are written
//! in Rust's round-trip float format.

use std::fmt::Write as _;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rapier3d_f64::parry::shape::SharedShape;

use crate::robot::{FrameIndex, Model};
use crate::scenario::schema::{Door, WorldObject};
use crate::sim::world::collision::robot_collisions;
use crate::sim::world::door::{LeverInertia, PlantDoor};
use crate::sim::world::target::TargetBody;
use crate::sim::{DoorId, PlantConfig, PlantError, TargetId, WorldObjectId};

/// Collision bits: the robot's geoms are of type 1 and accept type 2, the environment's the
/// other way round, so the robot never collides with itself nor the world with itself.
const ROBOT_CONTACT: &str = r#"contype="1" conaffinity="2""#;
const ENVIRONMENT_CONTACT: &str = r#"contype="2" conaffinity="1""#;

/// Rx(−π/2): parry's cylinders and capsules lie along Y, MuJoCo's along Z.
fn z_to_y() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2)
}

/// `pos="…" quat="…"` of a pose (MuJoCo quaternions are `w x y z`).
fn pose_attributes(pose: &Isometry3<f64>) -> String {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    format!(
        r#"pos="{} {} {}" quat="{} {} {} {}""#,
        t.x, t.y, t.z, q.w, q.i, q.j, q.k
    )
}

fn vector_attribute(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

/// An MJCF `<geom>` for a parry primitive at `pose` in its body.
fn geom_element(
    shape: &SharedShape,
    pose: &Isometry3<f64>,
    extra: &str,
    link: &str,
) -> Result<String, PlantError> {
    let (kind, size, pose) = if let Some(c) = shape.as_cuboid() {
        let h = c.half_extents;
        ("box", format!("{} {} {}", h.x, h.y, h.z), *pose)
    } else if let Some(b) = shape.as_ball() {
        ("sphere", format!("{}", b.radius), *pose)
    } else if let Some(c) = shape.as_cylinder() {
        (
            "cylinder",
            format!("{} {}", c.radius, c.half_height),
            pose * z_to_y(),
        )
    } else if let Some(c) = shape.as_capsule() {
        (
            "capsule",
            format!("{} {}", c.radius, c.half_height()),
            pose * z_to_y(),
        )
    } else {
        return Err(PlantError::UnsupportedCollision {
            link: link.to_string(),
            reason: "a shape MuJoCo's scene writer does not know".into(),
        });
    };
    Ok(format!(
        r#"<geom type="{kind}" size="{size}" {} {extra}/>"#,
        pose_attributes(&pose)
    ))
}

/// One robot collision primitive: the parry shape for the target tests and its pose in the
/// model body.
pub(super) struct RobotGeom {
    pub shape: SharedShape,
    pub in_body: Isometry3<f64>,
    pub body: usize,
    pub link: FrameIndex,
}

/// The MJCF scene and the facts the plant keeps from writing it.
pub(super) struct Scene {
    pub xml: String,
    /// Robot collision primitives, in model body order (URDF order within a body).
    pub robot_geoms: Vec<RobotGeom>,
    /// The doors, in scenario order.
    pub doors: Vec<PlantDoor>,
    pub targets: Vec<TargetBody>,
    /// The ids of the scenario's objects, in file order.
    pub ids: Vec<WorldObjectId>,
}

/// The scene of the robot (palms on model bodies `palm_bodies`) and a scenario's `objects`.
pub(super) fn write_scene(
    model: &Model,
    urdf: &str,
    config: &PlantConfig,
    palm_bodies: [usize; 2],
    objects: &[WorldObject],
) -> Result<Scene, PlantError> {
    let collisions = robot_collisions(model, urdf)?;
    let friction = format!(r#"friction="{} 0.005 0.0001""#, config.friction);

    // Collision primitives per model body, in URDF order within a body.
    let mut geoms: Vec<Vec<String>> = vec![Vec::new(); model.n_bodies()];
    let mut robot_geoms = Vec::new();
    for c in collisions {
        let in_body = c.link_in_body * c.in_link;
        let extra = format!("{ROBOT_CONTACT} {friction}");
        let link_name = &model.frames()[c.link].name;
        geoms[c.body].push(geom_element(&c.shape, &in_body, &extra, link_name)?);
        robot_geoms.push(RobotGeom {
            shape: c.shape,
            in_body,
            body: c.body,
            link: c.link,
        });
    }
    robot_geoms.sort_by_key(|g| g.body);

    let mut children: Vec<Vec<usize>> = vec![Vec::new(); model.n_bodies()];
    for (i, joint) in model.joints().iter().enumerate() {
        children[joint.parent_body].push(i);
    }

    let mut xml = String::new();
    let g = model.gravity();
    let _ = writeln!(xml, r#"<mujoco model="{}">"#, model.name());
    let _ = writeln!(
        xml,
        r#"<compiler angle="radian" inertiafromgeom="false" autolimits="true"/>"#
    );
    let _ = writeln!(
        xml,
        r#"<option timestep="{}" gravity="{}" integrator="implicitfast" cone="elliptic" impratio="10"/>"#,
        config.dt,
        vector_attribute(&g)
    );
    // Joint stops as stiff as MuJoCo's soft constraints allow at this step (time constant
    // 2·dt, the stability bound): mechanical stops, solved as hard limits on rapier.
    let _ = writeln!(
        xml,
        r#"<default><joint solreflimit="{} 1"/></default>"#,
        2.0 * config.dt
    );
    let _ = writeln!(xml, "<worldbody>");
    let _ = writeln!(
        xml,
        r#"<geom name="ground" type="plane" size="0 0 1" {ENVIRONMENT_CONTACT} {friction}/>"#
    );

    // The robot, depth first from the floating base.
    fn write_body(
        xml: &mut String,
        model: &Model,
        config: &PlantConfig,
        children: &[Vec<usize>],
        geoms: &[Vec<String>],
        k: usize,
    ) {
        let placement = match k {
            0 => Isometry3::identity(),
            _ => model.joints()[k - 1].placement.to_isometry(),
        };
        let _ = writeln!(xml, r#"<body name="b{k}" {}>"#, pose_attributes(&placement));
        if k == 0 {
            let _ = writeln!(xml, r#"<freejoint name="root"/>"#);
        } else {
            let joint = &model.joints()[k - 1];
            let range = if joint.lower_limit.is_finite() && joint.upper_limit.is_finite() {
                format!(r#" range="{} {}""#, joint.lower_limit, joint.upper_limit)
            } else {
                String::new()
            };
            let _ = writeln!(
                xml,
                r#"<joint name="j{}" type="hinge" axis="{}"{range} armature="{}" damping="{}" frictionloss="{}"/>"#,
                k - 1,
                vector_attribute(&joint.axis),
                config.armature,
                config.joint_damping,
                config.joint_friction
            );
        }
        let inertia = model.body_inertia(k);
        let r = &inertia.rotational;
        let _ = writeln!(
            xml,
            r#"<inertial pos="{}" mass="{}" fullinertia="{} {} {} {} {} {}"/>"#,
            vector_attribute(&inertia.com),
            inertia.mass,
            r[(0, 0)],
            r[(1, 1)],
            r[(2, 2)],
            r[(0, 1)],
            r[(0, 2)],
            r[(1, 2)]
        );
        for geom in &geoms[k] {
            let _ = writeln!(xml, "{geom}");
        }
        for &i in &children[k] {
            write_body(xml, model, config, children, geoms, i + 1);
        }
        let _ = writeln!(xml, "</body>");
    }
    write_body(&mut xml, model, config, &children, &geoms, 0);

    let mut equality = String::new();
    let mut doors = Vec::new();
    let mut targets = Vec::new();
    let mut ids = Vec::new();
    for object in objects {
        match object {
            WorldObject::Door(door) => {
                let d = doors.len();
                let plant_door = write_door(&mut xml, door, config, &friction, d)?;
                let _ = writeln!(
                    equality,
                    r#"<joint name="door{d}_latch" joint1="door{d}_hinge" polycoef="0 0 0 0 0"/>"#
                );
                for (h, palm_body) in palm_bodies.iter().enumerate() {
                    let _ = writeln!(
                        equality,
                        r#"<weld name="grasp{h}_door{d}" body1="b{palm_body}" body2="door{d}_handle" active="false"/>"#
                    );
                }
                doors.push(plant_door);
                ids.push(WorldObjectId::Door(DoorId(d)));
            }
            WorldObject::PunchTarget(target) => {
                let body = TargetBody::build(target, model.n_bodies())?;
                // In the scene for MuJoCo's own tools, but without contacts: a target is a
                // sensor volume, tested with parry after each step (module documentation).
                let t = targets.len();
                let _ = writeln!(
                    xml,
                    r#"<geom name="target{t}" type="box" size="{}" {} contype="0" conaffinity="0"/>"#,
                    vector_attribute(&body.half_extents),
                    pose_attributes(&body.pose)
                );
                targets.push(body);
                ids.push(WorldObjectId::PunchTarget(TargetId(t)));
            }
        }
    }
    let _ = writeln!(xml, "</worldbody>");
    if !equality.is_empty() {
        let _ = writeln!(xml, "<equality>\n{equality}</equality>");
    }
    let _ = writeln!(xml, "</mujoco>");
    Ok(Scene {
        xml,
        robot_geoms,
        doors,
        targets,
        ids,
    })
}

/// A door's frame, leaf and lever as MJCF (the same bodies, joints and parameters as the
/// rapier plant's door, `crate::sim::world::door`).
fn write_door(
    xml: &mut String,
    door: &Door,
    config: &PlantConfig,
    friction: &str,
    d: usize,
) -> Result<PlantDoor, PlantError> {
    let c = &config.door;
    let plant_door = PlantDoor::new(door, c)?;
    let geometry = &plant_door.geometry;
    let t_world_door = geometry.door_pose;
    for (centre, half) in &geometry.frame_boxes {
        let _ = writeln!(
            xml,
            r#"<geom type="box" size="{}" {} {ENVIRONMENT_CONTACT} {friction}/>"#,
            vector_attribute(half),
            pose_attributes(&(t_world_door * centre))
        );
    }
    let half = geometry.leaf_half_extents;
    let m = door.leaf_mass_kg;
    let (t, w, h) = (2.0 * half.x, 2.0 * half.y, 2.0 * half.z);
    let _ = writeln!(
        xml,
        r#"<body name="door{d}_leaf" {}>"#,
        pose_attributes(&t_world_door)
    );
    let _ = writeln!(
        xml,
        r#"<joint name="door{d}_hinge" type="hinge" pos="{}" axis="{}" range="0 {}" damping="{}" frictionloss="{}"/>"#,
        vector_attribute(&geometry.hinge_point.coords),
        vector_attribute(&geometry.hinge_axis),
        c.max_opening_rad,
        door.hinge_damping_n_m_s_per_rad,
        door.hinge_friction_n_m
    );
    let _ = writeln!(
        xml,
        r#"<inertial pos="0 0 {}" mass="{m}" diaginertia="{} {} {}"/>"#,
        half.z,
        m / 12.0 * (w * w + h * h),
        m / 12.0 * (t * t + h * h),
        m / 12.0 * (t * t + w * w)
    );
    let _ = writeln!(
        xml,
        r#"<geom type="box" pos="0 0 {}" size="{}" {ENVIRONMENT_CONTACT} {friction}/>"#,
        half.z,
        vector_attribute(&half)
    );
    let lever = LeverInertia::of(door, c, geometry);
    let k = door.handle_spring_stiffness_n_m_per_rad;
    let _ = writeln!(
        xml,
        r#"<body name="door{d}_handle" {}>"#,
        pose_attributes(&geometry.handle_in_leaf)
    );
    let _ = writeln!(
        xml,
        r#"<joint name="door{d}_lever" type="hinge" axis="{}" range="0 {}" stiffness="{k}" springref="0" damping="{}"/>"#,
        vector_attribute(&geometry.handle_axis),
        door.handle_range_rad,
        lever.spring_damping
    );
    let _ = writeln!(
        xml,
        r#"<inertial pos="0 0 0" mass="{}" diaginertia="{}"/>"#,
        lever.mass,
        vector_attribute(&lever.diagonal)
    );
    let _ = writeln!(xml, "</body>\n</body>");
    Ok(plant_door)
}
