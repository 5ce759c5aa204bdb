//! How a synthetic operator drives the robot (DESIGN §7): direct control (DC) and direct
//! control with the assistive autonomy (DC-AA), for the lever-door task.
//!
//! The operator sees only the [`DisplayedScene`] — what the VR headset shows: the door through
//! the robot's head camera, the robot's hand, the assistance panel and its preview — and turns
//! it into beliefs through its [`Awareness`]; every plan below is made in the believed scene. It
//! knows how a lever door works (the door's object model without its unlatch angle, which is
//! hidden inside the lock) and opens it the way the affordance template does, by hand.
//!
//! **DC.** Look; reach above the lever (the template's pre-grasp offset); reach onto it and
//! correct with further reaches until the hand looks within `align_tolerance_m` of the grip
//! (at most [`MAX_CORRECTIONS`]); close the gripper; turn the lever by the believed unlatch
//! turn; push the leaf along its arc. After each move it waits for the robot's hand to catch up
//! (or [`CATCH_UP_TIMEOUT_S`]) and takes a visual check. A lever that did not follow the turn
//! is a missed grasp seen; a leaf that did not move under the push is a failed attempt: the
//! operator learns from it ([`Awareness`]), opens the hand, backs off above the lever and tries
//! again, until the trial's time limit.
//!
//! **DC-AA.** Wait for the panel (falls back to DC if none shows within [`PANEL_WAIT_S`]),
//! read it, press assist, begin the reach to the lever as in DC, hold still when the preview
//! appears, judge it — reject when the ghost's hand never comes within [`PREVIEW_MISS_M`] of
//! where the operator believes the grip is (judged beside the ghost's hand, so near-hand
//! awareness applies) — then exit, return the hand and try once more (at most
//! [`MAX_REJECTIONS`], then DC). Accepted: drive the joystick at the operator's tilt, pausing at
//! its pause rate. Execution goes wrong when the lever does not follow a closed hand within
//! [`LEVER_RESPONSE_S`] or the motion ends with the door shut: the operator brings its hand to
//! the robot's hand (so that taking over does not jerk the arm), exits and finishes in DC.
//!
//! **Decisions and orientation** (the profile's optional `[cognition]`): by either method the
//! operator first takes `orientation_s` to get oriented; each decision after something went
//! wrong — what a seen failure means and what to do next, or giving up on the assistance —
//! and each decision of the assisted workflow — pressing assist, accepting or rejecting a
//! preview — takes one mental preparation `mental_preparation_s` before the action. Without the
//! section both take no time, and the operator acts as it did before they existed.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::awareness::Awareness;
use super::motor::{MotorModel, TrackedReach};
use super::profile::OperatorParams;
use super::{Command, DisplayedScene, Method, Operator};
use crate::assist::{
    AffordanceTemplate, AssistState, DoorKinematics, GripperAction, OperatorInput,
    fingers_down_grip,
};
use crate::pose::Pose;
use crate::random::{standard_normal, uniform};

/// Most corrective reaches onto the grip before the operator closes anyway.
pub const MAX_CORRECTIONS: usize = 4;
/// The robot's hand within this of where the operator sent it counts as caught up, m.
pub const CATCH_UP_M: f64 = 0.02;
/// Longest wait for the robot's hand after a move (a blocked hand never catches up), s.
pub const CATCH_UP_TIMEOUT_S: f64 = 1.5;
/// DC-AA: the panel must show within this of the start (or of a return after a rejected
/// preview), or the operator works in DC, s.
pub const PANEL_WAIT_S: f64 = 5.0;
/// DC-AA: a preview whose hand misses the believed grip by more than this is rejected, m.
pub const PREVIEW_MISS_M: f64 = 0.06;
/// DC-AA: previews rejected before the operator gives up on the assistance.
pub const MAX_REJECTIONS: usize = 2;
/// DC-AA: after the hand closes, the lever must start turning within this, s.
pub const LEVER_RESPONSE_S: f64 = 1.5;
/// A lever turned less than this looks unturned, rad.
pub const LEVER_MOVED_RAD: f64 = 0.1;
/// A leaf opened less than this looks shut, rad.
pub const LEAF_MOVED_RAD: f64 = 0.05;
/// The leaf opening a push aims at, rad (the template's).
pub const PUSH_OPENING_RAD: f64 = 0.5;
/// A push stops when the hand is this far ahead of the robot's and the leaf has not moved:
/// the operator sees the door resist, m.
pub const PUSH_STALL_M: f64 = 0.08;
/// A leaf that gives but is not yet open is pushed this much further, rad.
pub const PUSH_FURTHER_RAD: f64 = 0.25;
/// If no preview appears this long after the reach ended, the operator gives up on it, s.
pub const PREVIEW_WAIT_S: f64 = 2.0;

