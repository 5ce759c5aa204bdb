//! The MuJoCo backend (cargo feature `mujoco`, MuJoCo 3.17.0 through mujoco-rs; DESIGN §6.3).
//!
//! The same scene as [`super::RapierPlant`], written as MJCF from the [`Model`], the URDF's
//! collision primitives and the scenario's objects, and compiled by MuJoCo once per plant:
//!
//! - Model body `k` is MJCF body `b{k}` with the model's mass, centre of mass and inertia
//!   (`inertiafromgeom` off); body 0 carries a free joint, joint `i` is hinge `j{i}` placed at
//!   the joint placement with the model's axis, limits, and the plant's armature, damping and
//!   dry friction. MuJoCo's hinge coordinate is the model's joint angle, same sign and zero.
//! - Torques enter as `qfrc_applied` on the joint DoFs (no actuator model), saturated at the
//!   effort limits as on rapier. External wrenches enter as `xfrc_applied`, moved from the
//!   body origin to the centre of mass where MuJoCo applies them.
//! - Robot geoms collide with the environment only (`contype`/`conaffinity`): the ground
//!   plane, the door frames and the door leaves. Leaves touch the robot only.
//! - Door: leaf on a hinge with viscous damping and Coulomb friction (`frictionloss`), limits
//!   `[0, max_opening_rad]`; lever on a sprung, damped hinge with limits `[0, handle_range]`;
//!   the latch is a joint equality holding the hinge at 0, active while latched, with the same
//!   retract and re-engage rule as on rapier ([`super::door`]).
//! - A grasp is a weld equality between the palm's body and the lever, one per hand and door,
//!   inactive until the gripper closes within tolerance; its relative pose is written into
//!   the model at that moment, so the weld holds the pose it was closed at.
//! - Punch targets are contact-free boxes in the scene (`target{i}`), and sensor volumes
//!   tested with parry against the robot's collision primitives after each step, exactly as
//!   on rapier ([`super::target`]).
//!
//! # State after a step
//!
//! `mj_step` integrates but leaves the body poses at the configuration it started from; the
//! plant runs MuJoCo's kinematics once more so that `q`, `v`, body poses, door states and
//! target tests all describe the same instant, as rapier's do. The foot contacts are those
//! the step solved.
//!
//! # Where MuJoCo differs from rapier, by design of the engines
//!
//! Contacts and equality constraints are soft in MuJoCo (a spring-damper with MuJoCo's
//! default `solref`/`solimp`): feet sink a fraction of a millimetre under the robot's weight,
//! and a weld or latch yields a little under load. Friction uses MuJoCo's elliptic cones.
//! Rapier solves its contacts and joints as hard impulse constraints.

use std::fmt::Write as _;

