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
//! - World objects (see [`super::door`], [`super::grasp`], [`super::target`]): door frames are
//!   fixed environment colliders; door leaves collide with the robot only (not the floor or
//!   their frame); levers have no collider; a grasp is an impulse `FixedJoint` between the
//!   palm's body and the lever; punch targets are not rapier colliders but parry shapes tested
//!   after each step. Per step, after rapier's: the latch update and the target overlap tests.

use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::dynamics::{
    FixedJointBuilder, GenericJointBuilder, ImpulseJointHandle, JointAxesMask, JointAxis,
    MassProperties, MultibodyIndex, RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::geometry::{
    ColliderBuilder, ColliderHandle, Group, InteractionGroups, InteractionTestMode, SharedShape,
};
use rapier3d_f64::math::{Matrix as GlamMatrix, Pose, Vector as GlamVector};
use rapier3d_f64::pipeline::PhysicsWorld;
use rapier3d_f64::utils::OrthonormalBasis;

use super::door::DoorBodies;
use super::shared::{Commands, GripperChange, foot_frames, nearest_lever, palm_frames};
use super::target::{RobotShape, TargetBody};
use super::{
    DoorGeometry, DoorId, DoorState, FootContact, GraspAttempt, GraspOffset, GraspOutcome,
    GripperCommand, ObjectBody, Plant, PlantConfig, PlantError, Side, TargetId, TargetTouch,
    WorldBox, WorldBoxKind, WorldObjectId, check_force, check_vector,
};
use crate::robot::{Force, FrameKind, Model, Se3};
use crate::scenario::schema::{Door, PunchTarget, WorldObject};

/// Robot colliders: members of group 1, colliding with group 2 (the environment) only.
const ROBOT_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
/// Environment colliders: members of group 2, colliding with everything.
pub(super) const ENVIRONMENT_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::ALL, InteractionTestMode::And);
/// Moving parts of the world (door leaves): environment for the robot, but touching only the
/// robot (not the floor or the door frame they would rub on).
pub(super) const DOOR_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
/// The plant's multibody is created with it and never removed.
const MULTIBODY_EXISTS: &str = "the plant's multibody exists for the plant's lifetime";
/// Half extents of the ground box, m (top face at z = 0).
const GROUND_HALF_EXTENTS: [f64; 3] = [50.0, 50.0, 0.5];
/// Target touches kept without reallocating (a study trial has a handful).
const TOUCH_CAPACITY: usize = 256;

/// What the plant needs to know about one foot.
#[derive(Debug, Clone)]
struct FootSetup {
    /// Colliders of the foot's body.
    colliders: Vec<ColliderHandle>,
    /// Model body carrying the foot.
    body: usize,
    /// Sole frame placement in that body.
    sole_in_body: Se3,
}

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
    model: Model,
    config: PlantConfig,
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
    feet: [FootSetup; 2],
    tick: u64,
    q: DVector<f64>,
    v: DVector<f64>,
    commands: Commands,
    /// Per-body torque accumulator for the joint torque pairs (reused every step).
    torque_pairs: Vec<Vector3<f64>>,
    contacts: [FootContact; 2],
    /// Per hand: the model body carrying the palm frame and the palm in that rigid body.
    palms: [(usize, Isometry3<f64>); 2],
    doors: Vec<DoorBodies>,
    targets: Vec<TargetBody>,
    /// Every robot collider with its body and link, in model body order.
    robot_colliders: Vec<RobotCollider>,
    /// Every target touch since the last reset, in order.
    touches: Vec<TargetTouch>,
    /// Per hand: the door whose lever it holds and the grasp joint.
    held: [Option<(DoorId, ImpulseJointHandle)>; 2],
    last_grasp: [Option<GraspAttempt>; 2],
}

pub(super) fn glam(v: &Vector3<f64>) -> GlamVector {
    GlamVector::new(v.x, v.y, v.z)
}