/// Target widths of the operator's moves for Fitts' law, m (our choice: the region that counts
/// as arrived for each move).
const APPROACH_WIDTH_M: f64 = 0.1;
const TURN_WIDTH_M: f64 = 0.05;
const PUSH_WIDTH_M: f64 = 0.1;

/// The door as the operator knows it: how its lever and leaf move (the object model), the
/// template's pre-grasp and grip offsets in the grasp frame. Its unlatch angle is unknown.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatorDoorModel {
    kinematics: DoorKinematics,
    /// `T_grasp_hand` above the lever and on it.
    pre_grasp: Pose,
    grip: Pose,
}

impl OperatorDoorModel {
    /// From the door's object model and the template the operator imitates; `fingers` is the
    /// hand's finger direction in its palm frame (the grip keeps the fingers down).
    pub fn new(
        door: &DoorKinematics,
        template: &AffordanceTemplate,
        fingers: &Vector3<f64>,
    ) -> Option<OperatorDoorModel> {
        let mut kinematics = door.clone();
        // Hidden in the lock: nothing the operator does may depend on it.
        kinematics.unlatch_angle_rad = f64::NAN;
        let waypoints = template.to_world(&kinematics, &Pose::identity()).ok()?;
        let waypoints = fingers_down_grip(&waypoints, fingers);
        let pre = waypoints.first()?;
        let close = template
            .waypoints
            .iter()
            .position(|w| w.gripper == Some(GripperAction::Close))?;
        let to_grasp = kinematics.grasp_in_object(0.0, 0.0).inverse();
        Some(OperatorDoorModel {
            pre_grasp: to_grasp * pre.pose,
            grip: to_grasp * waypoints[close].pose,
            kinematics,
        })
    }

    /// The hand above the lever, on it turned by `turn_rad`, with the leaf opened by
    /// `leaf_rad`, for a door whose frame is believed at `door` (world).
    fn pre_grasp_pose(&self, door: &Pose) -> Pose {
        door * self.kinematics.grasp_in_object(0.0, 0.0) * self.pre_grasp
    }

    fn grip_pose(&self, door: &Pose, leaf_rad: f64, turn_rad: f64) -> Pose {
        door * self.kinematics.grasp_in_object(leaf_rad, turn_rad) * self.grip
    }

    fn handle_range_rad(&self) -> f64 {
        self.kinematics.handle_range_rad
    }
}

/// What the operator did, for the trial's event log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OperatorAction {
    /// Began a move of the given kind.
    Reach(ReachKind),
    CloseGripper,
    OpenGripper,
    /// Saw that the lever did not follow the hand.
    SawMissedGrasp,
    /// Saw that the leaf did not move under the push.
    SawDoorShut,
    PressAssist,
    /// Rejected a preview whose hand passed this far from the believed grip, m.
    RejectPreview {
        miss_m: f64,
    },
    AcceptPreview {
        miss_m: f64,
    },
    ExitAssistance,
    /// Left the assistance for direct control.
    FallBack(FallBackReason),
    PauseJoystick,
}

/// Which move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReachKind {
    Approach,
    Align,
    Turn,
    Push,
    BackOff,
    /// Back to the rest pose after a rejected preview.
    Return,
    /// The hand onto the robot's hand: before letting go of the lever (so that releasing a
    /// hand that pushes does not throw the robot) and, in DC-AA, before taking over.
    MatchRobot,
}