use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};
use nalgebra::{DVector, Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::geometry::SharedShape;

use super::door::LeverInertia;
use super::rapier::{collision_shape, pose};
use super::shared::{Commands, GripperChange, foot_frames, nearest_lever, palm_frames};
use super::target::{RobotShape, TargetBody};
use super::{
    DoorGeometry, DoorId, DoorState, FootContact, GraspAttempt, GraspOffset, GraspOutcome,
    GripperCommand, ObjectBody, Plant, PlantConfig, PlantError, Side, TargetId, TargetTouch,
    WorldBox, WorldBoxKind, WorldObjectId, check_force, check_vector,
};
use crate::robot::{Force, FrameIndex, FrameKind, Model, Se3};
use crate::scenario::schema::{Door, WorldObject};

/// The MuJoCo version mujoco-rs 7.0.0 binds, as `mj_version()` reports it (3.17.0).
const MUJOCO_VERSION: i32 = 3_017_000;
/// What to run when the library is missing or another version.
const FETCH: &str = "run scripts/fetch-mujoco.sh and rebuild";
/// Target touches kept without reallocating (a study trial has a handful).
const TOUCH_CAPACITY: usize = 256;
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
struct RobotGeom {
    shape: SharedShape,
    in_body: Isometry3<f64>,
    body: usize,
    link: FrameIndex,
}

/// One door's MuJoCo ids and its latch state.
struct MjDoor {
    geometry: DoorGeometry,
    unlatch_angle_rad: f64,
    latched: bool,
    leaf_body: usize,
    handle_body: usize,
    hinge_qpos: usize,
    hinge_dof: usize,
    lever_qpos: usize,
    lever_dof: usize,
    latch_eq: usize,
    /// Weld equality per hand (left, right) to this door's lever.
    welds: [usize; 2],
    leaf_wrench: Option<Force>,
    handle_wrench: Option<Force>,
}

/// What the plant needs to know about one foot.
struct MjFoot {
    /// MuJoCo geom ids of the foot's body.
    geoms: Vec<usize>,
    body: usize,
    sole_in_body: Se3,
}

/// The humanoid and the scenario's world in MuJoCo (see the module documentation).
pub struct MujocoPlant {
    model: Model,
    config: PlantConfig,
    mjcf: String,
    data: MjData<Box<MjModel>>,
    /// MuJoCo body id of each model body.
    bodies: Vec<usize>,
    /// `qpos` and `qvel` addresses of each model joint.
    joint_qpos: Vec<usize>,
    joint_dof: Vec<usize>,
    ground_geom: usize,
    feet: [MjFoot; 2],
    tick: u64,
    q: DVector<f64>,
    v: DVector<f64>,
    commands: Commands,
    contacts: [FootContact; 2],
    /// Per hand: the model body carrying the palm frame and the palm in that body.
    palms: [(usize, Isometry3<f64>); 2],
    doors: Vec<MjDoor>,
    targets: Vec<TargetBody>,
    robot_geoms: Vec<RobotGeom>,
    touches: Vec<TargetTouch>,
    held: [Option<DoorId>; 2],
    last_grasp: [Option<GraspAttempt>; 2],
}

fn mujoco_error(message: impl Into<String>) -> PlantError {
    PlantError::Mujoco {
        message: message.into(),
    }
}

/// Refuses a linked library of another version before mujoco-rs would panic on it.
fn check_version() -> Result<(), PlantError> {
    // SAFETY: mj_version only reads a constant of the loaded library.
    let linked = unsafe { mujoco_rs::mujoco_c::mj_version() };
    if linked != MUJOCO_VERSION {
        return Err(mujoco_error(format!(
            "the linked library is MuJoCo {}.{}.{}, expected 3.17.0; {FETCH}",
            linked / 1_000_000,
            linked / 1000 % 1000,
            linked % 1000
        )));
    }
    Ok(())
}

/// The MJCF scene and the facts the plant keeps from writing it.
struct Scene {
    xml: String,
    robot_geoms: Vec<RobotGeom>,
    door_geometries: Vec<(DoorGeometry, f64)>,
    targets: Vec<TargetBody>,
    ids: Vec<WorldObjectId>,
}

fn write_scene(
    model: &Model,
    urdf: &str,
    config: &PlantConfig,
    palm_bodies: [usize; 2],
    objects: &[WorldObject],
) -> Result<Scene, PlantError> {
    let robot = urdf_rs::read_from_string(urdf).map_err(|e| PlantError::Urdf {
        message: e.to_string(),
    })?;
    let friction = format!(r#"friction="{} 0.005 0.0001""#, config.friction);

    // Collision primitives per model body, in URDF order within a body.
    let mut geoms: Vec<Vec<String>> = vec![Vec::new(); model.n_bodies()];
    let mut robot_geoms = Vec::new();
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
            let in_body = link_in_body * in_link;
            let extra = format!("{ROBOT_CONTACT} {friction}");
            geoms[frame.body].push(geom_element(&shape, &in_body, &extra, &link.name)?);
            robot_geoms.push(RobotGeom {
                shape,
                in_body,
                body: frame.body,
                link: frame_index,
            });
        }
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
    let mut door_geometries = Vec::new();
    let mut targets = Vec::new();
    let mut ids = Vec::new();
    for object in objects {
        match object {
            WorldObject::Door(door) => {
                let d = door_geometries.len();
                let geometry = write_door(&mut xml, door, config, &friction, d)?;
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
                door_geometries.push((geometry, door.unlatch_angle_rad));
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
        door_geometries,
        targets,
        ids,
    })
}

/// A door's frame, leaf and lever as MJCF (the same bodies, joints and parameters as
/// [`super::door`]'s rapier door).
fn write_door(
    xml: &mut String,
    door: &Door,
    config: &PlantConfig,
    friction: &str,
    d: usize,
) -> Result<DoorGeometry, PlantError> {
    let c = &config.door;
    let geometry = DoorGeometry::new(door, c)?;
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
    let lever = LeverInertia::of(door, c, &geometry);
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
    Ok(geometry)
}

impl MujocoPlant {
    /// Builds the plant for `model` with the collisions of the same URDF text and every
    /// object of a scenario (their ids in file order), the robot at `q` (at rest).
    pub fn new(
        model: Model,
        urdf: &str,
        config: PlantConfig,
        q: &DVector<f64>,
        objects: &[WorldObject],
    ) -> Result<(MujocoPlant, Vec<WorldObjectId>), PlantError> {
        check_version()?;
        config.validate()?;
        check_vector("q", q, model.nq())?;

        let palms = palm_frames(&model, &config)?;
        let scene = write_scene(&model, urdf, &config, [palms[0].0, palms[1].0], objects)?;
        let mj_model = MjModel::from_xml_string(&scene.xml)
            .map_err(|e| mujoco_error(format!("the generated scene does not compile: {e}")))?;

        let id = |kind: MjtObjBase, name: &str| {
            mj_model
                .name_to_id(kind, name)
                .ok_or_else(|| mujoco_error(format!("the compiled scene has no `{name}`")))
        };
        let bodies = (0..model.n_bodies())
            .map(|k| id(MjtObjBase::mjOBJ_BODY, &format!("b{k}")))
            .collect::<Result<Vec<_>, _>>()?;
        let mut joint_qpos = Vec::with_capacity(model.n_joints());
        let mut joint_dof = Vec::with_capacity(model.n_joints());
        for i in 0..model.n_joints() {
            let j = id(MjtObjBase::mjOBJ_JOINT, &format!("j{i}"))?;
            joint_qpos.push(mj_model.jnt_qposadr()[j] as usize);
            joint_dof.push(mj_model.jnt_dofadr()[j] as usize);
        }
        let ground_geom = id(MjtObjBase::mjOBJ_GEOM, "ground")?;

        let mut feet = Vec::with_capacity(2);
        for (foot, link) in foot_frames(&model, &config)?.iter().zip(&config.foot_links) {
            let geoms: Vec<usize> = mj_model
                .geom_bodyid()
                .iter()
                .enumerate()
                .filter(|&(_, &b)| b as usize == bodies[foot.body])
                .map(|(g, _)| g)
                .collect();
            if geoms.is_empty() {
                return Err(PlantError::NoSuchLink {
                    name: link.clone(),
                    purpose: "foot link with a <collision>",
                });
            }
            feet.push(MjFoot {
                geoms,
                body: foot.body,
                sole_in_body: foot.sole_in_body,
            });
        }
        let feet: [MjFoot; 2] = feet.try_into().map_err(|_| PlantError::InvalidConfig {
            field: "foot_links",
            value: format!("{:?}", config.foot_links),
            expected: "two feet",
        })?;

        let mut doors = Vec::with_capacity(scene.door_geometries.len());
        for (d, (geometry, unlatch)) in scene.door_geometries.into_iter().enumerate() {
            let hinge = id(MjtObjBase::mjOBJ_JOINT, &format!("door{d}_hinge"))?;
            let lever = id(MjtObjBase::mjOBJ_JOINT, &format!("door{d}_lever"))?;
            doors.push(MjDoor {
                geometry,
                unlatch_angle_rad: unlatch,
                latched: true,
                leaf_body: id(MjtObjBase::mjOBJ_BODY, &format!("door{d}_leaf"))?,
                handle_body: id(MjtObjBase::mjOBJ_BODY, &format!("door{d}_handle"))?,
                hinge_qpos: mj_model.jnt_qposadr()[hinge] as usize,
                hinge_dof: mj_model.jnt_dofadr()[hinge] as usize,
                lever_qpos: mj_model.jnt_qposadr()[lever] as usize,
                lever_dof: mj_model.jnt_dofadr()[lever] as usize,
                latch_eq: id(MjtObjBase::mjOBJ_EQUALITY, &format!("door{d}_latch"))?,
                welds: [
                    id(MjtObjBase::mjOBJ_EQUALITY, &format!("grasp0_door{d}"))?,
                    id(MjtObjBase::mjOBJ_EQUALITY, &format!("grasp1_door{d}"))?,
                ],
                leaf_wrench: None,
                handle_wrench: None,
            });
        }

        let mut plant = MujocoPlant {
            q: q.clone(),
            v: DVector::zeros(model.nv()),
            commands: Commands::new(&model),
            model,
            config,
            mjcf: scene.xml,
            data: MjData::new(Box::new(mj_model)),
            bodies,
            joint_qpos,
            joint_dof,
            ground_geom,
            feet,
            tick: 0,
            contacts: [FootContact::default(); 2],
            palms,
            doors,
            targets: scene.targets,
            robot_geoms: scene.robot_geoms,
            touches: Vec::with_capacity(TOUCH_CAPACITY),
            held: [None; 2],
            last_grasp: [None; 2],
        };
        let v0 = DVector::zeros(plant.model.nv());
        plant.reset(q, &v0)?;
        Ok((plant, scene.ids))
    }

    /// The MJCF scene the plant compiled (for inspection in MuJoCo's own tools).
    pub fn mjcf(&self) -> &str {
        &self.mjcf
    }

    /// The settings the plant was built with.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// World pose of MuJoCo body `id`.
    fn mj_body_pose(&self, id: usize) -> Isometry3<f64> {
        body_pose_in(&self.data, id)
    }

    /// World pose of a hand's palm frame (the grasp frame).
    pub fn palm_pose(&self, hand: Side) -> Isometry3<f64> {
        let (body, palm) = self.palms[hand.index()];
        self.body_pose(body) * palm
    }

    /// The closest lever to a hand's palm and its offset (`None` without doors); ties go to
    /// the lower door index.
    pub fn nearest_lever(&self, hand: Side) -> Option<(DoorId, GraspOffset)> {
        let states = (0..self.doors.len()).map(|i| self.state_of(i));
        nearest_lever(
            &self.palm_pose(hand),
            &self.config.grasp.grasp_axis_in_palm,
            states,
        )
    }

    fn close_gripper(&mut self, hand: Side) {
        let nearest = self.nearest_lever(hand);
        let outcome = match nearest {
            Some((door, offset)) if self.config.grasp.accepts(&offset) => {
                let (body, _) = self.palms[hand.index()];
                let hand_pose = self.body_pose(body);
                let lever_pose = self.mj_body_pose(self.doors[door.0].handle_body);
                let rel = hand_pose.inverse() * lever_pose;
                let t = rel.translation.vector;
                let r = rel.rotation.quaternion();
                let weld = self.doors[door.0].welds[hand.index()];
                // The weld's data: anchor in the lever's frame (its origin), the lever's pose
                // in the hand's body frame (MuJoCo quaternion order), torque scale 1.
                // SAFETY: eq_data may change between steps (it is read only by the constraint
                // stage); `weld` is an equality id of this model.
                let eq_data = unsafe { self.data.model_mut().eq_data_mut() };
                eq_data[weld][..11]
                    .copy_from_slice(&[0.0, 0.0, 0.0, t.x, t.y, t.z, r.w, r.i, r.j, r.k, 1.0]);
                self.data.eq_active_mut()[weld] = true;
                self.held[hand.index()] = Some(door);
                GraspOutcome::Attached { door, offset }
            }
            _ => GraspOutcome::Missed { nearest },
        };
        self.last_grasp[hand.index()] = Some(GraspAttempt {
            tick: self.tick,
            outcome,
        });
    }

    fn release(&mut self, hand: Side) {
        if let Some(door) = self.held[hand.index()].take() {
            let weld = self.doors[door.0].welds[hand.index()];
            self.data.eq_active_mut()[weld] = false;
        }
    }

    fn state_of(&self, i: usize) -> DoorState {
        let door = &self.doors[i];
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let leaf = self.mj_body_pose(door.leaf_body);
        let handle = self.mj_body_pose(door.handle_body);
        let joints = [
            qpos[door.hinge_qpos],
            qvel[door.hinge_dof],
            qpos[door.lever_qpos],
            qvel[door.lever_dof],
        ];
        door.geometry.state_at(leaf, handle, joints, door.latched)
    }

    /// The latch after a step (the rule of [`super::door`]).
    fn update_latches(&mut self) {
        for door in &mut self.doors {
            let qpos = self.data.qpos();
            let (opening, turn) = (qpos[door.hinge_qpos], qpos[door.lever_qpos]);
            let latched = if door.latched {
                turn <= door.unlatch_angle_rad
            } else {
                turn <= door.unlatch_angle_rad && opening <= door.geometry.relatch_angle_rad
            };
            if latched != door.latched {
                door.latched = latched;
                self.data.eq_active_mut()[door.latch_eq] = latched;
            }
        }
    }

    fn read_state(&mut self) {
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let rotation =
            UnitQuaternion::new_normalize(Quaternion::new(qpos[3], qpos[4], qpos[5], qpos[6]));
        self.q[0] = qpos[0];
        self.q[1] = qpos[1];
        self.q[2] = qpos[2];
        self.q[3] = rotation.i;
        self.q[4] = rotation.j;
        self.q[5] = rotation.k;
        self.q[6] = rotation.w;
        // MuJoCo's free joint: linear velocity of the body origin in world axes, angular
        // velocity in the body frame.
        let linear = rotation.inverse_transform_vector(&Vector3::new(qvel[0], qvel[1], qvel[2]));
        for i in 0..3 {
            self.v[i] = linear[i];
            self.v[3 + i] = qvel[3 + i];
        }
        for (j, (&a, &d)) in self.joint_qpos.iter().zip(&self.joint_dof).enumerate() {
            self.q[7 + j] = qpos[a];
            self.v[6 + j] = qvel[d];
        }
    }

    /// Per-foot contact wrenches from the contact forces MuJoCo solved in the last step.
    fn read_contacts(&mut self) {
        for (f, foot) in self.feet.iter().enumerate() {
            let sole = self.body_pose(foot.body) * foot.sole_in_body.to_isometry();
            let origin = sole.translation.vector;
            let mut contact = FootContact::default();
            for (i, c) in self.data.contact().iter().enumerate() {
                let (g1, g2) = (c.geom1 as usize, c.geom2 as usize);
                // The contact force is the one geom1 exerts on geom2.
                let sign = if g1 == self.ground_geom && foot.geoms.contains(&g2) {
                    1.0
                } else if g2 == self.ground_geom && foot.geoms.contains(&g1) {
                    -1.0
                } else {
                    continue;
                };
                if c.efc_address < 0 {
                    continue;
                }
                let local = self.data.contact_force(i);
                if local[0] == 0.0 && local[1] == 0.0 && local[2] == 0.0 {
                    continue;
                }
                let axis =
                    |r: usize| Vector3::new(c.frame[3 * r], c.frame[3 * r + 1], c.frame[3 * r + 2]);
                let force = sign * (axis(0) * local[0] + axis(1) * local[1] + axis(2) * local[2]);
                let p = Vector3::new(c.pos[0], c.pos[1], c.pos[2]);
                contact.normal_force += local[0];
                contact.wrench.linear += force;
                contact.wrench.angular += (p - origin).cross(&force);
                contact.active_points += 1;
            }
            self.contacts[f] = contact;
        }
    }

    /// Writes this step's generalized torques and Cartesian wrenches.
    fn apply_forces(&mut self) {
        let qfrc = self.data.qfrc_applied_mut();
        qfrc.fill(0.0);
        for (&dof, &t) in self.joint_dof.iter().zip(self.commands.tau.iter()) {
            qfrc[dof] = t;
        }
        for k in 0..self.bodies.len() {
            let wrench = self.commands.external[k];
            let id = self.bodies[k];
            self.write_wrench(id, wrench.as_ref());
        }
        for i in 0..self.doors.len() {
            let (leaf, lw) = (self.doors[i].leaf_body, self.doors[i].leaf_wrench);
            let (handle, hw) = (self.doors[i].handle_body, self.doors[i].handle_wrench);
            self.write_wrench(leaf, lw.as_ref());
            self.write_wrench(handle, hw.as_ref());
        }
    }

    /// `xfrc_applied` of MuJoCo body `id` from a wrench about the body frame origin (MuJoCo
    /// applies it at the centre of mass).
    fn write_wrench(&mut self, id: usize, wrench: Option<&Force>) {
        let mut out = [0.0; 6];
        if let Some(w) = wrench {
            let origin = Vector3::from(self.data.xpos()[id]);
            let com = Vector3::from(self.data.xipos()[id]);
            let torque = w.angular + (origin - com).cross(&w.linear);
            out = [
                w.linear.x, w.linear.y, w.linear.z, torque.x, torque.y, torque.z,
            ];
        }
        self.data.xfrc_applied_mut()[id] = out;
    }

    /// Punch-target overlap tests at the poses after the step.
    fn detect_touches(&mut self) {
        if self.targets.is_empty() {
            return;
        }
        let MujocoPlant {
            data,
            bodies,
            robot_geoms,
            targets,
            touches,
            tick,
            ..
        } = self;
        let (data, bodies) = (&*data, &*bodies);
        let shapes = robot_geoms.iter().map(|g| RobotShape {
            shape: g.shape.as_ref(),
            pose: pose(&(body_pose_in(data, bodies[g.body]) * g.in_body)),
            body: g.body,
            link: g.link,
        });
        let velocity_at = |body: usize, p: &Point3<f64>| {
            let id = bodies[body];
            // [ω; v] of the body's centre of mass, world axes.
            let twist = data.object_velocity(MjtObjBase::mjOBJ_BODY, id, false);
            let omega = Vector3::new(twist[0], twist[1], twist[2]);
            let v = Vector3::new(twist[3], twist[4], twist[5]);
            v + omega.cross(&(p.coords - Vector3::from(data.xipos()[id])))
        };
        for (i, target) in targets.iter_mut().enumerate() {
            target.detect(shapes.clone(), velocity_at, TargetId(i), *tick, touches);
        }
    }
}

/// World pose of MuJoCo body `id` after the last kinematics.
fn body_pose_in(data: &MjData<Box<MjModel>>, id: usize) -> Isometry3<f64> {
    let p = data.xpos()[id];
    let q = data.xquat()[id];
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3])),
    )
}

