//! The [`Plant`] written once for both physics engines. What every backend holds the same way
//! lives in [`PlantCore`]: the model and settings, the measured state, the held [`Commands`],
//! the foot contacts, the doors' latches and wrenches, the targets and their touches, the
//! grasps. What only an engine can do (place and step the bodies, read its state and contacts,
//! attach a hand to a lever, latch a door) is the [`Engine`] trait, and
//! `impl<E: Engine> Plant for E` joins the two. The lookups both engines make while building
//! (the feet and palms the settings name) are here too.
//!
//! Invariant: every rule a trial depends on (command checks and saturation, gripper
//! transitions, the grasp test, the latch rule, the order of a step's read-outs, what a reset
//! forgets) is written here once, so the engines differ only in their physics.

use nalgebra::{DVector, Isometry3, Point3, Vector3};

use super::world::door::{DoorGeometry, DoorState, PlantDoor};
use super::world::grasp::{GraspAttempt, GraspOffset, GraspOutcome, nearest_lever};
use super::world::target::{RobotShape, TargetBody, TargetTouch};
use super::world::{DoorId, TargetId, WorldBox};
use super::{
    FootContact, GripperCommand, ObjectBody, Plant, PlantConfig, PlantError, Side, check_force,
    check_vector,
};
use crate::robot::{Force, FrameKind, Model, Se3};
use crate::scenario::schema::PunchTarget;

/// Target touches kept without reallocating (a study trial has a handful).
const TOUCH_CAPACITY: usize = 256;

/// A foot: the model body of its link, the sole frame on that body, and the engine's collision
/// elements on that body whose contacts are the foot's (rapier colliders, MuJoCo geoms).
#[derive(Debug, Clone)]
pub(super) struct Foot<C> {
    pub shapes: Vec<C>,
    pub body: usize,
    pub sole_in_body: Se3,
}

/// The feet of `config.foot_links` with their `config.sole_frames`; `shapes_of(body)` lists the
/// engine's collision elements on a model body, of which a foot needs at least one.
pub(super) fn feet<C>(
    model: &Model,
    config: &PlantConfig,
    mut shapes_of: impl FnMut(usize) -> Vec<C>,
) -> Result<[Foot<C>; 2], PlantError> {
    let foot_body = |link: &String, sole: &String| {
        let body = model
            .frame_index_of_kind(link, FrameKind::Link)
            .map(|f| model.frames()[f].body)
            .ok_or_else(|| PlantError::NoSuchLink {
                name: link.clone(),
                purpose: "foot link",
            })?;
        let sole_frame = model
            .frame_index(sole)
            .map(|f| &model.frames()[f])
            .filter(|f| f.body == body)
            .ok_or_else(|| PlantError::NoSuchLink {
                name: sole.clone(),
                purpose: "sole frame on the foot's body",
            })?;
        Ok((body, sole_frame.placement))
    };
    let [left, right] = [0, 1].map(|i| foot_body(&config.foot_links[i], &config.sole_frames[i]));
    let (left, right) = (left?, right?);
    let mut foot = |(body, sole_in_body): (usize, Se3), link: &String| {
        let shapes = shapes_of(body);
        if shapes.is_empty() {
            return Err(PlantError::NoSuchLink {
                name: link.clone(),
                purpose: "foot link with a <collision>",
            });
        }
        Ok(Foot {
            shapes,
            body,
            sole_in_body,
        })
    };
    Ok([
        foot(left, &config.foot_links[0])?,
        foot(right, &config.foot_links[1])?,
    ])
}

/// Per hand, the model body carrying its palm frame and the palm in that body's frame.
pub(super) fn palm_frames(
    model: &Model,
    config: &PlantConfig,
) -> Result<[(usize, Isometry3<f64>); 2], PlantError> {
    let palm = |name: &String| {
        let frame = model
            .frame_index(name)
            .map(|f| &model.frames()[f])
            .ok_or_else(|| PlantError::NoSuchLink {
                name: name.clone(),
                purpose: "palm frame of a gripper",
            })?;
        Ok((frame.body, frame.placement.to_isometry()))
    };
    let [left, right] = [0, 1].map(|i| palm(&config.grasp.palm_frames[i]));
    Ok([left?, right?])
}

/// What a gripper command asks of the backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum GripperChange {
    /// Open → closed: try to grasp.
    Close,
    /// Closed → open: release.
    Release,
    /// The command it already had.
    Unchanged,
}