/// Why DC-AA became DC.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FallBackReason {
    NoPanel,
    NoPreview,
    TooManyRejections,
    LeverDidNotTurn,
    DoorStayedShut,
}

/// One entry of the operator's log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatorEvent {
    pub time_s: f64,
    pub action: OperatorAction,
}

/// Steps of direct control.
#[derive(Debug, Clone, Copy, PartialEq)]
enum DcStep {
    Look,
    Approach,
    Align {
        corrections: usize,
    },
    Close,
    Turn,
    Push {
        leaf_rad: f64,
    },
    /// Stop pulling or pushing: the hand back onto the robot's before letting go.
    Relax,
    BackOff,
    /// A failure seen: deciding what went wrong and what to do before backing off
    /// ([`crate::operator::CognitionParams::mental_preparation_s`]).
    Diagnose,
}

/// Steps of the assisted workflow.
#[derive(Debug, Clone, Copy, PartialEq)]
enum AaStep {
    WaitPanel {
        since: f64,
    },
    ReadPanel {
        until: f64,
    },
    Pressed {
        move_at: f64,
    },
    Reaching,
    Judging {
        until: f64,
        /// The decision to accept or reject has been prepared (its mental preparation is in
        /// `until`).
        prepared: bool,
    },
    Driving,
    /// Rejected: back to rest, then press again.
    Returning,
    /// Matching the robot's hand before exiting to DC.
    Matching {
        reason: FallBackReason,
    },
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Direct(DcStep),
    Assisted(AaStep),
}

/// The operator's hand: a tracked reach, or at rest.
#[derive(Debug, Clone)]
struct Hand {
    reach: TrackedReach,
    started_at: f64,
    /// Held here when no reach is under way (or after a stop).
    rest: Pose,
    moving: bool,
}

impl Hand {
    fn pose(&self, t: f64) -> Pose {
        if self.moving {
            self.reach.interpolated_pose_at(t - self.started_at)
        } else {
            self.rest
        }
    }

    fn ends_at(&self) -> f64 {
        self.started_at + self.reach.duration_s() + 1.0 / super::motor::TRACKER_RATE_HZ
    }

    fn stop(&mut self, t: f64) {
        self.rest = self.pose(t);
        self.moving = false;
    }
}

/// One synthetic operator doing one trial (module documentation).
#[derive(Debug, Clone)]
pub struct SyntheticOperator {
    params: OperatorParams,
    motor: MotorModel,
    awareness: Awareness,
    door: OperatorDoorModel,
    method: Method,
    rng: ChaCha8Rng,
    mode: Mode,
    hand: Hand,
    /// Where the robot's palm should end up after the current move (world position).
    palm_goal: Vector3<f64>,
    /// A move is under way (or the robot is still catching up with it).
    moving: bool,
    /// Time the hand's part of the move ended and the robot's catch-up began.
    next_decision_at: f64,
    /// The hand where the trial began (the return pose after a rejected preview).
    home: Pose,
    turn_rad: f64,
    rejections: usize,
    closed_at: Option<f64>,
    next_pause_at: f64,
    paused_until: f64,
    pending: OperatorInput,
    log: Vec<OperatorEvent>,
}

