//! The rapier backend: a reduced-coordinate multibody built from the [`Model`] (DESIGN §6.3).
//!
//! # Mapping to rapier
//!
//! - Every model body becomes one dynamic rigid body whose frame is the body frame (the URDF
//!   link frame) and whose mass, centre of mass and inertia are the model's (colliders have
//!   zero density, so the model is the only source of mass).
//! - Body 0 (the floating base) is the multibody root; rapier gives it a free joint whose six
//!   generalized velocities are the linear velocity of the base frame origin and the angular
//!   velocity, both in **world** axes. [`RapierPlant`] rotates them into the base frame.
//! - Actuated joint `k − 1` becomes a multibody revolute joint from the parent body to body `k`
//!   with `local_frame1 = placement · R` and `local_frame2 = R`, where `R` maps rapier's joint
//!   axis (local X) onto the model's axis. Then rapier's child-to-parent transform is
//!   `placement · R · Rx(θ) · Rᵀ = placement · Rot(axis, θ)`: rapier's coordinate *is* the
//!   model's joint angle, same sign, same zero.
//! - Joint torque τ enters as the torque pair `+τ a` on the child and `−τ a` on the parent
//!   (`a` the joint axis in world axes); rapier maps link torques to generalized forces through
//!   the body Jacobians, where the pair reduces to exactly τ on that joint.
//! - Joint limits are rapier joint limits (mechanical stops). Armature, viscous damping
//!   (implicit in rapier) and dry friction are the multibody's per-DoF parameters; rapier's
//!   default 0.1 damping on the free joint's angular DoFs is removed (the base is not dragged
//!   by the world).
//! - Colliders are the URDF `<collision>` primitives (box, cylinder, sphere, capsule). They
//!   collide with the environment only (collision groups), never with each other.
//! - The ground is a fixed box whose top face is the plane z = 0.
//! - World objects (see [`crate::sim::world`]): door frames are fixed environment colliders;
//!   door leaves collide with the robot only (not the floor or their frame); levers have no
//!   collider (the door's bodies and joints: [`door`]); a grasp is an impulse `FixedJoint`
//!   between the palm's body and the lever; punch targets are not rapier colliders but parry
//!   shapes tested after each step. Per step, after rapier's: the latch update and the target
//!   overlap tests.
//!
//! The plumbing every plant shares (commands, grippers, grasps, latches, read-outs) is
//! `sim::engine`'s; this file is rapier's side of it: building the multibody, placing it,
//! forces in and state and contacts out.

mod axis;
mod door;
mod groups;