/// The commands a plant holds until replaced (zero-order hold).
#[derive(Debug, Clone)]
pub(super) struct Commands {
    /// Joint torques after saturation.
    pub tau: DVector<f64>,
    /// External wrenches per model body (world axes, about the body origin).
    pub external: Vec<Option<Force>>,
    pub grippers: [GripperCommand; 2],
}

impl Commands {
    pub fn new(model: &Model) -> Commands {
        Commands {
            tau: DVector::zeros(model.n_joints()),
            external: vec![None; model.n_bodies()],
            grippers: [GripperCommand::Open; 2],
        }
    }

    /// [`Plant::set_joint_torques`]: checked, then saturated at the effort limits.
    pub fn set_joint_torques(
        &mut self,
        model: &Model,
        tau: &DVector<f64>,
    ) -> Result<(), PlantError> {
        check_vector("joint torques", tau, model.n_joints())?;
        for ((out, &t), joint) in self.tau.iter_mut().zip(tau.iter()).zip(model.joints()) {
            *out = t.clamp(-joint.effort_limit, joint.effort_limit);
        }
        Ok(())
    }

    /// [`Plant::set_external_wrench`].
    pub fn set_external_wrench(&mut self, body: usize, wrench: Force) -> Result<(), PlantError> {
        let n_bodies = self.external.len();
        if body >= n_bodies {
            return Err(PlantError::NoSuchBody { body, n_bodies });
        }
        check_force("external wrench", &wrench)?;
        self.external[body] = Some(wrench);
        Ok(())
    }

    pub fn clear_external_wrenches(&mut self) {
        for w in &mut self.external {
            *w = None;
        }
    }

    /// Records a gripper command and says what the change asks for.
    pub fn set_gripper(&mut self, hand: Side, command: GripperCommand) -> GripperChange {
        let previous = std::mem::replace(&mut self.grippers[hand.index()], command);
        match (previous, command) {
            (GripperCommand::Open, GripperCommand::Closed) => GripperChange::Close,
            (GripperCommand::Closed, GripperCommand::Open) => GripperChange::Release,
            _ => GripperChange::Unchanged,
        }
    }
}

/// What every plant keeps the same way, whatever its engine (module documentation).
pub(super) struct PlantCore {
    pub model: Model,
    pub config: PlantConfig,
    /// Steps since construction or the last reset.
    pub tick: u64,
    /// Measured state in the model's conventions (the engine writes it after each step).
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub commands: Commands,
    /// Per foot: its contact during the last step.
    pub contacts: [FootContact; 2],
    /// The doors in the order added; the engine keeps its bodies for them in the same order.
    pub doors: Vec<PlantDoor>,
    pub targets: Vec<TargetBody>,
    /// Every target touch since the last reset, in order.
    pub touches: Vec<TargetTouch>,
    /// Per hand: the door whose lever it holds (the engine holds the attachment itself).
    pub held: [Option<DoorId>; 2],
    pub last_grasp: [Option<GraspAttempt>; 2],
}

impl PlantCore {
    /// No doors, no targets, nothing held; `q` until the first [`Plant::reset`] reads the
    /// engine's state.
    pub fn new(model: Model, config: PlantConfig, q: &DVector<f64>) -> PlantCore {
        PlantCore {
            q: q.clone(),
            v: DVector::zeros(model.nv()),
            commands: Commands::new(&model),
            model,
            config,
            tick: 0,
            contacts: [FootContact::default(); 2],
            doors: Vec::new(),
            targets: Vec::new(),
            touches: Vec::with_capacity(TOUCH_CAPACITY),
            held: [None; 2],
            last_grasp: [None; 2],
        }
    }

    /// Adds a punch target (the next [`TargetId`]).
    pub fn add_target(&mut self, target: &PunchTarget) -> Result<TargetId, PlantError> {
        let body = TargetBody::build(target, self.model.n_bodies())?;
        self.targets.push(body);
        Ok(TargetId(self.targets.len() - 1))
    }

    /// Records this step's target touches. `shapes` are the robot's collision shapes at their
    /// poses after the step (bodies in model order, a stable order within a body);
    /// `velocity_at(body, point)` is the world velocity of a body's material point.
    pub fn record_touches<'a>(
        &mut self,
        shapes: impl Iterator<Item = RobotShape<'a>> + Clone,
        velocity_at: impl Fn(usize, &Point3<f64>) -> Vector3<f64>,
    ) {
        for (i, target) in self.targets.iter_mut().enumerate() {
            target.detect(
                shapes.clone(),
                &velocity_at,
                TargetId(i),
                self.tick,
                &mut self.touches,
            );
        }
    }

    /// The start of a trial, the engine's part done: tick 0, contacts cleared until the next
    /// step, nothing held, no grasp attempt, doors latched without wrenches, no touch.
    fn restart(&mut self) {
        self.tick = 0;
        self.contacts = [FootContact::default(); 2];
        self.held = [None; 2];
        self.last_grasp = [None; 2];
        for door in &mut self.doors {
            door.restart();
        }
        for target in &mut self.targets {
            target.reset();
        }
        self.touches.clear();
    }
}