impl SyntheticOperator {
    /// An operator with `params` doing the task by `method`; `seed` sets its misjudgement, its
    /// motor noise and its times. Its hand rests where the robot's palm stands when the trial
    /// begins ([`Operator::begin`]).
    pub fn new(
        params: OperatorParams,
        door: OperatorDoorModel,
        method: Method,
        seed: u64,
    ) -> SyntheticOperator {
        let hand = Pose::identity();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let awareness = Awareness::new(params.awareness, &mut rng);
        let mode = match method {
            Method::Direct => Mode::Direct(DcStep::Look),
            Method::Assisted => Mode::Assisted(AaStep::WaitPanel { since: 0.0 }),
        };
        let mut operator = SyntheticOperator {
            params,
            motor: MotorModel::of_operator(&params),
            awareness,
            door,
            method,
            rng,
            mode,
            hand: Hand {
                reach: TrackedReach::default(),
                started_at: 0.0,
                rest: hand,
                moving: false,
            },
            palm_goal: hand.translation.vector,
            moving: false,
            next_decision_at: 0.0,
            home: hand,
            turn_rad: 0.0,
            rejections: 0,
            closed_at: None,
            next_pause_at: f64::INFINITY,
            paused_until: 0.0,
            pending: OperatorInput::hand_only(hand),
            log: Vec::with_capacity(64),
        };
        operator.next_decision_at = operator.draw_time(params.timing.visual_check_s);
        // Getting oriented comes first by either method (drawn only when it takes time, so
        // that a profile without it draws as before).
        let orientation = params.cognition.orientation_s;
        let oriented_at = if orientation > 0.0 {
            operator.draw_time(orientation)
        } else {
            0.0
        };
        operator.next_decision_at += oriented_at;
        if method == Method::Assisted {
            operator.mode = Mode::Assisted(AaStep::WaitPanel { since: oriented_at });
        }
        operator
    }

    /// One mental preparation's time, drawn (`None`, and nothing drawn, when it takes none).
    fn mental_preparation(&mut self) -> Option<f64> {
        let m = self.params.cognition.mental_preparation_s;
        (m > 0.0).then(|| self.draw_time(m))
    }

    /// A decision after something went wrong is due at `t` plus the operator's mental
    /// preparation (drawn only when it takes time); returns whether it takes any.
    fn prepare_decision(&mut self, t: f64) -> bool {
        match self.mental_preparation() {
            Some(m) => {
                self.next_decision_at = t + m;
                true
            }
            None => false,
        }
    }

    /// A failure was seen at `t`: diagnose it (if that takes time), then back off.
    fn recover(&mut self, scene: &DisplayedScene<'_>) {
        if self.prepare_decision(scene.time_s) {
            self.mode = Mode::Direct(DcStep::Diagnose);
        } else {
            self.back_off(scene);
        }
    }

    pub fn method(&self) -> Method {
        self.method
    }

    pub fn awareness(&self) -> &Awareness {
        &self.awareness
    }

    /// What the operator did so far.
    pub fn log(&self) -> &[OperatorEvent] {
        &self.log
    }

    /// Whether it is working by direct control now (always for DC; after a fallback for
    /// DC-AA).
    pub fn in_direct_control(&self) -> bool {
        matches!(self.mode, Mode::Direct(_))
    }

    /// Puts the operator's hand at rest at `hand` (world; the robot's palm).
    fn rest_hand_at(&mut self, hand: Pose) {
        self.hand.rest = hand;
        self.palm_goal = hand.translation.vector;
        self.home = hand;
        self.pending = OperatorInput::hand_only(hand);
    }

    /// The operator's input at this tick, having seen `scene`.
    pub fn input(&mut self, scene: &DisplayedScene<'_>) -> OperatorInput {
        let t = scene.time_s;
        self.pending = OperatorInput::hand_only(self.hand.pose(t));
        match self.mode {
            Mode::Direct(step) => {
                if self.ready(t, scene) {
                    self.direct(step, scene);
                }
            }
            Mode::Assisted(step) => self.assisted(step, scene),
        }
        self.pending.hand = self.hand.pose(t);
        self.pending
    }

    /// A timed decision is due: any move has ended, the robot's hand has caught up (or the
    /// wait timed out) and the visual check after it is over.
    fn ready(&mut self, t: f64, scene: &DisplayedScene<'_>) -> bool {
        let pushing_shut = matches!(self.mode, Mode::Direct(DcStep::Push { .. }))
            && scene.leaf_angle_rad < LEAF_MOVED_RAD;
        if self.moving
            && self.hand.moving
            && pushing_shut
            && (self.hand.pose(t).translation.vector - scene.palm.translation.vector).norm()
                > PUSH_STALL_M
        {
            // The door does not give: stop pushing and look.
            self.hand.stop(t);
            self.moving = false;
            self.next_decision_at = t + self.draw_time(self.params.timing.reaction_time_s);
            return false;
        }
        if self.moving {
            let hand_done = t >= self.hand.ends_at();
            let caught_up = (scene.palm.translation.vector - self.palm_goal).norm() < CATCH_UP_M;
            if hand_done && (caught_up || t >= self.hand.ends_at() + CATCH_UP_TIMEOUT_S) {
                self.moving = false;
                self.next_decision_at = t + self.draw_time(self.params.timing.visual_check_s);
            }
            return false;
        }
        t >= self.next_decision_at
    }