pub(super) fn na(v: GlamVector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub(super) fn pose(iso: &Isometry3<f64>) -> Pose {
    (*iso).into()
}

pub(super) fn isometry(pose: &Pose) -> Isometry3<f64> {
    (*pose).into()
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

/// The rotation taking the X axis to `axis` (unit).
fn x_to_axis(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        // `axis` = −X: any half turn about an axis orthogonal to X.
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

/// One collider shape and its pose in the link frame from a URDF `<collision>`.
pub(super) fn collision_shape(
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
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| PlantError::Urdf {
            message: e.to_string(),
        })?;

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
        for link in &robot.links {
            if link.collision.is_empty() {
                continue;
            }
            let frame = model
                .frame_index_of_kind(&link.name, FrameKind::Link)
                .ok_or_else(|| PlantError::NoSuchLink {
                    name: link.name.clone(),
                    purpose: "URDF link with a <collision>",
                })?;
            let link_frame = frame;
            let frame = &model.frames()[frame];
            let link_in_body = frame.placement.to_isometry();
            for collision in &link.collision {
                let (shape, in_link) = collision_shape(&link.name, collision)?;
                let collider = ColliderBuilder::new(shape)
                    .position(pose(
                        &(offsets[frame.body].inverse() * link_in_body * in_link),
                    ))
                    .density(0.0)
                    .friction(config.friction)
                    .collision_groups(ROBOT_GROUPS)
                    .build();
                let handle = world.colliders.insert_with_parent(
                    collider,
                    bodies[frame.body],
                    &mut world.bodies,
                );
                body_colliders[frame.body].push(handle);
                robot_colliders.push(RobotCollider {
                    collider: handle,
                    body: frame.body,
                    link: link_frame,
                });
            }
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
            let align = x_to_axis(&joint.axis);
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

        let mut feet = Vec::with_capacity(2);
        for (foot, link) in foot_frames(&model, &config)?.iter().zip(&config.foot_links) {
            if body_colliders[foot.body].is_empty() {
                return Err(PlantError::NoSuchLink {
                    name: link.clone(),
                    purpose: "foot link with a <collision>",
                });
            }
            feet.push(FootSetup {
                colliders: body_colliders[foot.body].clone(),
                body: foot.body,
                sole_in_body: foot.sole_in_body,
            });
        }
        let feet: [FootSetup; 2] = feet.try_into().map_err(|_| PlantError::InvalidConfig {
            field: "foot_links",
            value: format!("{:?}", config.foot_links),
            expected: "two feet",
        })?;

        // The palms in their rigid bodies' frames (the root's is at its centre of mass).
        let palms = palm_frames(&model, &config)?
            .map(|(body, palm)| (body, offsets[body].inverse() * palm));

        let nb = model.n_bodies();
        let mut plant = RapierPlant {
            q: q.clone(),
            v: DVector::zeros(model.nv()),
            commands: Commands::new(&model),
            torque_pairs: vec![Vector3::zeros(); nb],
            model,
            config,
            world,
            bodies,
            offsets,
            multibody,
            links,
            dofs,
            root_dof,
            ground,
            feet,
            tick: 0,
            contacts: [FootContact::default(); 2],
            palms,
            doors: Vec::new(),
            targets: Vec::new(),
            touches: Vec::with_capacity(TOUCH_CAPACITY),
            robot_colliders,
            held: [None; 2],
            last_grasp: [None; 2],
        };
        let v0 = DVector::zeros(plant.model.nv());
        plant.reset(q, &v0)?;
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
        &self.config
    }

    /// Adds a door (shut, latched, lever at rest) with the plant's [`super::DoorConfig`].
    pub fn add_door(&mut self, door: &Door) -> Result<DoorId, PlantError> {
        let bodies = DoorBodies::build(
            &mut self.world,
            door,
            &self.config.door,
            self.config.friction,
        )?;
        self.doors.push(bodies);
        Ok(DoorId(self.doors.len() - 1))
    }

    /// Adds a punch target.
    pub fn add_punch_target(&mut self, target: &PunchTarget) -> Result<TargetId, PlantError> {
        let body = TargetBody::build(target, self.model.n_bodies())?;
        self.targets.push(body);
        Ok(TargetId(self.targets.len() - 1))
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
        let states = self.doors.iter().map(|d| d.state(&self.world));
        nearest_lever(
            &self.palm_pose(hand),
            &self.config.grasp.grasp_axis_in_palm,
            states,
        )
    }

    /// Closes a hand: attaches it to the nearest lever when within tolerance.
    fn close_gripper(&mut self, hand: Side) {
        let nearest = self.nearest_lever(hand);
        let outcome = match nearest {
            Some((door, offset)) if self.config.grasp.accepts(&offset) => {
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
                self.held[hand.index()] = Some((door, handle));
                GraspOutcome::Attached { door, offset }
            }
            _ => GraspOutcome::Missed { nearest },
        };
        self.last_grasp[hand.index()] = Some(GraspAttempt {
            tick: self.tick,
            outcome,
        });
    }

    /// Opens a hand: removes its grasp joint, if any.
    fn release(&mut self, hand: Side) {
        if let Some((_, joint)) = self.held[hand.index()].take() {
            self.world.impulse_joints.remove(joint, true);
        }
    }

    /// Copies rapier's multibody state into `q` and `v` (model conventions).
    fn read_state(&mut self) {
        let mb = &self.world.multibody_joints[self.multibody];
        let base = self.body_pose(0);
        let t = base.translation.vector;
        let r = base.rotation;
        self.q[0] = t.x;
        self.q[1] = t.y;
        self.q[2] = t.z;
        self.q[3] = r.i;
        self.q[4] = r.j;
        self.q[5] = r.k;
        self.q[6] = r.w;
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
            self.v[i] = linear_base[i];
            self.v[3 + i] = angular_base[i];
        }
        for (j, (&link, &dof)) in self.links[1..].iter().zip(&self.dofs).enumerate() {
            let coordinate = mb.link(link).map(|l| l.joint().coords()[3]).unwrap_or(0.0);
            self.q[7 + j] = coordinate;
            self.v[6 + j] = velocity[dof];
        }
    }

    /// Per-foot contact wrenches from the solver's contact impulses of the last step.
    fn read_contacts(&mut self) {
        let dt = self.config.dt;
        for (foot, out) in self.feet.iter().zip(self.contacts.iter_mut()) {
            let sole = body_pose(&self.world, &self.bodies, &self.offsets, foot.body)
                * foot.sole_in_body.to_isometry();
            let origin = sole.translation.vector;
            let mut contact = FootContact::default();
            for &collider in &foot.colliders {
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
                        contact.wrench.linear += f;
                        contact.wrench.angular += (p.coords - origin).cross(&f);
                        contact.active_points += 1;
                    }
                }
            }
            *out = contact;
        }
    }

    /// Queues this step's user forces: joint torque pairs and external wrenches.
    fn apply_forces(&mut self) {
        for torque in &mut self.torque_pairs {
            *torque = Vector3::zeros();
        }
        for (j, joint) in self.model.joints().iter().enumerate() {
            let child = j + 1;
            let rotation = self.world.bodies[self.bodies[child]].position().rotation;
            let axis = na(rotation * glam(&joint.axis));
            let torque = axis * self.commands.tau[j];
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
            if let Some(wrench) = &self.commands.external[k] {
                // Moment about the body origin → about the centre of mass, where rapier
                // applies the force.
                let com = body_pose * nalgebra::Point3::from(self.model.body_inertia(k).com);
                let origin = body_pose.translation.vector;
                torque += wrench.angular + (origin - com.coords).cross(&wrench.linear);
                rb.add_force(glam(&wrench.linear), false);
            }
            rb.add_torque(glam(&torque), false);
        }
        for door in &self.doors {
            door.apply_wrenches(&mut self.world);
        }
    }
}

