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
//!   retract and re-engage rule as on rapier ([`crate::sim::world::door`]).
//! - A grasp is a weld equality between the palm's body and the lever, one per hand and door,
//!   inactive until the gripper closes within tolerance; its relative pose is written into
//!   the model at that moment, so the weld holds the pose it was closed at.
//! - Punch targets are contact-free boxes in the scene (`target{i}`), and sensor volumes
//!   tested with parry against the robot's collision primitives after each step, exactly as
//!   on rapier ([`crate::sim::world::target`]).
//!
//! The scene is written by [`mjcf`]; the plumbing every plant shares (commands, grippers,
//! grasps, latches, read-outs) is `sim::engine`'s, so this file holds only MuJoCo's side:
//! compiling the scene, finding its ids, forces in and state, contacts and welds.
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

mod mjcf;

use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase, MjtWarning};
use nalgebra::{DVector, Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use self::mjcf::{RobotGeom, write_scene};
use super::engine::{Engine, Foot, PlantCore, feet, nearest_lever_to_palm, palm_frames};
use super::world::convert::pose;
use super::world::target::RobotShape;
use super::{
    DoorId, DoorState, FootContact, GraspOffset, Plant, PlantConfig, PlantError, Side,
    WorldObjectId, check_vector,
};
use crate::robot::{Force, Model};
use crate::scenario::schema::WorldObject;

/// The MuJoCo version mujoco-rs 7.0.0 binds, as `mj_version()` reports it (3.17.0).
const MUJOCO_VERSION: i32 = 3_017_000;
/// What to run when the library is missing or another version.
const FETCH: &str = "run scripts/fetch-mujoco.sh and rebuild";

/// One door's MuJoCo ids (its latch state and wrenches are the plant's `PlantDoor`).
struct MjDoor {
    leaf_body: usize,
    handle_body: usize,
    hinge_qpos: usize,
    hinge_dof: usize,
    lever_qpos: usize,
    lever_dof: usize,
    latch_eq: usize,
    /// Weld equality per hand (left, right) to this door's lever.
    welds: [usize; 2],
}

/// The humanoid and the scenario's world in MuJoCo (see the module documentation).
pub struct MujocoPlant {
    core: PlantCore,
    mjcf: String,
    data: MjData<Box<MjModel>>,
    /// MuJoCo body id of each model body.
    bodies: Vec<usize>,
    /// `qpos` and `qvel` addresses of each model joint.
    joint_qpos: Vec<usize>,
    joint_dof: Vec<usize>,
    ground_geom: usize,
    /// Per foot: the MuJoCo geom ids of its body.
    feet: [Foot<usize>; 2],
    /// Per hand: the model body carrying the palm frame and the palm in that body.
    palms: [(usize, Isometry3<f64>); 2],
    /// Per door of the core: its MuJoCo ids.
    doors: Vec<MjDoor>,
    robot_geoms: Vec<RobotGeom>,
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

        let feet = feet(&model, &config, |body| {
            mj_model
                .geom_bodyid()
                .iter()
                .enumerate()
                .filter(|&(_, &b)| b as usize == bodies[body])
                .map(|(g, _)| g)
                .collect()
        })?;

        let mut doors = Vec::with_capacity(scene.doors.len());
        for d in 0..scene.doors.len() {
            let hinge = id(MjtObjBase::mjOBJ_JOINT, &format!("door{d}_hinge"))?;
            let lever = id(MjtObjBase::mjOBJ_JOINT, &format!("door{d}_lever"))?;
            doors.push(MjDoor {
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
            });
        }

        let nv = model.nv();
        let mut core = PlantCore::new(model, config, q);
        core.doors = scene.doors;
        core.targets = scene.targets;
        let mut plant = MujocoPlant {
            core,
            mjcf: scene.xml,
            data: MjData::new(Box::new(mj_model)),
            bodies,
            joint_qpos,
            joint_dof,
            ground_geom,
            feet,
            palms,
            doors,
            robot_geoms: scene.robot_geoms,
        };
        Plant::reset(&mut plant, q, &DVector::zeros(nv))?;
        Ok((plant, scene.ids))
    }

    /// The MJCF scene the plant compiled (for inspection in MuJoCo's own tools).
    pub fn mjcf(&self) -> &str {
        &self.mjcf
    }

    /// The settings the plant was built with.
    pub fn config(&self) -> &PlantConfig {
        &self.core.config
    }

    /// World pose of MuJoCo body `id`.
    fn mj_body_pose(&self, id: usize) -> Isometry3<f64> {
        body_pose_in(&self.data, id)
    }

    /// World pose of a hand's palm frame (the grasp frame).
    pub fn palm_pose(&self, hand: Side) -> Isometry3<f64> {
        let (body, palm) = self.palms[hand.index()];
        self.pose_of_body(body) * palm
    }

    /// The closest lever to a hand's palm and its offset (`None` without doors); ties go to
    /// the lower door index.
    pub fn nearest_lever(&self, hand: Side) -> Option<(DoorId, GraspOffset)> {
        nearest_lever_to_palm(self, hand)
    }

    /// Writes this step's generalized torques and Cartesian wrenches.
    fn apply_forces(&mut self) {
        let qfrc = self.data.qfrc_applied_mut();
        qfrc.fill(0.0);
        for (&dof, &t) in self.joint_dof.iter().zip(self.core.commands.tau.iter()) {
            qfrc[dof] = t;
        }
        for k in 0..self.bodies.len() {
            let wrench = self.core.commands.external[k];
            let id = self.bodies[k];
            self.write_wrench(id, wrench.as_ref());
        }
        for i in 0..self.doors.len() {
            let (leaf, lw) = (self.doors[i].leaf_body, self.core.doors[i].leaf_wrench);
            let (handle, hw) = (self.doors[i].handle_body, self.core.doors[i].handle_wrench);
            self.write_wrench(leaf, lw.as_ref());
            self.write_wrench(handle, hw.as_ref());
        }
    }
}