use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::dynamics::{
    FixedJointBuilder, GenericJointBuilder, ImpulseJointHandle, JointAxesMask, JointAxis,
    MassProperties, MultibodyIndex, RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::geometry::{ColliderBuilder, ColliderHandle};
use rapier3d_f64::math::{Matrix as GlamMatrix, Vector as GlamVector};
use rapier3d_f64::pipeline::PhysicsWorld;
use rapier3d_f64::utils::OrthonormalBasis;

use self::axis::x_onto;
use self::door::RapierDoor;
use self::groups::{ENVIRONMENT_GROUPS, ROBOT_GROUPS};
use super::engine::{Engine, Foot, PlantCore, feet, nearest_lever_to_palm, palm_frames};
use super::world::collision::robot_collisions;
use super::world::convert::{glam, isometry, na, pose};
use super::world::door::PlantDoor;
use super::world::target::RobotShape;
use super::{
    DoorId, DoorState, FootContact, GraspOffset, Plant, PlantConfig, PlantError, Side, TargetId,
    WorldObjectId, check_vector,
};
use crate::robot::Model;
use crate::scenario::schema::{Door, PunchTarget, WorldObject};

/// The plant's multibody is created with it and never removed.
const MULTIBODY_EXISTS: &str = "the plant's multibody exists for the plant's lifetime";
/// Half extents of the ground box, m (top face at z = 0).
const GROUND_HALF_EXTENTS: [f64; 3] = [50.0, 50.0, 0.5];

/// A robot collider and its owner, for the target overlap tests.
#[derive(Debug, Clone, Copy)]
struct RobotCollider {
    collider: ColliderHandle,
    /// Model body.
    body: usize,
    /// Model frame of the URDF link.
    link: crate::robot::FrameIndex,
}

/// The humanoid on a rapier multibody over a flat ground (see the module documentation).
pub struct RapierPlant {
    core: PlantCore,
    world: PhysicsWorld,
    /// Rigid body of each model body.
    bodies: Vec<RigidBodyHandle>,
    /// Pose of each rigid body's frame in its model body frame (the root's is at its centre
    /// of mass, the others are identities).
    offsets: Vec<Isometry3<f64>>,
    multibody: MultibodyIndex,
    /// Multibody link index of each model body.
    links: Vec<usize>,
    /// Generalized-velocity index of each joint's DoF in rapier (body k ↦ `dofs[k - 1]`).
    dofs: Vec<usize>,
    /// First of the free joint's six generalized-velocity indices.
    root_dof: usize,
    ground: ColliderHandle,
    /// Per foot: the colliders of its body.
    feet: [Foot<ColliderHandle>; 2],
    /// Per-body torque accumulator for the joint torque pairs (reused every step).
    torque_pairs: Vec<Vector3<f64>>,
    /// Per hand: the model body carrying the palm frame and the palm in that rigid body.
    palms: [(usize, Isometry3<f64>); 2],
    /// Per door of the core: its bodies and joints.
    doors: Vec<RapierDoor>,
    /// Every robot collider with its body and link, in model body order.
    robot_colliders: Vec<RobotCollider>,
    /// Per hand: the grasp joint to the lever of the door the core says it holds.
    grasp_joints: [Option<ImpulseJointHandle>; 2],
}

/// World pose of model body `k` from its rigid body.
fn body_pose(
    world: &PhysicsWorld,
    bodies: &[RigidBodyHandle],
    offsets: &[Isometry3<f64>],
    k: usize,
) -> Isometry3<f64> {
    isometry(world.bodies[bodies[k]].position()) * offsets[k].inverse()
}

impl RapierPlant {
    /// Builds the plant for `model` with the collisions of the same URDF text, the robot at
    /// `q` (at rest). The link names of the URDF must be the model's.
    pub fn new(
        model: Model,
        urdf: &str,
        config: PlantConfig,
        q: &DVector<f64>,
    ) -> Result<RapierPlant, PlantError> {
        config.validate()?;
        check_vector("q", q, model.nq())?;
        let collisions = robot_collisions(&model, urdf)?;

        let mut world = PhysicsWorld::new();
        world.gravity = glam(&model.gravity());
        let params = &mut world.integration_parameters;
        params.dt = config.dt;
        params.num_solver_iterations = config.solver_iterations;
        params.num_internal_pgs_iterations = config.pgs_iterations;

        // Bodies at the pose of the configuration (the multibody re-derives them from its
        // coordinates on `reset`, below).
        let mut data = crate::robot::Data::new(&model);
        crate::robot::forward_kinematics(&model, &mut data, q);
        // Rapier's free joint treats its linear velocity as the root's centre-of-mass velocity
        // but rotates the root about its frame origin, so the root's rapier frame is put at
        // its centre of mass; every other body keeps its own frame.
        let offsets: Vec<Isometry3<f64>> = (0..model.n_bodies())
            .map(|k| match k {
                0 => Isometry3::translation(
                    model.body_inertia(0).com.x,
                    model.body_inertia(0).com.y,
                    model.body_inertia(0).com.z,
                ),
                _ => Isometry3::identity(),
            })
            .collect();
        let mut bodies = Vec::with_capacity(model.n_bodies());
        for (k, offset) in offsets.iter().enumerate() {
            let inertia = model.body_inertia(k);
            let r = &inertia.rotational;
            let mprops = MassProperties::with_inertia_matrix(
                glam(&(offset.inverse() * nalgebra::Point3::from(inertia.com)).coords),
                inertia.mass,
                GlamMatrix::from_cols_array(&[
                    r[(0, 0)],
                    r[(1, 0)],
                    r[(2, 0)],
                    r[(0, 1)],
                    r[(1, 1)],
                    r[(2, 1)],
                    r[(0, 2)],
                    r[(1, 2)],
                    r[(2, 2)],
                ]),
            );
            let body = RigidBodyBuilder::dynamic()
                .pose(pose(&(data.o_m_i[k].to_isometry() * *offset)))
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            bodies.push(world.bodies.insert(body));
        }

        // Collisions, attached to the body that carries each link.
        let mut body_colliders: Vec<Vec<ColliderHandle>> = vec![Vec::new(); model.n_bodies()];
        let mut robot_colliders = Vec::new();
        for c in collisions {
            let collider = ColliderBuilder::new(c.shape)
                .position(pose(
                    &(offsets[c.body].inverse() * c.link_in_body * c.in_link),
                ))
                .density(0.0)
                .friction(config.friction)
                .collision_groups(ROBOT_GROUPS)
                .build();
            let handle =
                world
                    .colliders
                    .insert_with_parent(collider, bodies[c.body], &mut world.bodies);
            body_colliders[c.body].push(handle);
            robot_colliders.push(RobotCollider {
                collider: handle,
                body: c.body,
                link: c.link,
            });
        }

        // Model body order (stable: URDF order within a body) for the target overlap tests.
        robot_colliders.sort_by_key(|c: &RobotCollider| c.body);

        let ground_body = world.bodies.insert(RigidBodyBuilder::fixed().build());
        let [hx, hy, hz] = GROUND_HALF_EXTENTS;
        let ground = world.colliders.insert_with_parent(
            ColliderBuilder::cuboid(hx, hy, hz)
                .translation(GlamVector::new(0.0, 0.0, -hz))
                .friction(config.friction)
                .collision_groups(ENVIRONMENT_GROUPS)
                .build(),
            ground_body,
            &mut world.bodies,
        );

        // The multibody, joints in model order (parents before children).
        for (i, joint) in model.joints().iter().enumerate() {
            let align = x_onto(&joint.axis);
            let placement = joint.placement.to_isometry();
            let mut builder = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(pose(
                    &(offsets[joint.parent_body].inverse() * placement * align),
                ))
                .local_frame2(pose(&Isometry3::from_parts(
                    Translation3::identity(),
                    align,
                )))
                .contacts_enabled(false);
            if joint.lower_limit.is_finite() && joint.upper_limit.is_finite() {
                builder = builder.limits(JointAxis::AngX, [joint.lower_limit, joint.upper_limit]);
            }
            world
                .multibody_joints
                .insert(
                    bodies[joint.parent_body],
                    bodies[i + 1],
                    builder.build(),
                    true,
                )
                .ok_or_else(|| PlantError::InvalidConfig {
                    field: "model",
                    value: joint.name.clone(),
                    expected: "a joint that closes no kinematic loop",
                })?;
        }

        let root_link = world
            .multibody_joints
            .rigid_body_link(bodies[0])
            .copied()
            .ok_or_else(|| PlantError::InvalidConfig {
                field: "model",
                value: model.name().to_string(),
                expected: "at least one actuated joint",
            })?;
        let multibody = root_link.multibody;
        let mut links = Vec::with_capacity(model.n_bodies());
        for &handle in &bodies {
            let link = world
                .multibody_joints
                .rigid_body_link(handle)
                .filter(|l| l.multibody == multibody)
                .ok_or_else(|| PlantError::InvalidConfig {
                    field: "model",
                    value: model.name().to_string(),
                    expected: "a single connected tree",
                })?;
            links.push(link.id);
        }
        let mb = world
            .multibody_joints
            .get_multibody_mut(multibody)
            .expect("the multibody index was just read from the joint set");
        let mut assembly = Vec::with_capacity(links.len());
        for &link in &links {
            let id = mb.link(link).map(|l| l.assembly_id()).ok_or_else(|| {
                PlantError::InvalidConfig {
                    field: "model",
                    value: model.name().to_string(),
                    expected: "every body on the multibody",
                }
            })?;
            assembly.push(id);
        }
        let root_dof = assembly[0];
        let dofs = assembly[1..].to_vec();
        for i in 0..6 {
            // No viscous drag on the free joint (rapier puts 0.1 on its angular DoFs).
            mb.damping_mut()[root_dof + i] = 0.0;
        }
        for &dof in &dofs {
            mb.armature_mut()[dof] = config.armature;
            mb.damping_mut()[dof] = config.joint_damping;
            mb.frictions_mut()[dof] = config.joint_friction;
        }

        let feet = feet(&model, &config, |body| body_colliders[body].clone())?;

        // The palms in their rigid bodies' frames (the root's is at its centre of mass).
        let palms = palm_frames(&model, &config)?
            .map(|(body, palm)| (body, offsets[body].inverse() * palm));

        let nb = model.n_bodies();
        let nv = model.nv();
        let mut plant = RapierPlant {
            torque_pairs: vec![Vector3::zeros(); nb],
            core: PlantCore::new(model, config, q),
            world,
            bodies,
            offsets,
            multibody,
            links,
            dofs,
            root_dof,
            ground,
            feet,
            palms,
            doors: Vec::new(),
            robot_colliders,
            grasp_joints: [None; 2],
        };
        Plant::reset(&mut plant, q, &DVector::zeros(nv))?;
        Ok(plant)
    }

    /// Reads the model and the collisions from one URDF file.
    pub fn from_urdf_file(
        path: impl AsRef<std::path::Path>,
        config: PlantConfig,
        q: Option<&DVector<f64>>,
    ) -> Result<RapierPlant, PlantError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| PlantError::Urdf {
            message: format!("{}: {e}", path.display()),
        })?;
        let model = Model::from_urdf_str(&text).map_err(|e| PlantError::Urdf {
            message: format!("{}: {e}", path.display()),
        })?;
        let q = q.cloned().unwrap_or_else(|| model.neutral_configuration());
        RapierPlant::new(model, &text, config, &q)
    }

    /// The settings the plant was built with.
    pub fn config(&self) -> &PlantConfig {
        &self.core.config
    }

    /// Adds a door (shut, latched, lever at rest) with the plant's [`crate::sim::DoorConfig`].
    pub fn add_door(&mut self, door: &Door) -> Result<DoorId, PlantError> {
        let config = &self.core.config;
        let plant_door = PlantDoor::new(door, &config.door)?;
        let bodies = RapierDoor::build(
            &mut self.world,
            door,
            &plant_door.geometry,
            &config.door,
            config.friction,
        );
        self.core.doors.push(plant_door);
        self.doors.push(bodies);
        Ok(DoorId(self.doors.len() - 1))
    }

    /// Adds a punch target.
    pub fn add_punch_target(&mut self, target: &PunchTarget) -> Result<TargetId, PlantError> {
        self.core.add_target(target)
    }

    /// Adds every object of a scenario, in file order; the ids in the same order.
    pub fn add_scenario_objects(
        &mut self,
        objects: &[WorldObject],
    ) -> Result<Vec<WorldObjectId>, PlantError> {
        objects
            .iter()
            .map(|object| match object {
                WorldObject::Door(door) => self.add_door(door).map(WorldObjectId::Door),
                WorldObject::PunchTarget(target) => self
                    .add_punch_target(target)
                    .map(WorldObjectId::PunchTarget),
            })
            .collect()
    }

    /// World pose of a hand's palm frame (the grasp frame).
    pub fn palm_pose(&self, hand: Side) -> Isometry3<f64> {
        let (body, palm) = self.palms[hand.index()];
        isometry(self.world.bodies[self.bodies[body]].position()) * palm
    }

    /// The closest lever to a hand's palm and its offset (`None` without doors); ties go to
    /// the lower door index.
    pub fn nearest_lever(&self, hand: Side) -> Option<(DoorId, GraspOffset)> {
        nearest_lever_to_palm(self, hand)
    }

    /// Removes a hand's grasp joint, if any.
    fn remove_grasp_joint(&mut self, hand: Side) {
        if let Some(joint) = self.grasp_joints[hand.index()].take() {
            self.world.impulse_joints.remove(joint, true);
        }
    }
}