impl Plant for MujocoPlant {
    fn model(&self) -> &Model {
        &self.model
    }

    fn dt(&self) -> f64 {
        self.config.dt
    }

    fn tick(&self) -> u64 {
        self.tick
    }

    fn configuration(&self) -> &DVector<f64> {
        &self.q
    }

    fn velocity(&self) -> &DVector<f64> {
        &self.v
    }

    fn body_pose(&self, body: usize) -> Isometry3<f64> {
        self.mj_body_pose(self.bodies[body])
    }

    fn foot_contact(&self, foot: Side) -> FootContact {
        self.contacts[foot.index()]
    }

    fn reset(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), PlantError> {
        check_vector("q", q, self.model.nq())?;
        check_vector("v", v, self.model.nv())?;
        // Back to the compiled scene: doors shut at rest, latches on, welds off, no warm start.
        self.data.reset();
        let rotation = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
        let linear = rotation * Vector3::new(v[0], v[1], v[2]);
        let qr = rotation.quaternion();
        let qpos = self.data.qpos_mut();
        qpos[..7].copy_from_slice(&[q[0], q[1], q[2], qr.w, qr.i, qr.j, qr.k]);
        for (j, &a) in self.joint_qpos.iter().enumerate() {
            qpos[a] = q[7 + j];
        }
        let qvel = self.data.qvel_mut();
        qvel[..6].copy_from_slice(&[linear.x, linear.y, linear.z, v[3], v[4], v[5]]);
        for (j, &d) in self.joint_dof.iter().enumerate() {
            qvel[d] = v[6 + j];
        }
        self.data.forward();
        self.tick = 0;
        self.contacts = [FootContact::default(); 2];
        self.held = [None; 2];
        self.last_grasp = [None; 2];
        for door in &mut self.doors {
            door.latched = true;
            door.leaf_wrench = None;
            door.handle_wrench = None;
        }
        for target in &mut self.targets {
            target.reset();
        }
        self.touches.clear();
        self.read_state();
        Ok(())
    }