impl Engine for MujocoPlant {
    fn core(&self) -> &PlantCore {
        &self.core
    }

    fn core_mut(&mut self) -> &mut PlantCore {
        &mut self.core
    }

    fn pose_of_body(&self, body: usize) -> Isometry3<f64> {
        self.mj_body_pose(self.bodies[body])
    }

    fn pose_of_palm(&self, hand: Side) -> Isometry3<f64> {
        self.palm_pose(hand)
    }

    fn state_of_door(&self, door: usize) -> DoorState {
        let (ids, plant_door) = (&self.doors[door], &self.core.doors[door]);
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let leaf = self.mj_body_pose(ids.leaf_body);
        let handle = self.mj_body_pose(ids.handle_body);
        let joints = [
            qpos[ids.hinge_qpos],
            qvel[ids.hinge_dof],
            qpos[ids.lever_qpos],
            qvel[ids.lever_dof],
        ];
        plant_door
            .geometry
            .state_at(leaf, handle, joints, plant_door.latched)
    }

    fn pose_of_leaf(&self, door: usize) -> Isometry3<f64> {
        self.mj_body_pose(self.doors[door].leaf_body)
    }

    fn latch_angles(&self, door: usize) -> (f64, f64) {
        let qpos = self.data.qpos();
        let ids = &self.doors[door];
        (qpos[ids.hinge_qpos], qpos[ids.lever_qpos])
    }

    fn set_engine_latch(&mut self, door: usize, latched: bool) {
        self.data.eq_active_mut()[self.doors[door].latch_eq] = latched;
    }

    fn attach(&mut self, hand: Side, door: DoorId) {
        let (body, _) = self.palms[hand.index()];
        let hand_pose = self.pose_of_body(body);
        let lever_pose = self.mj_body_pose(self.doors[door.0].handle_body);
        let rel = hand_pose.inverse() * lever_pose;
        let t = rel.translation.vector;
        let r = rel.rotation.quaternion();
        let weld = self.doors[door.0].welds[hand.index()];
        // The weld's data: anchor in the lever's frame (its origin), the lever's pose in the
        // hand's body frame (MuJoCo quaternion order), torque scale 1.
        // SAFETY: eq_data may change between steps (it is read only by the constraint stage);
        // `weld` is an equality id of this model.
        let eq_data = unsafe { self.data.model_mut().eq_data_mut() };
        eq_data[weld][..11]
            .copy_from_slice(&[0.0, 0.0, 0.0, t.x, t.y, t.z, r.w, r.i, r.j, r.k, 1.0]);
        self.data.eq_active_mut()[weld] = true;
    }

