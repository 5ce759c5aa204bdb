//! The punch models of paper §IV-A: one ProMP per body part covers every technique (left hand pose,
//! left forearm orientation, chest orientation), learned from 27 demonstrations, 9 jabs,
//! 9 hooks and 9 uppercuts, in the target frame; Table I tests it on 10 further punches. The
//! demonstrator is one seeded draw of `operators/demonstrator.toml`; its hand moves by the
//! motor model's Fitts-timed minimum-jerk reaches ([`MotorModel::reach`], with its aim,
//! signal-dependent, tremor and tracker noise). A punch starts from the guard (the fist in
//! front of the chin) and is one reach to the pad for a jab, or two for a hook (through a
//! lateral via point: around the side) and an uppercut (through a low via point: from below).
//! The second reach starts before the first ends and the two are summed, as overlapping
//! submovements superpose (Flash & Henis 1991), so the fist does not stop at the via point.
//! The chest turns into the punch by a minimum-jerk turn over the punch (its amplitude drawn
//! per punch; the IK weighs it 1 against the palm's 20, so the chest turns about 60–80 % of
//! it); the forearm follows whatever the IK gives the arm. The paper's demonstrator wore
//! trackers on the forearms and chest; ours streams only the hand through the motor model,
//! the chest's turn is planned without tracker noise. The robot follows through
//! the kinematic IK ghost at 200 Hz ([`Ghost`], as the door demonstrations do); the palm pose, forearm
//! and chest orientations are recorded in the target frame, trimmed at motion start by the
//! 4 cm rule ([`MotionStartDetector`]) and sampled every [`PUNCH_SAMPLE_PERIOD`].
//!
//! Three of the demonstrator's parameters are fitted to IHMC's real punches
//! ([`FITTED_PUNCH`], `teleassist fit-punch`, `results/punch/fit.md`): its pace (a
//! teleoperated punch takes about 4 s, ten times a free one), the spread of the robot's heading
//! before a punch and the size of the chest's turn. Giving the forearm a target in line with
//! the hand (a straight wrist, as if its tracker drove it) was tried and left out: the
//! forearm's mean turn then strays 0.27–0.29 rad RMS from IHMC's forearm model's, against
//! 0.11 with the forearm where the IK puts it.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{DMatrix, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::ghost::{Ghost, GhostError};
use crate::assist::predict::pose_rows;
use crate::control::ik::{CHEST, LEFT_FOREARM, LEFT_PALM};
use crate::control::{FrameTarget, IkSettings, IkTargets, MinimumJerkPose};
use crate::operator::{
    MotorModel, ProfileError, ReachError, Submovements, TimedStream, load_profile,
};
use crate::pose::{Pose, pose_from_parts, quaternion_to_xyzw};
use crate::promp::{BodyPartSet, LearnOptions, MotionStartDetector, PrompError, ValueLayout};
use crate::random::{derive_seed, standard_normal, uniform};
use crate::robot::{
    Data, FrameIndex, MissingFrame, Model, gaze_at, standing_configuration, update_frame_placement,
};
use crate::scenario::{PunchTarget, StartPose, pose_of};
use crate::sim::Side;

/// Seconds between samples of the punch demonstrations and models: 10 Hz, the rate assumed
/// for IHMC's LeftPunch models the demonstrator is fitted to (their punches last about 4.2 s,
/// 42–44 samples for the 20 basis functions). The paper's conditioning weighs each
/// observed sample with the same noise, so the rate is part of the protocol.
pub const PUNCH_SAMPLE_PERIOD: f64 = 0.1;

/// Part names of the punch model set (paper Fig. 6: left hand, left forearm, chest).
pub const LEFT_HAND_PART: &str = "left_hand";
pub const LEFT_FOREARM_PART: &str = "left_forearm";
pub const CHEST_PART: &str = "chest";

/// The punching techniques of paper §IV-A.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum PunchTechnique {
    Jab,
    Hook,
    Uppercut,
}