impl Plant for RapierPlant {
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
        body_pose(&self.world, &self.bodies, &self.offsets, body)
    }

    fn foot_contact(&self, foot: Side) -> FootContact {
        self.contacts[foot.index()]
    }

    fn reset(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), PlantError> {
        check_vector("q", q, self.model.nq())?;
        check_vector("v", v, self.model.nv())?;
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
        for k in 0..self.model.n_bodies() {
            let j = mb.body_jacobian(self.links[k]);
            let twist = j * mb.generalized_velocity();
            let rb = &mut self.world.bodies[self.bodies[k]];
            rb.set_linvel(GlamVector::new(twist[0], twist[1], twist[2]), true);
            rb.set_angvel(GlamVector::new(twist[3], twist[4], twist[5]), true);
        }
        self.tick = 0;
        self.contacts = [FootContact::default(); 2];
        for hand in Side::BOTH {
            self.release(hand);
        }
        self.last_grasp = [None; 2];
        for door in &mut self.doors {
            door.reset(&mut self.world);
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
        self.world.step();
        self.tick += 1;
        self.read_state();
        self.read_contacts();
        for door in &mut self.doors {
            door.update_latch(&mut self.world);
        }
        for (i, target) in self.targets.iter_mut().enumerate() {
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
            target.detect(
                shapes,
                velocity_at,
                TargetId(i),
                self.tick,
                &mut self.touches,
            );
        }
    }

    fn door_count(&self) -> usize {
        self.doors.len()
    }

    fn door_state(&self, door: DoorId) -> Option<DoorState> {
        self.doors.get(door.0).map(|d| d.state(&self.world))
    }

    fn door_geometry(&self, door: DoorId) -> Option<&DoorGeometry> {
        self.doors.get(door.0).map(|d| &d.geometry)
    }

    fn held_door(&self, hand: Side) -> Option<DoorId> {
        self.held[hand.index()].map(|(door, _)| door)
    }

    fn last_grasp_attempt(&self, hand: Side) -> Option<GraspAttempt> {
        self.last_grasp[hand.index()]
    }

    fn target_touches(&self) -> &[TargetTouch] {
        &self.touches
    }

    fn set_object_wrench(&mut self, body: ObjectBody, wrench: Force) -> Result<(), PlantError> {
        check_force("object wrench", &wrench)?;
        let (door, slot) = match body {
            ObjectBody::DoorLeaf(door) => (door, 0),
            ObjectBody::DoorHandle(door) => (door, 1),
        };
        let count = self.doors.len();
        let door = self.doors.get_mut(door.0).ok_or(PlantError::NoSuchObject {
            what: "door",
            index: door.0,
            count,
        })?;
        if slot == 0 {
            door.leaf_wrench = Some(wrench);
        } else {
            door.handle_wrench = Some(wrench);
        }
        Ok(())
    }

    fn world_boxes_into(&self, out: &mut Vec<WorldBox>) {
        out.clear();
        for (i, door) in self.doors.iter().enumerate() {
            door.boxes(&self.world, DoorId(i), out);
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