    fn detach(&mut self, hand: Side, door: DoorId) {
        let weld = self.doors[door.0].welds[hand.index()];
        self.data.eq_active_mut()[weld] = false;
    }

    fn restart_engine(&mut self, q: &DVector<f64>, v: &DVector<f64>) {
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
    }

    fn integrate(&mut self) {
        self.apply_forces();
        self.data.step();
        // Poses (and, for the target tests, velocities) of the state just integrated.
        self.data.forward_kinematics();
        if !self.core.targets.is_empty() {
            self.data.com_vel();
        }
    }

    fn read_state(&mut self) {
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let (q, v) = (&mut self.core.q, &mut self.core.v);
        let rotation =
            UnitQuaternion::new_normalize(Quaternion::new(qpos[3], qpos[4], qpos[5], qpos[6]));
        q[0] = qpos[0];
        q[1] = qpos[1];
        q[2] = qpos[2];
        q[3] = rotation.i;
        q[4] = rotation.j;
        q[5] = rotation.k;
        q[6] = rotation.w;
        // MuJoCo's free joint: linear velocity of the body origin in world axes, angular
        // velocity in the body frame.
        let linear = rotation.inverse_transform_vector(&Vector3::new(qvel[0], qvel[1], qvel[2]));
        for i in 0..3 {
            v[i] = linear[i];
            v[3 + i] = qvel[3 + i];
        }
        for (j, (&a, &d)) in self.joint_qpos.iter().zip(&self.joint_dof).enumerate() {
            q[7 + j] = qpos[a];
            v[6 + j] = qvel[d];
        }
    }

    /// Per-foot contact wrenches from the contact forces MuJoCo solved in the last step.
    fn read_contacts(&mut self) {
        for (f, foot) in self.feet.iter().enumerate() {
            let sole = self.pose_of_body(foot.body) * foot.sole_in_body.to_isometry();
            let origin = sole.translation.vector;
            let mut contact = FootContact::default();
            for (i, c) in self.data.contact().iter().enumerate() {
                let (g1, g2) = (c.geom1 as usize, c.geom2 as usize);
                // The contact force is the one geom1 exerts on geom2.
                let sign = if g1 == self.ground_geom && foot.shapes.contains(&g2) {
                    1.0
                } else if g2 == self.ground_geom && foot.shapes.contains(&g1) {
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
                contact.add_point_force(&p, &origin, &force);
            }
            self.core.contacts[f] = contact;
        }
    }

    /// Punch-target overlap tests at the poses after the step.
    fn detect_touches(&mut self) {
        if self.core.targets.is_empty() {
            return;
        }
        let MujocoPlant {
            core,
            data,
            bodies,
            robot_geoms,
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
        core.record_touches(shapes, velocity_at);
    }

    /// MuJoCo resets `qpos`, `qvel` and `qacc` to the model's defaults, with a warning, when
    /// one of them turns non-finite or beyond its `mjMAXVAL` (1e10): the state read back would
    /// look sane while the trial's motion is lost.
    fn engine_reset(&self) -> Option<String> {
        let warnings = self.data.warning();
        [
            (MjtWarning::mjWARN_BADQPOS, "qpos"),
            (MjtWarning::mjWARN_BADQVEL, "qvel"),
            (MjtWarning::mjWARN_BADQACC, "qacc"),
        ]
        .into_iter()
        .map(|(w, what)| (w as usize, what))
        .find(|&(w, _)| warnings[w].number > 0)
        .map(|(w, what)| {
            format!(
                "MuJoCo reset its state after a bad {what} (warning {w}, {} times)",
                warnings[w].number
            )
        })
    }
}

impl MujocoPlant {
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