    fn set_joint_torques(&mut self, tau: &DVector<f64>) -> Result<(), PlantError> {
        self.commands.set_joint_torques(&self.model, tau)
    }

    fn joint_torques(&self) -> &DVector<f64> {
        &self.commands.tau
    }

    fn set_gripper(&mut self, hand: Side, command: GripperCommand) {
        match self.commands.set_gripper(hand, command) {
            GripperChange::Close => self.close_gripper(hand),
            GripperChange::Release => self.release(hand),
            GripperChange::Unchanged => {}
        }
    }

    fn gripper(&self, hand: Side) -> GripperCommand {
        self.commands.grippers[hand.index()]
    }

    fn set_external_wrench(&mut self, body: usize, wrench: Force) -> Result<(), PlantError> {
        self.commands.set_external_wrench(body, wrench)
    }

    fn clear_external_wrenches(&mut self) {
        self.commands.clear_external_wrenches();
        for door in &mut self.doors {
            door.leaf_wrench = None;
            door.handle_wrench = None;
        }
    }

    fn step(&mut self) {
        self.apply_forces();
        self.data.step();
        // Poses (and, for the target tests, velocities) of the state just integrated.
        self.data.forward_kinematics();
        if !self.targets.is_empty() {
            self.data.com_vel();
        }
        self.tick += 1;
        self.read_state();
        self.read_contacts();
        self.update_latches();
        self.detect_touches();
    }