impl Engine for RapierPlant {
    fn core(&self) -> &PlantCore {
        &self.core
    }

    fn core_mut(&mut self) -> &mut PlantCore {
        &mut self.core
    }

    fn pose_of_body(&self, body: usize) -> Isometry3<f64> {
        body_pose(&self.world, &self.bodies, &self.offsets, body)
    }

    fn pose_of_palm(&self, hand: Side) -> Isometry3<f64> {
        self.palm_pose(hand)
    }

    fn state_of_door(&self, door: usize) -> DoorState {
        self.doors[door].state(&self.world, &self.core.doors[door])
    }

    fn pose_of_leaf(&self, door: usize) -> Isometry3<f64> {
        self.doors[door].leaf_pose(&self.world)
    }

    fn latch_angles(&self, door: usize) -> (f64, f64) {
        self.doors[door].angles(&self.world, &self.core.doors[door].geometry)
    }

    fn set_engine_latch(&mut self, door: usize, latched: bool) {
        self.doors[door].set_latched(&mut self.world, latched);
    }

    fn attach(&mut self, hand: Side, door: DoorId) {
        let (body, palm_in_body) = self.palms[hand.index()];
        let hand_body = self.bodies[body];
        let lever = self.doors[door.0].handle;
        let palm = self.palm_pose(hand);
        let lever_pose = isometry(self.world.bodies[lever].position());
        // Joint frames at the palm on both sides: satisfied as inserted.
        let joint = FixedJointBuilder::new()
            .local_frame1(pose(&palm_in_body))
            .local_frame2(pose(&(lever_pose.inverse() * palm)))
            .contacts_enabled(false);
        let handle = self
            .world
            .impulse_joints
            .insert(hand_body, lever, joint, true);
        self.grasp_joints[hand.index()] = Some(handle);
    }