impl PunchTechnique {
    pub const ALL: [PunchTechnique; 3] = [
        PunchTechnique::Jab,
        PunchTechnique::Hook,
        PunchTechnique::Uppercut,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PunchTechnique::Jab => "jab",
            PunchTechnique::Hook => "hook",
            PunchTechnique::Uppercut => "uppercut",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Whether a punch is a training demonstration or a held-out test punch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum PunchSplit {
    Training,
    Test,
}

impl PunchSplit {
    pub fn name(self) -> &'static str {
        match self {
            PunchSplit::Training => "training",
            PunchSplit::Test => "test",
        }
    }
}

/// The hand's guard and via points and orientations, in the robot's frame at its start pose
/// (origin on the floor below the pelvis, X forward, Z up). Our choices, for Nadia's arm
/// (shoulder 1.39 m high and 0.22 m to the side, upper arm 0.32 m, elbow to palm 0.38 m):
/// the guard in front of the chin; the hook's via point out to the left at shoulder height;
/// the uppercut's at the belly. An orientation is given by the direction of the open hand's
/// fingers (the fist's knuckles) and the palm's normal.
const GUARD: [f64; 3] = [0.22, 0.20, 1.30];
const GUARD_FINGERS: [f64; 3] = [0.4, 0.0, 1.0];
const HOOK_VIA: [f64; 3] = [0.30, 0.42, 1.30];
const HOOK_VIA_FINGERS: [f64; 3] = [1.0, -0.5, 0.0];
const UPPERCUT_VIA: [f64; 3] = [0.25, 0.18, 1.00];
const UPPERCUT_VIA_FINGERS: [f64; 3] = [0.5, 0.0, 1.0];
/// At impact: the jab's fist straight ahead, palm down; the hook's forearm level and turned
/// 45° inward (farther across the body the elbow cannot reach a pad 0.5 m ahead), palm down;
/// the uppercut's forearm raised 30°, knuckles up and forward, palm toward the midline (a
/// palm-up fist would be a half turn from the jab's, which the pad 0.5 m ahead and the
/// arm's reach do not leave room for).
const JAB_FINGERS: [f64; 3] = [1.0, 0.0, 0.0];
const HOOK_FINGERS: [f64; 3] = [1.0, -1.0, 0.0];
const UPPERCUT_FINGERS: [f64; 3] = [0.866, 0.0, 0.5];
const PALM_DOWN: [f64; 3] = [0.0, 0.0, -1.0];
const PALM_IN: [f64; 3] = [0.0, -1.0, 0.0];

/// A punch whose palm ends farther than this from its aimed strike point, m, means the pad is
/// out of the arm's reach from the start pose (measured on the shipped scenario: at most
/// 0.041 m, from 1 cm of aim noise per axis and the ghost's lag).
pub const STRIKE_MISS_LIMIT_M: f64 = 0.1;

/// Fitts width of a via point, m: a loose point the hand passes near (precision not
/// required, paper §III).
const VIA_WIDTH_M: f64 = 0.1;

/// How the demonstrator varies its punches.
#[derive(Debug, Clone, PartialEq)]
pub struct PunchSpec {
    /// Training punches per technique. Default 9 (paper §IV-A: 27 = 9 jabs, 9 hooks, 9
    /// uppercuts).
    pub training_per_technique: usize,
    /// Held-out test punches, techniques in turn (jab, hook, uppercut, jab …). Default 10
    /// (paper Table I).
    pub tests: usize,
    /// Seed of the demonstrator's draw and of every punch's stream.
    pub seed: u64,
    /// Guard and via points within this of their nominal place (uniform cube), m. Default
    /// 0.03.
    pub point_jitter_m: f64,
    /// Strike points uniform over this fraction of the pad face's half extents around its
    /// centre. Default 0.4 (±5 cm across, ±7 cm up the scenario's 0.25 × 0.35 m face).
    pub strike_spread: f64,
    /// When the second submovement starts, as a fraction of the first's duration, uniform.
    /// Default 0.5–0.7.
    pub overlap: (f64, f64),
    /// Chest turn toward the punching side (yaw to the right for a left punch), rad, uniform
    /// per technique (jab, hook, uppercut). Default 0.10–0.20, 0.25–0.40 (the hook is thrown
    /// with the trunk), 0.10–0.20.
    pub chest_yaw_rad: [(f64, f64); 3],
    /// The chest's turn is `chest_turn_gain` times the draw above (the ranges give the
    /// techniques' proportions, the gain their size). Fitted to IHMC's LeftPunch chest model
    /// ([`FITTED_PUNCH`]).
    pub chest_turn_gain: f64,
    /// Forward lean of the chest for the uppercut (its dip and rise), rad, uniform. Default
    /// 0.05–0.15.
    pub uppercut_lean_rad: (f64, f64),
    /// SD of the robot's heading about the start pose's, per punch, rad (normal): where the
    /// operator leaves the robot facing before each punch. Fitted to the spread of IHMC's
    /// LeftPunch chest model at its start ([`FITTED_PUNCH`]).
    pub heading_sd_rad: f64,
    /// The demonstrator's orientation aim noise per reach, rad, instead of its profile's
    /// (`constant_noise_rad`); `None` (the default) keeps the profile's. For sensitivity
    /// studies.
    pub orientation_aim_noise_rad: Option<f64>,
    /// Every submovement takes `pace` times its Fitts time: a teleoperator paces a punch to
    /// the robot that follows it. Fitted to the duration of IHMC's LeftPunch models
    /// ([`FITTED_PUNCH`]).
    pub pace: f64,
    /// From the hanging arm to the guard (not recorded), s. Default 1.2; then held 0.5 s.
    pub to_guard_s: f64,
    pub guard_hold_s: f64,
    /// Recorded after the last reach ends, while the ghost catches up, s. Default 0.05 (2.5
    /// time constants of the IK's task gain).
    pub settle_s: f64,
}

impl Default for PunchSpec {
    fn default() -> Self {
        PunchSpec {
            training_per_technique: 9,
            tests: 10,
            seed: 1,
            point_jitter_m: 0.03,
            strike_spread: 0.4,
            overlap: (0.5, 0.7),
            chest_yaw_rad: [(0.10, 0.20), (0.25, 0.40), (0.10, 0.20)],
            chest_turn_gain: FITTED_PUNCH.chest_turn_gain,
            uppercut_lean_rad: (0.05, 0.15),
            heading_sd_rad: FITTED_PUNCH.heading_sd_rad,
            orientation_aim_noise_rad: None,
            pace: FITTED_PUNCH.pace,
            to_guard_s: 1.2,
            guard_hold_s: 0.5,
            settle_s: 0.05,
        }
    }
}

/// The demonstrator's parameters fitted to IHMC's real punches (`teleassist fit-punch`,
/// `results/punch/fit.md`): its pace to their duration, its heading spread and chest turn to
/// their chest's spread and turn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PunchFit {
    pub pace: f64,
    pub heading_sd_rad: f64,
    pub chest_turn_gain: f64,
}