    fn door_count(&self) -> usize {
        self.doors.len()
    }

    fn door_state(&self, door: DoorId) -> Option<DoorState> {
        (door.0 < self.doors.len()).then(|| self.state_of(door.0))
    }

    fn door_geometry(&self, door: DoorId) -> Option<&DoorGeometry> {
        self.doors.get(door.0).map(|d| &d.geometry)
    }

    fn held_door(&self, hand: Side) -> Option<DoorId> {
        self.held[hand.index()]
    }

    fn last_grasp_attempt(&self, hand: Side) -> Option<GraspAttempt> {
        self.last_grasp[hand.index()]
    }

    fn target_touches(&self) -> &[TargetTouch] {
        &self.touches
    }

    fn set_object_wrench(&mut self, body: ObjectBody, wrench: Force) -> Result<(), PlantError> {
        check_force("object wrench", &wrench)?;
        let (door, leaf) = match body {
            ObjectBody::DoorLeaf(door) => (door, true),
            ObjectBody::DoorHandle(door) => (door, false),
        };
        let count = self.doors.len();
        let door = self.doors.get_mut(door.0).ok_or(PlantError::NoSuchObject {
            what: "door",
            index: door.0,
            count,
        })?;
        if leaf {
            door.leaf_wrench = Some(wrench);
        } else {
            door.handle_wrench = Some(wrench);
        }
        Ok(())
    }

    fn world_boxes_into(&self, out: &mut Vec<WorldBox>) {
        out.clear();
        for (i, door) in self.doors.iter().enumerate() {
            let leaf = self.mj_body_pose(door.leaf_body);
            let half = door.geometry.leaf_half_extents;
            out.push(WorldBox {
                pose: leaf * Isometry3::translation(0.0, 0.0, half.z),
                half_extents: half,
                kind: WorldBoxKind::DoorLeaf(DoorId(i)),
            });
            for (centre, half) in &door.geometry.frame_boxes {
                out.push(WorldBox {
                    pose: door.geometry.door_pose * centre,
                    half_extents: *half,
                    kind: WorldBoxKind::DoorFrame(DoorId(i)),
                });
            }
        }
        for (i, target) in self.targets.iter().enumerate() {
            out.push(WorldBox {
                pose: target.pose,
                half_extents: target.half_extents,
                kind: WorldBoxKind::PunchTarget(TargetId(i)),
            });
        }
    }
}