/// What a physics engine supplies to the plumbing (module documentation). Doors are indexed
/// as in [`PlantCore::doors`]; the hooks are called only with indices below its length.
pub(super) trait Engine {
    fn core(&self) -> &PlantCore;
    fn core_mut(&mut self) -> &mut PlantCore;
    /// World pose of model body `body` after the last step ([`Plant::body_pose`]).
    fn pose_of_body(&self, body: usize) -> Isometry3<f64>;
    /// World pose of a hand's palm frame (the grasp frame).
    fn pose_of_palm(&self, hand: Side) -> Isometry3<f64>;
    /// The state of door `door` after the last step.
    fn state_of_door(&self, door: usize) -> DoorState;
    /// World pose of door `door`'s leaf frame.
    fn pose_of_leaf(&self, door: usize) -> Isometry3<f64>;
    /// Door `door`'s opening and lever angles, rad, as the latch rule reads them.
    fn latch_angles(&self, door: usize) -> (f64, f64);
    /// Engages (`true`) or retracts door `door`'s latch in the engine.
    fn set_engine_latch(&mut self, door: usize, latched: bool);
    /// Attaches a hand's body to the lever of `door` at their current relative pose.
    fn attach(&mut self, hand: Side, door: DoorId);
    /// Removes the attachment of a hand to the lever of `door`.
    fn detach(&mut self, hand: Side, door: DoorId);
    /// Puts the robot at `(q, v)` (checked lengths, finite) and the engine's world at the
    /// start of a trial: attachments removed, doors shut and at rest with their latches on.
    fn restart_engine(&mut self, q: &DVector<f64>, v: &DVector<f64>);
    /// One base step of the engine under the held commands, after which its poses describe
    /// the instant reached.
    fn integrate(&mut self);
    /// Copies the engine's robot state into [`PlantCore::q`] and [`PlantCore::v`].
    fn read_state(&mut self);
    /// Writes the per-foot contacts of the step just taken into [`PlantCore::contacts`].
    fn read_contacts(&mut self);
    /// The punch-target tests at the poses after the step ([`PlantCore::record_touches`]).
    fn detect_touches(&mut self);
    /// Whether the engine found its own state unusable and reset it since the trial began
    /// (what it reported); `None` for an engine that never does.
    fn engine_reset(&self) -> Option<String> {
        None
    }
}

/// The largest |entry| of a plant state taken as a state: positions of kilometres or speeds of
/// a thousand km/s are a simulation that has diverged, not a robot.
pub const DIVERGED_STATE_MAGNITUDE: f64 = 1e6;

/// The closest lever to a hand's palm and its offset (`None` without doors); ties go to the
/// lower door index.
pub(super) fn nearest_lever_to_palm<E: Engine>(
    plant: &E,
    hand: Side,
) -> Option<(DoorId, GraspOffset)> {
    let states = (0..plant.core().doors.len()).map(|i| plant.state_of_door(i));
    nearest_lever(
        &plant.pose_of_palm(hand),
        &plant.core().config.grasp.grasp_axis_in_palm,
        states,
    )
}

/// Closes a hand: attaches it to the nearest lever when within tolerance, and records the
/// attempt either way.
fn close_gripper<E: Engine>(plant: &mut E, hand: Side) {
    let nearest = nearest_lever_to_palm(plant, hand);
    let outcome = match nearest {
        Some((door, offset)) if plant.core().config.grasp.accepts(&offset) => {
            plant.attach(hand, door);
            plant.core_mut().held[hand.index()] = Some(door);
            GraspOutcome::Attached { door, offset }
        }
        _ => GraspOutcome::Missed { nearest },
    };
    let core = plant.core_mut();
    core.last_grasp[hand.index()] = Some(GraspAttempt {
        tick: core.tick,
        outcome,
    });
}

/// Opens a hand: removes its attachment, if any.
fn release<E: Engine>(plant: &mut E, hand: Side) {
    if let Some(door) = plant.core_mut().held[hand.index()].take() {
        plant.detach(hand, door);
    }
}