    fn detach(&mut self, hand: Side, _door: DoorId) {
        self.remove_grasp_joint(hand);
    }

    fn restart_engine(&mut self, q: &DVector<f64>, v: &DVector<f64>) {
        let rotation =
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
        let base = Isometry3::from_parts(Translation3::new(q[0], q[1], q[2]), rotation);
        self.world.bodies[self.bodies[0]].set_position(pose(&(base * self.offsets[0])), true);
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(self.multibody)
            .expect(MULTIBODY_EXISTS);
        for (j, &link) in self.links[1..].iter().enumerate() {
            if let Some(link) = mb.link_mut(link) {
                let current = link.joint.coords()[3];
                link.joint.apply_displacement(&[q[7 + j] - current]);
            }
        }
        let root = self.root_dof;
        let angular = rotation * Vector3::new(v[3], v[4], v[5]);
        // The root's generalized linear velocity is its centre of mass's.
        let linear = rotation * Vector3::new(v[0], v[1], v[2])
            + angular.cross(&(rotation * self.offsets[0].translation.vector));
        let mut velocity = mb.generalized_velocity_mut();
        velocity.fill(0.0);
        for i in 0..3 {
            velocity[root + i] = linear[i];
            velocity[root + 3 + i] = angular[i];
        }
        for (j, &dof) in self.dofs.iter().enumerate() {
            velocity[dof] = v[6 + j];
        }
        mb.forward_kinematics(&self.world.bodies, true);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        // Rigid-body velocities consistent with the generalized ones.
        for k in 0..self.core.model.n_bodies() {
            let j = mb.body_jacobian(self.links[k]);
            let twist = j * mb.generalized_velocity();
            let rb = &mut self.world.bodies[self.bodies[k]];
            rb.set_linvel(GlamVector::new(twist[0], twist[1], twist[2]), true);
            rb.set_angvel(GlamVector::new(twist[3], twist[4], twist[5]), true);
        }
        for hand in Side::BOTH {
            self.remove_grasp_joint(hand);
        }
        for (door, plant_door) in self.doors.iter().zip(&self.core.doors) {
            door.reset(&mut self.world, &plant_door.geometry);
        }
    }