/// The fit committed in `results/punch/fit.md`, which `.ci/run` regenerates and compares.
pub const FITTED_PUNCH: PunchFit = PunchFit {
    pace: 11.844,
    heading_sd_rad: 0.301,
    chest_turn_gain: 2.014,
};

impl PunchSpec {
    /// This spec with `fit`'s parameters.
    pub fn with_fit(&self, fit: &PunchFit) -> PunchSpec {
        PunchSpec {
            pace: fit.pace,
            heading_sd_rad: fit.heading_sd_rad,
            chest_turn_gain: fit.chest_turn_gain,
            ..self.clone()
        }
    }
}

/// One recorded punch, in the target frame, from motion start, one sample per
/// [`PUNCH_SAMPLE_PERIOD`].
#[derive(Debug, Clone, PartialEq)]
pub struct PunchDemonstration {
    pub technique: PunchTechnique,
    pub split: PunchSplit,
    /// Index within its technique and split.
    pub index: usize,
    /// Where the strike was aimed (the pad face point), target frame.
    pub strike_point: Vector3<f64>,
    pub left_palm: Vec<Pose>,
    pub left_forearm: Vec<UnitQuaternion<f64>>,
    pub chest: Vec<UnitQuaternion<f64>>,
    /// IK ticks that failed and held the ghost (to the guard and during the punch).
    pub ik_holds: usize,
}