/// The latches after a step (the rule of `PlantDoor::latched_after`); the engine is told of
/// a change only.
fn update_latches<E: Engine>(plant: &mut E) {
    for i in 0..plant.core().doors.len() {
        let (opening, turn) = plant.latch_angles(i);
        let door = &mut plant.core_mut().doors[i];
        let latched = door.latched_after(opening, turn);
        if latched != door.latched {
            door.latched = latched;
            plant.set_engine_latch(i, latched);
        }
    }
}

impl<E: Engine> Plant for E {
    fn model(&self) -> &Model {
        &self.core().model
    }

    fn dt(&self) -> f64 {
        self.core().config.dt
    }

    fn tick(&self) -> u64 {
        self.core().tick
    }

    fn configuration(&self) -> &DVector<f64> {
        &self.core().q
    }

    fn velocity(&self) -> &DVector<f64> {
        &self.core().v
    }

    fn body_pose(&self, body: usize) -> Isometry3<f64> {
        self.pose_of_body(body)
    }

    fn foot_contact(&self, foot: Side) -> FootContact {
        self.core().contacts[foot.index()]
    }

    fn reset(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), PlantError> {
        let model = &self.core().model;
        check_vector("q", q, model.nq())?;
        check_vector("v", v, model.nv())?;
        self.restart_engine(q, v);
        self.core_mut().restart();
        self.read_state();
        Ok(())
    }

    fn set_joint_torques(&mut self, tau: &DVector<f64>) -> Result<(), PlantError> {
        let core = self.core_mut();
        core.commands.set_joint_torques(&core.model, tau)
    }

    fn joint_torques(&self) -> &DVector<f64> {
        &self.core().commands.tau
    }

    fn set_gripper(&mut self, hand: Side, command: GripperCommand) {
        match self.core_mut().commands.set_gripper(hand, command) {
            GripperChange::Close => close_gripper(self, hand),
            GripperChange::Release => release(self, hand),
            GripperChange::Unchanged => {}
        }
    }

    fn gripper(&self, hand: Side) -> GripperCommand {
        self.core().commands.grippers[hand.index()]
    }

    fn set_external_wrench(&mut self, body: usize, wrench: Force) -> Result<(), PlantError> {
        self.core_mut().commands.set_external_wrench(body, wrench)
    }

    fn clear_external_wrenches(&mut self) {
        let core = self.core_mut();
        core.commands.clear_external_wrenches();
        for door in &mut core.doors {
            door.leaf_wrench = None;
            door.handle_wrench = None;
        }
    }

    fn step(&mut self) {
        self.integrate();
        self.core_mut().tick += 1;
        self.read_state();
        self.read_contacts();
        update_latches(self);
        self.detect_touches();
    }

    fn divergence(&self) -> Option<String> {
        let core = self.core();
        for (what, x) in [("q", &core.q), ("v", &core.v)] {
            if let Some((i, value)) = x
                .iter()
                .enumerate()
                .find(|(_, x)| x.is_nan() || x.abs() > DIVERGED_STATE_MAGNITUDE)
            {
                return Some(format!("{what}[{i}] = {value}"));
            }
        }
        self.engine_reset()
    }

    fn door_count(&self) -> usize {
        self.core().doors.len()
    }

    fn door_state(&self, door: DoorId) -> Option<DoorState> {
        (door.0 < self.core().doors.len()).then(|| self.state_of_door(door.0))
    }

    fn door_geometry(&self, door: DoorId) -> Option<&DoorGeometry> {
        self.core().doors.get(door.0).map(|d| &d.geometry)
    }

    fn held_door(&self, hand: Side) -> Option<DoorId> {
        self.core().held[hand.index()]
    }

    fn last_grasp_attempt(&self, hand: Side) -> Option<GraspAttempt> {
        self.core().last_grasp[hand.index()]
    }

    fn target_touches(&self) -> &[TargetTouch] {
        &self.core().touches
    }

    fn set_object_wrench(&mut self, body: ObjectBody, wrench: Force) -> Result<(), PlantError> {
        check_force("object wrench", &wrench)?;
        let (door, leaf) = match body {
            ObjectBody::DoorLeaf(door) => (door, true),
            ObjectBody::DoorHandle(door) => (door, false),
        };
        let doors = &mut self.core_mut().doors;
        let count = doors.len();
        let door = doors.get_mut(door.0).ok_or(PlantError::NoSuchObject {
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
        let core = self.core();
        for (i, door) in core.doors.iter().enumerate() {
            door.geometry
                .boxes_into(&self.pose_of_leaf(i), DoorId(i), out);
        }
        for (i, target) in core.targets.iter().enumerate() {
            out.push(target.world_box(TargetId(i)));
        }
    }
}