    fn integrate(&mut self) {
        self.apply_forces();
        self.world.step();
    }

    /// Copies rapier's multibody state into `q` and `v` (model conventions).
    fn read_state(&mut self) {
        let mb = &self.world.multibody_joints[self.multibody];
        let base = self.pose_of_body(0);
        let t = base.translation.vector;
        let r = base.rotation;
        self.core.q[0] = t.x;
        self.core.q[1] = t.y;
        self.core.q[2] = t.z;
        self.core.q[3] = r.i;
        self.core.q[4] = r.j;
        self.core.q[5] = r.k;
        self.core.q[6] = r.w;
        let velocity = mb.generalized_velocity();
        let root = self.root_dof;
        let com_velocity = Vector3::new(velocity[root], velocity[root + 1], velocity[root + 2]);
        let angular = Vector3::new(velocity[root + 3], velocity[root + 4], velocity[root + 5]);
        // Base origin velocity from the root's centre-of-mass velocity.
        let com_offset = r * self.offsets[0].translation.vector;
        let linear = com_velocity - angular.cross(&com_offset);
        let linear_base = r.inverse_transform_vector(&linear);
        let angular_base = r.inverse_transform_vector(&angular);
        for i in 0..3 {
            self.core.v[i] = linear_base[i];
            self.core.v[3 + i] = angular_base[i];
        }
        for (j, (&link, &dof)) in self.links[1..].iter().zip(&self.dofs).enumerate() {
            let coordinate = mb.link(link).map(|l| l.joint().coords()[3]).unwrap_or(0.0);
            self.core.q[7 + j] = coordinate;
            self.core.v[6 + j] = velocity[dof];
        }
    }