/// The punch models with their demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct PunchLibrary {
    pub target_name: String,
    /// Parts [`LEFT_HAND_PART`] (pose), [`LEFT_FOREARM_PART`], [`CHEST_PART`] (orientations).
    pub models: BodyPartSet,
    /// Training punches (technique by technique), then the test punches.
    pub demonstrations: Vec<PunchDemonstration>,
    /// The pad face the strikes land on: its outward normal and centre, target frame, and its
    /// half extents along the two other axes (in axis order).
    pub face_normal: Vector3<f64>,
    pub face_centre: Vector3<f64>,
}

impl PunchLibrary {
    pub fn training(&self) -> impl Iterator<Item = &PunchDemonstration> {
        self.demonstrations
            .iter()
            .filter(|d| d.split == PunchSplit::Training)
    }

    pub fn tests(&self) -> impl Iterator<Item = &PunchDemonstration> {
        self.demonstrations
            .iter()
            .filter(|d| d.split == PunchSplit::Test)
    }
}

/// Why punches could not be recorded or learned.
#[derive(Debug, thiserror::Error)]
pub enum PunchError {
    #[error("the scenario has no start pose to punch from")]
    NoStartPoses,
    #[error("punch target `{0}`: its pose is not a finite pose with a unit quaternion")]
    TargetPose(String),
    #[error(transparent)]
    Profile(#[from] ProfileError),
    #[error("a {technique} reach cannot be planned: {source}")]
    Reach {
        technique: &'static str,
        #[source]
        source: ReachError,
    },
    #[error(
        "a {technique} from start pose `{start}` ends {miss_m:.3} m from its aim on the pad \
         (limit {STRIKE_MISS_LIMIT_M} m): is the target within the left arm's reach?"
    )]
    OutOfReach {
        technique: &'static str,
        start: String,
        miss_m: f64,
    },
    #[error("a {technique} never moved past the motion-start threshold")]
    NoMotion { technique: &'static str },
    #[error("learning the punch models: {0}")]
    Learn(#[from] PrompError),
    #[error(transparent)]
    MissingFrame(#[from] MissingFrame),
    #[error(transparent)]
    Ghost(#[from] GhostError),
}

/// A palm-frame rotation whose fingers axis (the palm frame's −Y) is `fingers` and whose Z is
/// the palm normal `palm` (made orthogonal to the fingers).
fn hand_orientation(fingers: [f64; 3], palm: [f64; 3]) -> UnitQuaternion<f64> {
    let f = Vector3::from(fingers).normalize();
    let n = Vector3::from(palm);
    let z = (n - f * f.dot(&n)).normalize();
    let y = -f;
    let x = y.cross(&z);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[x, y, z]))
}

/// The face of `target`'s box that faces `from` (world): its outward normal and centre in the
/// target frame, and the half extents of the face along the other two axes, in axis order.
fn facing_side(target: &PunchTarget, t_world_target: &Pose, from: &Vector3<f64>) -> FaceOfBox {
    let half = Vector3::from(target.size_m) * 0.5;
    let d = t_world_target.inverse_transform_point(&nalgebra::Point3::from(*from));
    let axis = (0..3)
        .max_by(|&a, &b| (d[a].abs() / half[a]).total_cmp(&(d[b].abs() / half[b])))
        .unwrap_or(0);
    let mut normal = Vector3::zeros();
    normal[axis] = d[axis].signum();
    FaceOfBox {
        normal,
        centre: normal * half[axis],
        across: [(axis + 1) % 3, (axis + 2) % 3].map(|a| (a, half[a])),
    }
}

#[derive(Debug, Clone, Copy)]
struct FaceOfBox {
    normal: Vector3<f64>,
    centre: Vector3<f64>,
    across: [(usize, f64); 2],
}

/// The frames a punch records.
struct PunchFrames {
    palm: FrameIndex,
    forearm: FrameIndex,
    chest: FrameIndex,
}

impl PunchFrames {
    fn new(model: &Model) -> Result<PunchFrames, MissingFrame> {
        let frame = |name: &'static str| model.frame_index(name).ok_or(MissingFrame(name));
        Ok(PunchFrames {
            palm: frame(LEFT_PALM)?,
            forearm: frame(LEFT_FOREARM)?,
            chest: frame(CHEST)?,
        })
    }

    /// Palm, forearm and chest in the world, from `data`'s forward kinematics.
    fn poses(&self, model: &Model, data: &mut Data) -> [Pose; 3] {
        [self.palm, self.forearm, self.chest]
            .map(|f| update_frame_placement(model, data, f).to_isometry())
    }
}

/// What every punch of one scenario shares.
struct PunchScene<'a> {
    model: &'a Model,
    frames: PunchFrames,
    motor: MotorModel,
    t_world_target: Pose,
    face: FaceOfBox,
    /// Fitts width of the strike: the face's smaller extent.
    strike_width: f64,
    starts: &'a [StartPose],
    spec: &'a PunchSpec,
}