    fn record(&mut self, t: f64, action: OperatorAction) {
        self.log.push(OperatorEvent { time_s: t, action });
    }

    /// A time around `mean` s varying by the operator's trial-to-trial CV (lognormal, mean
    /// kept).
    fn draw_time(&mut self, mean: f64) -> f64 {
        let cv = self.params.timing.trial_variability_cv;
        let sigma = (1.0 + cv * cv).ln().sqrt();
        mean * (sigma * standard_normal(&mut self.rng) - 0.5 * sigma * sigma).exp()
    }

    /// Moves the hand so that the robot's palm goes to `palm_goal`: the hand goes where it
    /// would put the palm, offset as the robot's hand is offset from it now.
    fn move_palm_to(
        &mut self,
        scene: &DisplayedScene<'_>,
        palm_goal: &Pose,
        width: f64,
        kind: ReachKind,
    ) {
        let t = scene.time_s;
        let hand_now = self.hand.pose(t);
        let hand_goal = palm_goal * (scene.palm.inverse() * hand_now);
        self.move_hand_to(t, &hand_goal, palm_goal.translation.vector, width, kind);
    }

    fn move_hand_to(
        &mut self,
        t: f64,
        hand_goal: &Pose,
        palm_goal: Vector3<f64>,
        width: f64,
        kind: ReachKind,
    ) {
        let start = self.hand.pose(t);
        match self.motor.reach_into(
            &start,
            hand_goal,
            width,
            &mut self.rng,
            &mut self.hand.reach,
        ) {
            Ok(()) => {
                self.hand.started_at = t;
                self.hand.moving = true;
                self.hand.rest = *self
                    .hand
                    .reach
                    .samples()
                    .last()
                    .map_or(hand_goal, |s| &s.pose);
            }
            Err(_) => {
                // An unplannable move (a degenerate goal): stay put and look again.
                self.hand.stop(t);
            }
        }
        self.palm_goal = palm_goal;
        self.moving = true;
        self.record(t, OperatorAction::Reach(kind));
    }

    /// The door as the operator believes it now, judged at the lever's grip.
    fn believed_door(&self, scene: &DisplayedScene<'_>) -> Pose {
        let grip = self
            .door
            .grip_pose(&scene.door, scene.leaf_angle_rad, scene.lever_angle_rad);
        let error = self.awareness.error(
            &grip.translation.vector,
            &scene.eye,
            &scene.palm.translation.vector,
        );
        let mut door = scene.door;
        door.translation.vector += error;
        door
    }