    /// Per-foot contact wrenches from the solver's contact impulses of the last step.
    fn read_contacts(&mut self) {
        let dt = self.core.config.dt;
        for (foot, out) in self.feet.iter().zip(self.core.contacts.iter_mut()) {
            let sole = body_pose(&self.world, &self.bodies, &self.offsets, foot.body)
                * foot.sole_in_body.to_isometry();
            let origin = sole.translation.vector;
            let mut contact = FootContact::default();
            for &collider in &foot.shapes {
                let Some(pair) = self.world.narrow_phase.contact_pair(collider, self.ground) else {
                    continue;
                };
                // The impulses act on collider 1; flip them when the foot is collider 2.
                let sign = if pair.collider1 == collider {
                    1.0
                } else {
                    -1.0
                };
                let c1_pose = isometry(self.world.colliders[pair.collider1].position());
                contact.normal_force += pair.total_impulse_magnitude() / dt;
                for manifold in pair.solver_manifolds() {
                    // Rapier's force direction on body 1 and its friction basis.
                    let force_dir1 = -manifold.data.normal;
                    let t1 = force_dir1.orthonormal_vector();
                    let t2 = force_dir1.cross(t1);
                    let (n, t1, t2) = (na(force_dir1), na(t1), na(t2));
                    for point in &manifold.points {
                        let impulse = point.data.impulse;
                        let tangent = point.data.tangent_impulse;
                        if impulse == 0.0 && tangent.x == 0.0 && tangent.y == 0.0 {
                            continue;
                        }
                        let f = sign * (n * impulse + t1 * tangent.x + t2 * tangent.y) / dt;
                        let p = c1_pose * nalgebra::Point3::from(na(point.local_p1));
                        contact.add_point_force(&p.coords, &origin, &f);
                    }
                }
            }
            *out = contact;
        }
    }

    fn detect_touches(&mut self) {
        let world = &self.world;
        let shapes = self.robot_colliders.iter().map(|rc| {
            let c = &world.colliders[rc.collider];
            RobotShape {
                shape: c.shape(),
                pose: *c.position(),
                body: rc.body,
                link: rc.link,
            }
        });
        let bodies = &self.bodies;
        let velocity_at = |body: usize, p: &nalgebra::Point3<f64>| {
            na(world.bodies[bodies[body]].velocity_at_point(glam(&p.coords)))
        };
        self.core.record_touches(shapes, velocity_at);
    }
}

impl RapierPlant {
    /// Queues this step's user forces: joint torque pairs and external wrenches.
    fn apply_forces(&mut self) {
        for torque in &mut self.torque_pairs {
            *torque = Vector3::zeros();
        }
        for (j, joint) in self.core.model.joints().iter().enumerate() {
            let child = j + 1;
            let rotation = self.world.bodies[self.bodies[child]].position().rotation;
            let axis = na(rotation * glam(&joint.axis));
            let torque = axis * self.core.commands.tau[j];
            self.torque_pairs[child] += torque;
            self.torque_pairs[joint.parent_body] -= torque;
        }
        for (k, &handle) in self.bodies.iter().enumerate() {
            let body_pose = body_pose(&self.world, &self.bodies, &self.offsets, k);
            let rb = &mut self.world.bodies[handle];
            // User forces persist across rapier steps: start from zero every step.
            rb.reset_forces(false);
            rb.reset_torques(false);
            let mut torque = self.torque_pairs[k];
            if let Some(wrench) = &self.core.commands.external[k] {
                // Moment about the body origin → about the centre of mass, where rapier
                // applies the force.
                let com = body_pose * nalgebra::Point3::from(self.core.model.body_inertia(k).com);
                let origin = body_pose.translation.vector;
                torque += wrench.angular + (origin - com.coords).cross(&wrench.linear);
                rb.add_force(glam(&wrench.linear), false);
            }
            rb.add_torque(glam(&torque), false);
        }
        for (door, plant_door) in self.doors.iter().zip(&self.core.doors) {
            door.apply_wrenches(&mut self.world, plant_door);
        }
    }
}