fn jittered(rng: &mut ChaCha8Rng, point: [f64; 3], jitter: f64) -> Vector3<f64> {
    Vector3::from(point).map(|x| x + uniform(rng, -jitter, jitter))
}

impl PunchScene<'_> {
    /// Records one punch (module documentation).
    fn record(
        &self,
        technique: PunchTechnique,
        split: PunchSplit,
        index: usize,
    ) -> Result<PunchDemonstration, PunchError> {
        let spec = self.spec;
        let split_label = match split {
            PunchSplit::Training => 0,
            PunchSplit::Test => 1,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(
            spec.seed,
            &[split_label, technique.index() as u64, index as u64],
        ));
        let model = self.model;
        let start = &self.starts[index % self.starts.len()];
        let yaw = start.approach_yaw_rad + spec.heading_sd_rad * standard_normal(&mut rng);
        let mut q = standing_configuration(model, start.position_m, yaw);
        gaze_at(model, &mut q, &self.t_world_target.translation.vector)?;
        let heading = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
        let t_world_robot = Pose::from_parts(
            Translation3::new(start.position_m[0], start.position_m[1], 0.0),
            heading,
        );
        let in_world =
            |p: Vector3<f64>, r: UnitQuaternion<f64>| t_world_robot * pose_from_parts(p, r);

        // The punch's points, drawn in a fixed order.
        let guard = in_world(
            jittered(&mut rng, GUARD, spec.point_jitter_m),
            hand_orientation(GUARD_FINGERS, PALM_IN),
        );
        let via = match technique {
            PunchTechnique::Jab => None,
            PunchTechnique::Hook => Some(in_world(
                jittered(&mut rng, HOOK_VIA, spec.point_jitter_m),
                hand_orientation(HOOK_VIA_FINGERS, PALM_DOWN),
            )),
            PunchTechnique::Uppercut => Some(in_world(
                jittered(&mut rng, UPPERCUT_VIA, spec.point_jitter_m),
                hand_orientation(UPPERCUT_VIA_FINGERS, PALM_IN),
            )),
        };
        let mut strike_point = self.face.centre;
        for (axis, half) in self.face.across {
            let spread = spec.strike_spread * half;
            strike_point[axis] += uniform(&mut rng, -spread, spread);
        }
        let (fingers, palm) = match technique {
            PunchTechnique::Jab => (JAB_FINGERS, PALM_DOWN),
            PunchTechnique::Hook => (HOOK_FINGERS, PALM_DOWN),
            PunchTechnique::Uppercut => (UPPERCUT_FINGERS, PALM_IN),
        };
        let strike = pose_from_parts(
            (self.t_world_target * nalgebra::Point3::from(strike_point)).coords,
            heading * hand_orientation(fingers, palm),
        );
        let overlap = uniform(&mut rng, spec.overlap.0, spec.overlap.1);
        let (lo, hi) = spec.chest_yaw_rad[technique.index()];
        let turn_yaw = spec.chest_turn_gain * uniform(&mut rng, lo, hi);
        let lean = match technique {
            PunchTechnique::Uppercut => {
                uniform(&mut rng, spec.uppercut_lean_rad.0, spec.uppercut_lean_rad.1)
            }
            _ => 0.0,
        };

        // To the guard and hold it (not recorded), the chest held where it stands.
        let settings = IkSettings::default();
        let dt = settings.dt;
        let mut ghost = Ghost::new(model, settings, &q, Side::Left)?;
        let [palm0, _, chest0] = self.frames.poses(model, ghost.data_mut());
        let to_guard = MinimumJerkPose {
            start: palm0,
            end: guard,
            duration: spec.to_guard_s,
        };
        let chest_hold = FrameTarget::orientation(chest0.rotation);
        let guard_ticks = ((spec.to_guard_s + spec.guard_hold_s) / dt).round() as usize;
        let mut to_the_guard = TimedStream::new(|t| IkTargets {
            left_palm: Some(to_guard.sample(t).to_target()),
            chest: Some(chest_hold),
            ..IkTargets::default()
        });
        let mut ik_holds = ghost.stream(&mut to_the_guard, 1..=guard_ticks, |_, _| {});

        // The punch: the demonstrator's reaches from where the ghost's palm holds the guard.
        let [palm_at_guard, _, chest_at_guard] = self.frames.poses(model, ghost.data_mut());
        let reach_error = |source| PunchError::Reach {
            technique: technique.name(),
            source,
        };
        let mut hand = Submovements {
            origin: palm_at_guard,
            reaches: Vec::with_capacity(2),
        };
        let mut from = palm_at_guard;
        let mut t0 = 0.0;
        for (goal, width) in via
            .iter()
            .map(|v| (v, VIA_WIDTH_M))
            .chain(std::iter::once((&strike, self.strike_width)))
        {
            let reach = self
                .motor
                .reach(&from, goal, width, &mut rng)
                .map_err(reach_error)?;
            let next_from = *reach.aimed_goal();
            let next_t0 = t0 + overlap * reach.duration_s();
            hand.reaches.push((t0, from, reach));
            from = next_from;
            t0 = next_t0;
        }
        let end = hand.end_s();
        let turn = heading
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -turn_yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), lean)
            * heading.inverse();
        let chest_turn = MinimumJerkPose {
            start: chest_at_guard,
            end: pose_from_parts(
                chest_at_guard.translation.vector,
                turn * chest_at_guard.rotation,
            ),
            duration: end,
        };
        let ticks = ((end + spec.settle_s) / dt).ceil() as usize;
        let mut recorded = Vec::with_capacity(ticks + 1);
        recorded.push(self.frames.poses(model, ghost.data_mut()));
        let mut punch = TimedStream::new(|t| {
            let chest = chest_turn.sample(t);
            IkTargets {
                left_palm: Some(hand.target(t)),
                chest: Some(FrameTarget {
                    position: None,
                    orientation: Some(chest.pose.rotation),
                    linear_velocity: Vector3::zeros(),
                    angular_velocity: chest.angular_velocity,
                }),
                ..IkTargets::default()
            }
        });
        ik_holds += ghost.stream(&mut punch, 1..=ticks, |model, data| {
            recorded.push(self.frames.poses(model, data));
        });

        let positions: Vec<Vector3<f64>> =
            recorded.iter().map(|p| p[0].translation.vector).collect();
        let miss_m = positions
            .last()
            .map_or(f64::INFINITY, |p| (p - strike.translation.vector).norm());
        if miss_m.is_nan() || miss_m > STRIKE_MISS_LIMIT_M {
            return Err(PunchError::OutOfReach {
                technique: technique.name(),
                start: start.name.clone(),
                miss_m,
            });
        }
        let first = MotionStartDetector::default()
            .first_moving_sample(&positions, dt)
            .ok_or(PunchError::NoMotion {
                technique: technique.name(),
            })?;
        let step = (PUNCH_SAMPLE_PERIOD / dt).round() as usize;
        let to_target = self.t_world_target.inverse();
        let kept: Vec<&[Pose; 3]> = recorded[first..].iter().step_by(step).collect();
        Ok(PunchDemonstration {
            technique,
            split,
            index,
            strike_point,
            left_palm: kept.iter().map(|p| to_target * p[0]).collect(),
            left_forearm: kept
                .iter()
                .map(|p| to_target.rotation * p[1].rotation)
                .collect(),
            chest: kept
                .iter()
                .map(|p| to_target.rotation * p[2].rotation)
                .collect(),
            ik_holds,
        })
    }
}