    fn direct(&mut self, step: DcStep, scene: &DisplayedScene<'_>) {
        let t = scene.time_s;
        let timing = self.params.timing;
        let door = self.believed_door(scene);
        match step {
            DcStep::Look => {
                let goal = self.door.pre_grasp_pose(&door);
                self.move_palm_to(scene, &goal, APPROACH_WIDTH_M, ReachKind::Approach);
                self.mode = Mode::Direct(DcStep::Approach);
            }
            DcStep::Approach | DcStep::BackOff => {
                let goal = self.door.grip_pose(&door, 0.0, 0.0);
                let width = 2.0 * self.params.awareness.align_tolerance_m;
                self.move_palm_to(scene, &goal, width, ReachKind::Align);
                self.mode = Mode::Direct(DcStep::Align { corrections: 0 });
            }
            DcStep::Align { corrections } => {
                let goal = self.door.grip_pose(&door, 0.0, 0.0);
                let offset = (goal.translation.vector - scene.palm.translation.vector).norm();
                if offset > self.params.awareness.align_tolerance_m && corrections < MAX_CORRECTIONS
                {
                    let width = 2.0 * self.params.awareness.align_tolerance_m;
                    self.move_palm_to(scene, &goal, width, ReachKind::Align);
                    self.mode = Mode::Direct(DcStep::Align {
                        corrections: corrections + 1,
                    });
                } else {
                    self.pending.gripper = Some(GripperAction::Close);
                    self.record(t, OperatorAction::CloseGripper);
                    self.next_decision_at = t + self.draw_time(timing.reaction_time_s);
                    self.mode = Mode::Direct(DcStep::Close);
                }
            }
            DcStep::Close => {
                self.turn_rad = self.awareness.turn_fraction() * self.door.handle_range_rad();
                // The turn is planned from where the hand holds the lever now.
                let goal = self.turn_from_current(scene, 0.0, self.turn_rad);
                self.move_palm_to(scene, &goal, TURN_WIDTH_M, ReachKind::Turn);
                self.mode = Mode::Direct(DcStep::Turn);
            }
            DcStep::Turn => {
                if scene.lever_angle_rad < 0.5 * self.turn_rad {
                    self.record(t, OperatorAction::SawMissedGrasp);
                    self.awareness.learn_from_missed_grasp();
                    self.recover(scene);
                } else {
                    self.push(scene, PUSH_OPENING_RAD);
                }
            }
            DcStep::Relax => {
                self.pending.gripper = Some(GripperAction::Open);
                self.record(t, OperatorAction::OpenGripper);
                let goal = self.door.pre_grasp_pose(&door);
                self.move_palm_to(scene, &goal, APPROACH_WIDTH_M, ReachKind::BackOff);
                self.mode = Mode::Direct(DcStep::BackOff);
            }
            DcStep::Push { leaf_rad } => {
                if scene.leaf_angle_rad >= LEAF_MOVED_RAD {
                    // It gives: push on.
                    self.push(scene, leaf_rad.max(scene.leaf_angle_rad) + PUSH_FURTHER_RAD);
                } else {
                    self.record(t, OperatorAction::SawDoorShut);
                    if scene.lever_angle_rad < 0.5 * self.turn_rad {
                        self.awareness.learn_from_missed_grasp();
                    } else {
                        self.awareness.learn_from_latched_push();
                    }
                    self.recover(scene);
                }
            }
            DcStep::Diagnose => self.back_off(scene),
        }
    }

    /// The grip carried from its current lever turn and leaf opening to the given ones, in the
    /// believed door.
    fn turn_from_current(&self, scene: &DisplayedScene<'_>, leaf_rad: f64, turn_rad: f64) -> Pose {
        let door = self.believed_door(scene);
        let now = self
            .door
            .grip_pose(&door, scene.leaf_angle_rad, scene.lever_angle_rad);
        let then = self.door.grip_pose(&door, leaf_rad, turn_rad);
        // Where the palm is relative to the grip now stays so: the operator moves its hand with
        // the lever, it does not re-aim at the believed grip.
        then * (now.inverse() * scene.palm)
    }

    fn push(&mut self, scene: &DisplayedScene<'_>, leaf_rad: f64) {
        let goal = self.turn_from_current(scene, leaf_rad, self.turn_rad);
        self.move_palm_to(scene, &goal, PUSH_WIDTH_M, ReachKind::Push);
        self.mode = Mode::Direct(DcStep::Push { leaf_rad });
    }

    /// Backs off above the lever to try again; a closed hand is first relaxed onto the
    /// robot's hand, then opened.
    fn back_off(&mut self, scene: &DisplayedScene<'_>) {
        let t = scene.time_s;
        if scene.gripper_closed {
            let palm = scene.palm;
            self.move_hand_to(
                t,
                &palm,
                palm.translation.vector,
                APPROACH_WIDTH_M,
                ReachKind::MatchRobot,
            );
            self.mode = Mode::Direct(DcStep::Relax);
            return;
        }
        let door = self.believed_door(scene);
        let goal = self.door.pre_grasp_pose(&door);
        self.move_palm_to(scene, &goal, APPROACH_WIDTH_M, ReachKind::BackOff);
        self.mode = Mode::Direct(DcStep::BackOff);
    }