/// How the punch models are learned: the default basis (IHMC's 20 functions) at
/// [`PUNCH_SAMPLE_PERIOD`].
pub fn punch_learn_options() -> LearnOptions {
    LearnOptions {
        sample_period: PUNCH_SAMPLE_PERIOD,
        ..LearnOptions::default()
    }
}

/// The `T × 4` rows `qx, qy, qz, qw` of orientations.
pub fn orientation_rows(orientations: &[UnitQuaternion<f64>]) -> DMatrix<f64> {
    let rows: Vec<[f64; 4]> = orientations.iter().map(quaternion_to_xyzw).collect();
    DMatrix::from_fn(rows.len(), 4, |r, c| rows[r][c])
}

/// Records the demonstrator's punches at `target` (placed at `t_world_target` by the
/// scenario) from `starts` and learns one ProMP per body part over all training punches
/// (module documentation). `demonstrator`: the operator profile drawn (once, with
/// `spec.seed`) as the demonstrator.
pub fn learn_punches(
    model: &Model,
    target: &PunchTarget,
    starts: &[StartPose],
    demonstrator: &Path,
    spec: &PunchSpec,
) -> Result<PunchLibrary, PunchError> {
    let first_start = starts.first().ok_or(PunchError::NoStartPoses)?;
    let t_world_target = pose_of(&target.pose)
        .filter(|p| p.translation.vector.iter().all(|x| x.is_finite()))
        .ok_or_else(|| PunchError::TargetPose(target.name.clone()))?;
    let operator = load_profile(demonstrator)?.sample(spec.seed);
    let frames = PunchFrames::new(model)?;
    // The face toward the punching shoulder of the first start pose.
    let shoulder = Pose::from_parts(
        Translation3::new(first_start.position_m[0], first_start.position_m[1], 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), first_start.approach_yaw_rad),
    ) * nalgebra::Point3::from(Vector3::from(GUARD));
    let face = facing_side(target, &t_world_target, &shoulder.coords);
    let strike_width = 2.0 * face.across[0].1.min(face.across[1].1);
    // A punch is timed by Fitts' law stretched by the fitted pace, not by the profile's peak
    // speed (which paces the door reaches to the robot's hand speed).
    let mut motor = MotorModel::of_operator(&operator);
    motor.motor.peak_speed_m_per_s = f64::INFINITY;
    motor.motor.fitts_intercept_s *= spec.pace;
    motor.motor.fitts_slope_s_per_bit *= spec.pace;
    if let Some(noise) = spec.orientation_aim_noise_rad {
        motor.motor.constant_noise_rad = noise;
    }
    let scene = PunchScene {
        model,
        frames,
        motor,
        t_world_target,
        face,
        strike_width,
        starts,
        spec,
    };
    let mut demonstrations = Vec::new();
    for technique in PunchTechnique::ALL {
        for k in 0..spec.training_per_technique {
            demonstrations.push(scene.record(technique, PunchSplit::Training, k)?);
        }
    }
    for k in 0..spec.tests {
        let technique = PunchTechnique::ALL[k % PunchTechnique::ALL.len()];
        demonstrations.push(scene.record(
            technique,
            PunchSplit::Test,
            k / PunchTechnique::ALL.len(),
        )?);
    }
    let training: Vec<&PunchDemonstration> = demonstrations
        .iter()
        .filter(|d| d.split == PunchSplit::Training)
        .collect();
    let mut parts = BTreeMap::new();
    parts.insert(
        LEFT_HAND_PART.to_string(),
        (
            ValueLayout::Pose,
            training
                .iter()
                .map(|d| pose_rows(d.left_palm.iter().copied()))
                .collect(),
        ),
    );
    parts.insert(
        LEFT_FOREARM_PART.to_string(),
        (
            ValueLayout::Orientation,
            training
                .iter()
                .map(|d| orientation_rows(&d.left_forearm))
                .collect(),
        ),
    );
    parts.insert(
        CHEST_PART.to_string(),
        (
            ValueLayout::Orientation,
            training
                .iter()
                .map(|d| orientation_rows(&d.chest))
                .collect(),
        ),
    );
    let models = BodyPartSet::learn(&parts, &punch_learn_options())?;
    Ok(PunchLibrary {
        target_name: target.name.clone(),
        models,
        demonstrations,
        face_normal: face.normal,
        face_centre: face.centre,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operator::{MotorParams, TrackingParams};

    #[test]
    fn hand_orientation_points_the_fingers_and_the_palm() {
        for (fingers, palm) in [
            (GUARD_FINGERS, PALM_IN),
            (JAB_FINGERS, PALM_DOWN),
            (HOOK_FINGERS, PALM_DOWN),
            (UPPERCUT_FINGERS, PALM_IN),
        ] {
            let r = hand_orientation(fingers, palm);
            let f = Vector3::from(fingers).normalize();
            assert!((r * -Vector3::y() - f).norm() < 1e-12);
            let z = r * Vector3::z();
            assert!(z.dot(&f).abs() < 1e-12 && z.dot(&Vector3::from(palm)) > 0.0);
        }
    }

    #[test]
    fn the_struck_face_is_the_one_toward_the_robot() {
        let target = PunchTarget {
            name: "pad".into(),
            pose: crate::scenario::PoseSpec {
                position_m: [0.6, 0.15, 1.3],
                // Turned 90° about Z: the target's +Y points back at the robot (−X).
                orientation_xyzw: [
                    0.0,
                    0.0,
                    std::f64::consts::FRAC_1_SQRT_2,
                    std::f64::consts::FRAC_1_SQRT_2,
                ],
            },
            size_m: [0.2, 0.25, 0.35],
            hit_speed_threshold_m_per_s: 2.0,
        };
        let pose = pose_of(&target.pose).expect("pose");
        let face = facing_side(&target, &pose, &Vector3::new(0.2, 0.2, 1.3));
        assert_eq!(face.normal, Vector3::new(0.0, 1.0, 0.0));
        assert_eq!(face.centre, Vector3::new(0.0, 0.125, 0.0));
        assert_eq!(face.across, [(2, 0.175), (0, 0.1)]);
    }

    #[test]
    fn one_submovement_is_the_tracked_reach_and_two_add_up() {
        let motor = MotorModel::new(
            MotorParams {
                fitts_intercept_s: 0.15,
                fitts_slope_s_per_bit: 0.12,
                constant_noise_m: 0.0,
                constant_noise_rad: 0.0,
                signal_dependent_noise_s: 0.0,
                noise_correlation_s: 0.1,
                tremor_frequency_hz: 10.0,
                tremor_amplitude_m: 0.0,
                peak_speed_m_per_s: f64::INFINITY,
            },
            TrackingParams {
                jitter_m: 0.0,
                jitter_rad: 0.0,
            },
        );
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let a = Pose::identity();
        let b = pose_from_parts(Vector3::new(0.3, 0.1, 0.0), UnitQuaternion::identity());
        let c = pose_from_parts(Vector3::new(0.5, -0.1, 0.2), UnitQuaternion::identity());
        let first = motor.reach(&a, &b, 0.1, &mut rng).expect("reach");
        let second = motor.reach(&b, &c, 0.1, &mut rng).expect("reach");
        let one = Submovements {
            origin: a,
            reaches: vec![(0.0, a, first.clone())],
        };
        for t in [0.0, 0.05, 0.2, 1.0] {
            assert_eq!(one.pose(t), first.pose_at(t));
        }
        let t2 = 0.6 * first.duration_s();
        let two = Submovements {
            origin: a,
            reaches: vec![(0.0, a, first), (t2, b, second)],
        };
        // Before the second starts the hand is on the first; after both end, at the last goal.
        assert_eq!(two.pose(0.5 * t2), one.pose(0.5 * t2));
        let end = two.pose(two.end_s() + 0.1).translation.vector;
        assert!((end - c.translation.vector).norm() < 1e-12, "{end:?}");
    }
}