    fn fall_back(&mut self, scene: &DisplayedScene<'_>, reason: FallBackReason) {
        let t = scene.time_s;
        self.record(t, OperatorAction::FallBack(reason));
        if scene.panel != AssistState::Disengaged && scene.panel != AssistState::Available {
            self.pending.exit = true;
            self.record(t, OperatorAction::ExitAssistance);
        }
        self.pending.tilt = 0.0;
        match reason {
            FallBackReason::LeverDidNotTurn => self.awareness.learn_from_missed_grasp(),
            FallBackReason::DoorStayedShut if scene.lever_angle_rad >= LEVER_MOVED_RAD => {
                self.awareness.learn_from_latched_push()
            }
            _ => {}
        }
        if scene.gripper_closed {
            self.recover(scene);
        } else {
            self.mode = Mode::Direct(DcStep::Look);
            let reaction = self.draw_time(self.params.timing.reaction_time_s);
            let prepared_at = self.mental_preparation().map_or(t, |m| t + m);
            self.next_decision_at = prepared_at + reaction;
        }
    }

    /// The believed grip's distance from the closest point of the ghost's palm path, each
    /// point judged beside the ghost's hand there.
    fn preview_miss(&self, scene: &DisplayedScene<'_>, path: &[Pose]) -> f64 {
        let grip = self
            .door
            .grip_pose(&scene.door, 0.0, 0.0)
            .translation
            .vector;
        path.iter()
            .map(|p| {
                let at = p.translation.vector;
                (self.awareness.believed_point(&grip, &scene.eye, &at) - at).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn assisted(&mut self, step: AaStep, scene: &DisplayedScene<'_>) {
        let t = scene.time_s;
        let timing = self.params.timing;
        match step {
            AaStep::WaitPanel { since } => {
                if t < since {
                    // Still getting oriented.
                } else if scene.panel == AssistState::Available {
                    let read = t + self.draw_time(timing.panel_reading_s);
                    // Pressing assist is a decision: prepared after reading, when that takes
                    // time.
                    let until = self.mental_preparation().map_or(read, |m| read + m);
                    self.mode = Mode::Assisted(AaStep::ReadPanel { until });
                } else if t - since >= PANEL_WAIT_S {
                    self.fall_back(scene, FallBackReason::NoPanel);
                }
            }
            AaStep::ReadPanel { until } => {
                if t >= until && scene.panel == AssistState::Available {
                    self.pending.assist_pressed = true;
                    self.record(t, OperatorAction::PressAssist);
                    let move_at = t + self.draw_time(timing.reaction_time_s);
                    self.mode = Mode::Assisted(AaStep::Pressed { move_at });
                }
            }
            AaStep::Pressed { move_at } => {
                if t >= move_at {
                    let door = self.believed_door(scene);
                    let goal = self.door.pre_grasp_pose(&door);
                    self.move_palm_to(scene, &goal, APPROACH_WIDTH_M, ReachKind::Approach);
                    self.mode = Mode::Assisted(AaStep::Reaching);
                }
            }
            AaStep::Reaching => {
                if scene.panel == AssistState::Previewing {
                    // The ghost appears: the operator holds still to judge it.
                    self.hand.stop(t);
                    self.moving = false;
                    let until = t + self.draw_time(timing.preview_judging_s);
                    self.mode = Mode::Assisted(AaStep::Judging {
                        until,
                        prepared: false,
                    });
                } else if t >= self.hand.ends_at() + PREVIEW_WAIT_S {
                    self.fall_back(scene, FallBackReason::NoPreview);
                }
            }
            AaStep::Judging { until, prepared } => {
                // The operator judges while the ghost plays, and decides once both are done:
                // a decision it prepares first, when that takes time.
                if t < until || scene.preview_shown < 1.0 {
                    return;
                }
                if !prepared && let Some(m) = self.mental_preparation() {
                    self.mode = Mode::Assisted(AaStep::Judging {
                        until: t + m,
                        prepared: true,
                    });
                    return;
                }
                let miss = scene
                    .preview
                    .map_or(f64::INFINITY, |path| self.preview_miss(scene, path));
                if miss <= PREVIEW_MISS_M {
                    self.pending.accept = true;
                    self.record(t, OperatorAction::AcceptPreview { miss_m: miss });
                    self.next_pause_at = t + self.draw_pause_gap();
                    self.mode = Mode::Assisted(AaStep::Driving);
                } else {
                    self.pending.reject = true;
                    self.record(t, OperatorAction::RejectPreview { miss_m: miss });
                    self.rejections += 1;
                    if self.rejections > MAX_REJECTIONS {
                        self.fall_back(scene, FallBackReason::TooManyRejections);
                    } else {
                        // Leave, go back to rest and start over.
                        self.pending.exit = true;
                        self.record(t, OperatorAction::ExitAssistance);
                        let home = self.home;
                        self.move_hand_to(
                            t,
                            &home,
                            home.translation.vector,
                            APPROACH_WIDTH_M,
                            ReachKind::Return,
                        );
                        self.mode = Mode::Assisted(AaStep::Returning);
                    }
                }
            }
            AaStep::Returning => {
                if t >= self.hand.ends_at() {
                    self.moving = false;
                    self.mode = Mode::Assisted(AaStep::WaitPanel { since: t });
                }
            }
            AaStep::Driving => self.drive(scene),
            AaStep::Matching { reason } => {
                if t >= self.hand.ends_at() {
                    self.moving = false;
                    self.fall_back(scene, reason);
                }
            }
        }
    }

    /// Executing: tilt the joystick, pause now and then, watch for trouble.
    fn drive(&mut self, scene: &DisplayedScene<'_>) {
        let t = scene.time_s;
        if scene.gripper_closed {
            self.closed_at.get_or_insert(t);
        } else {
            self.closed_at = None;
        }
        let lever_stuck = self
            .closed_at
            .is_some_and(|c| t - c >= LEVER_RESPONSE_S && scene.lever_angle_rad < LEVER_MOVED_RAD);
        let ended_shut = scene.panel == AssistState::Done && scene.leaf_angle_rad < LEAF_MOVED_RAD;
        let left = !matches!(
            scene.panel,
            AssistState::Executing | AssistState::Affordance | AssistState::Done
        );
        if lever_stuck || ended_shut || left {
            let reason = if lever_stuck {
                FallBackReason::LeverDidNotTurn
            } else {
                FallBackReason::DoorStayedShut
            };
            // Hand onto the robot's hand, then take over.
            let palm = scene.palm;
            self.move_hand_to(
                t,
                &palm,
                palm.translation.vector,
                APPROACH_WIDTH_M,
                ReachKind::MatchRobot,
            );
            self.mode = Mode::Assisted(AaStep::Matching { reason });
            return;
        }
        if t >= self.next_pause_at {
            self.paused_until = t + self.draw_time(self.params.timing.visual_check_s);
            self.next_pause_at = self.paused_until + self.draw_pause_gap();
            self.record(t, OperatorAction::PauseJoystick);
        }
        self.pending.tilt = if t < self.paused_until {
            0.0
        } else {
            self.params.timing.joystick_tilt
        };
    }

    /// Time to the next joystick pause (exponential at the pause rate; never for 0).
    fn draw_pause_gap(&mut self) -> f64 {
        let rate = self.params.timing.joystick_pause_rate_per_s;
        if rate <= 0.0 {
            return f64::INFINITY;
        }
        let u = uniform(&mut self.rng, f64::EPSILON, 1.0);
        -u.ln() / rate
    }
}

impl Operator for SyntheticOperator {
    fn begin(&mut self, scene: &DisplayedScene<'_>) {
        self.rest_hand_at(scene.palm);
    }

    fn act(&mut self, scene: &DisplayedScene<'_>) -> Command {
        Command::Controllers(self.input(scene))
    }
}
