//! The door's task library, learned from demonstrations recorded in simulation (paper §IV-A:
//! fewer than 30 demonstrations, "done in different ways"; DESIGN §7's demonstrator). Until the
//! synthetic operators land, a scripted demonstrator records them.
//!
//! Two tasks are linked to a lever door, so that recognition has a choice to make:
//! - **`open-lever`**: the palm to the affordance template's first waypoint (the pre-grasp
//!   above the lever), after which the reference blends into the template (grasp, turn, push);
//! - **`push-leaf`**: the palm to the leaf's face at hip height, inboard of the lever (as to
//!   push an unlatched door open); no template.
//!
//! A demonstration: the robot stands at one of the scenario's start poses moved by up to
//! `position_jitter_m` and turned by up to `yaw_jitter_rad` (varied approach positions and
//! angles), looking at the handle; the demonstrator's hand moves by a minimum-jerk reach of a
//! random duration from the palm's standing pose to the task's goal, bent by a random bulge
//! (the "different ways"); the kinematic ghost robot follows it through the IK at 200 Hz, and the
//! ghost's palm is recorded in the door frame. Recordings are trimmed at motion start by the
//! assistance's own [`crate::promp::MotionStartDetector`] rule (so phase 0 of the models is
//! where live observation begins) and sampled every [`DOOR_SAMPLE_PERIOD`].

use crate::assist::palm_targets;
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::door_opening::{fingers_in_palm, standing_configuration};
use super::scripted::TrialError;
use crate::assist::predict::{Task, pose_rows};
use crate::assist::{AffordanceTemplate, BindError, DoorKinematics, LinkedTask, fingers_down_grip};
use crate::control::{ActiveSetQp, FrameTarget, IkSettings, IkSolver, MinimumJerkPose};
use crate::pose::Pose;
use crate::promp::{LearnOptions, MotionStartDetector, PoseProMP, PrompError, ValueLayout};
use crate::random::{derive_seed, uniform};
use crate::robot::{Data, FrameIndex, Model, forward_kinematics, update_frame_placement};
use crate::scenario::StartPose;
use crate::sim::Side;

/// Seconds between samples of the door demonstrations and of the models learned from them
/// (20 Hz: the reference the joystick plays is interpolated between samples).
pub const DOOR_SAMPLE_PERIOD: f64 = 0.05;

/// The tasks linked to a lever door, in library order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum DoorTask {
    OpenLever,
    PushLeaf,
}

impl DoorTask {
    pub const ALL: [DoorTask; 2] = [DoorTask::OpenLever, DoorTask::PushLeaf];

    pub fn name(self) -> &'static str {
        match self {
            DoorTask::OpenLever => "open-lever",
            DoorTask::PushLeaf => "push-leaf",
        }
    }

    /// Index in the library.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Where `push-leaf` ends, in the door frame: the hand as for the lever (fingers down) 2 cm
/// farther from the leaf than the lever's grip (6 cm off the face), `PUSH_LEAF_TOWARD_LEVER_M`
/// from the leaf's centre line toward the lever, at hip height: low on the leaf, as one pushes
/// a swinging door with the hand down. Our choice: reachable by the opening hand from every
/// feasibility start pose, and a reach whose direction differs from the lever's (forward and
/// level rather than forward and up) from its start, so that its first third tells them apart.
const PUSH_LEAF_BEYOND_LEVER_M: f64 = 0.02;
const PUSH_LEAF_TOWARD_LEVER_M: f64 = 0.05;
const PUSH_LEAF_HEIGHT_M: f64 = 0.85;

/// How the demonstrator varies its demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct DemonstrationSpec {
    /// Demonstrations per task. Default 20 (paper: fewer than 30 in all; issue 7: 20 door
    /// reaches).
    pub per_task: usize,
    pub seed: u64,
    /// Start positions within this distance of a scenario start pose (uniform square), m.
    /// Default 0.04.
    pub position_jitter_m: f64,
    /// Headings within this of a start pose's, rad. Default 0.1.
    pub yaw_jitter_rad: f64,
    /// Reach durations, uniform, s. Default 1.6–2.4 (a 0.4 m reach at human pace).
    pub duration_s: (f64, f64),
    /// Standard deviation of each component of the mid-reach bulge, m. Default 0.03.
    pub bulge_sd_m: f64,
}

impl Default for DemonstrationSpec {
    fn default() -> Self {
        DemonstrationSpec {
            per_task: 20,
            seed: 1,
            position_jitter_m: 0.04,
            yaw_jitter_rad: 0.1,
            duration_s: (1.6, 2.4),
            bulge_sd_m: 0.03,
        }
    }
}

/// One recorded demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorDemonstration {
    pub task: DoorTask,
    /// Where the robot stood.
    pub start: StartPose,
    /// The palm in the door frame from motion start, one per [`DOOR_SAMPLE_PERIOD`].
    pub palm_in_door: Vec<Pose>,
}

/// The learned library with its demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorTaskLibrary {
    /// In [`DoorTask::ALL`] order.
    pub tasks: Vec<LinkedTask>,
    pub demonstrations: Vec<DoorDemonstration>,
    pub hand: Side,
}

/// Why the library could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DoorTaskError {
    #[error("the scenario has no start pose to vary demonstrations around")]
    NoStartPoses,
    #[error("template `{template}`: {source}")]
    Bind {
        template: String,
        #[source]
        source: BindError,
    },
    #[error("the template has no waypoint")]
    EmptyTemplate,
    #[error("a `{task}` demonstration never moved past the motion-start threshold")]
    NoMotion { task: &'static str },
    #[error("learning `{task}`: {source}")]
    Learn {
        task: &'static str,
        #[source]
        source: PrompError,
    },
    #[error(transparent)]
    Trial(#[from] TrialError),
}

/// Where a task ends in the door frame (`template`: the door's template, whose first waypoint
/// the lever reach ends on; `fingers`: the hand's finger direction in its palm frame).
pub fn door_task_goal(
    task: DoorTask,
    door: &DoorKinematics,
    template: &AffordanceTemplate,
    fingers: &Vector3<f64>,
) -> Result<Pose, DoorTaskError> {
    let waypoints = template
        .to_world(door, &Isometry3::identity())
        .map_err(|source| DoorTaskError::Bind {
            template: template.name.clone(),
            source,
        })?;
    let waypoints = fingers_down_grip(&waypoints, fingers);
    let pre_grasp = waypoints.first().ok_or(DoorTaskError::EmptyTemplate)?.pose;
    Ok(match task {
        DoorTask::OpenLever => pre_grasp,
        DoorTask::PushLeaf => {
            let lever = door.grasp_in_object(0.0, 0.0).translation.vector;
            Isometry3::from_parts(
                Translation3::new(
                    pre_grasp.translation.x + PUSH_LEAF_BEYOND_LEVER_M,
                    lever.y.signum() * PUSH_LEAF_TOWARD_LEVER_M,
                    PUSH_LEAF_HEIGHT_M,
                ),
                pre_grasp.rotation,
            )
        }
    })
}

/// A neck posture that points the head camera at `point` (world), from `q`; a few fixed-point
/// iterations on yaw and pitch, within the neck's limits. The operator looks at the door.
pub fn gaze_at(
    model: &Model,
    q: &mut DVector<f64>,
    point: &Vector3<f64>,
) -> Result<(), TrialError> {
    let camera = model
        .frame_index("HEAD_CAMERA")
        .ok_or(TrialError::MissingFrame("HEAD_CAMERA"))?;
    let yaw = model
        .joint_index("NECK_Z")
        .ok_or(TrialError::MissingFrame("NECK_Z"))?;
    let pitch = model
        .joint_index("NECK_Y")
        .ok_or(TrialError::MissingFrame("NECK_Y"))?;
    let mut data = Data::new(model);
    for _ in 0..8 {
        forward_kinematics(model, &mut data, q);
        let pose = update_frame_placement(model, &mut data, camera).to_isometry();
        let d = pose.inverse_transform_point(&nalgebra::Point3::from(*point));
        let yaw_error = d.y.atan2(d.x);
        let pitch_error = (-d.z).atan2((d.x * d.x + d.y * d.y).sqrt());
        for (j, error) in [(yaw, yaw_error), (pitch, pitch_error)] {
            let joint = &model.joints()[j];
            q[7 + j] = (q[7 + j] + error).clamp(joint.lower_limit, joint.upper_limit);
        }
    }
    Ok(())
}

/// The standing configuration at `start` looking at `gaze` (world).
pub fn standing_and_looking(
    model: &Model,
    start: &StartPose,
    gaze: &Vector3<f64>,
) -> Result<DVector<f64>, TrialError> {
    let mut q = standing_configuration(model, start);
    gaze_at(model, &mut q, gaze)?;
    Ok(q)
}

/// What the operator looks at: halfway between the lever's grip and the marker (both in view).
pub fn door_gaze_point(
    t_world_door: &Pose,
    door: &DoorKinematics,
    t_door_marker: &Pose,
) -> Vector3<f64> {
    let grip = t_world_door * door.grasp_in_object(0.0, 0.0);
    let marker = t_world_door * t_door_marker;
    0.5 * (grip.translation.vector + marker.translation.vector)
}

/// A demonstrator's or scripted operator's reach: minimum jerk from `start` to `goal` in
/// `duration` s, its path bent by `bulge` at mid-reach (`16 τ²(1 − τ)²`, zero at both ends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanReach {
    pub start: Pose,
    pub goal: Pose,
    pub duration: f64,
    pub bulge: Vector3<f64>,
}

impl HumanReach {
    /// A reach with a duration and a bulge drawn from `spec`'s ranges.
    pub fn draw(
        start: Pose,
        goal: Pose,
        spec: &DemonstrationSpec,
        rng: &mut ChaCha8Rng,
    ) -> HumanReach {
        let duration = uniform(rng, spec.duration_s.0, spec.duration_s.1);
        let bulge = Vector3::from_fn(|_, _| spec.bulge_sd_m * crate::random::standard_normal(rng));
        HumanReach {
            start,
            goal,
            duration,
            bulge,
        }
    }

    /// The hand at `t` s from the start (held at the goal afterwards), with its velocities.
    pub fn target(&self, t: f64) -> FrameTarget {
        let segment = MinimumJerkPose {
            start: self.start,
            end: self.goal,
            duration: self.duration,
        };
        let s = segment.sample(t);
        let tau = (t / self.duration).clamp(0.0, 1.0);
        let bump = 16.0 * tau * tau * (1.0 - tau) * (1.0 - tau);
        let dbump = if (0.0..1.0).contains(&tau) {
            32.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / self.duration
        } else {
            0.0
        };
        FrameTarget {
            position: Some(s.pose.translation.vector + self.bulge * bump),
            orientation: Some(s.pose.rotation),
            linear_velocity: s.linear_velocity + self.bulge * dbump,
            angular_velocity: s.angular_velocity,
        }
    }

    /// The hand's pose at `t`.
    pub fn pose(&self, t: f64) -> Pose {
        self.target(t).to_pose()
    }
}

fn palm_pose(model: &Model, data: &mut Data, q: &DVector<f64>, palm: FrameIndex) -> Pose {
    forward_kinematics(model, data, q);
    update_frame_placement(model, data, palm).to_isometry()
}

/// Records the demonstrations and learns the library (module documentation). `t_world_door`
/// is the door's pose in the simulation, `t_door_marker` its marker's, `starts` the scenario's
/// start poses, `hand` the opening hand.
#[allow(clippy::too_many_arguments)]
pub fn learn_door_tasks(
    model: &Model,
    door: &DoorKinematics,
    t_world_door: &Pose,
    t_door_marker: &Pose,
    template: &AffordanceTemplate,
    starts: &[StartPose],
    hand: Side,
    spec: &DemonstrationSpec,
) -> Result<DoorTaskLibrary, DoorTaskError> {
    if starts.is_empty() {
        return Err(DoorTaskError::NoStartPoses);
    }
    let palm = palm_frame(model, hand)?;
    let fingers = fingers_in_palm(model, palm);
    let ik_settings = IkSettings::default();
    let ticks_per_sample = (DOOR_SAMPLE_PERIOD / ik_settings.dt).round() as usize;
    let detector = MotionStartDetector::default();
    let gaze = door_gaze_point(t_world_door, door, t_door_marker);
    let to_door = t_world_door.inverse();
    let mut data = Data::new(model);
    let mut demonstrations = Vec::new();
    for task in DoorTask::ALL {
        let goal = t_world_door * door_task_goal(task, door, template, &fingers)?;
        for k in 0..spec.per_task {
            let mut rng =
                ChaCha8Rng::seed_from_u64(derive_seed(spec.seed, &[task.index() as u64, k as u64]));
            let base = &starts[k % starts.len()];
            let j = spec.position_jitter_m;
            let start = StartPose {
                name: format!("{}~{k}", base.name),
                position_m: [
                    base.position_m[0] + uniform(&mut rng, -j, j),
                    base.position_m[1] + uniform(&mut rng, -j, j),
                ],
                approach_yaw_rad: base.approach_yaw_rad
                    + uniform(&mut rng, -spec.yaw_jitter_rad, spec.yaw_jitter_rad),
            };
            let mut q = standing_and_looking(model, &start, &gaze)?;
            let reach =
                HumanReach::draw(palm_pose(model, &mut data, &q, palm), goal, spec, &mut rng);
            let mut ik =
                IkSolver::with_solver(model, ik_settings.clone(), ActiveSetQp::default(), &q)
                    .map_err(TrialError::from)?;
            let ticks = (reach.duration / ik_settings.dt).ceil() as usize;
            let mut recorded = Vec::with_capacity(ticks + 1);
            recorded.push(palm_pose(model, &mut data, &q, palm));
            for tick in 1..=ticks {
                let target = reach.target(tick as f64 * ik_settings.dt);
                let targets = palm_targets(hand, target);
                let output = ik.solve_tick(model, &q, &targets);
                q.copy_from(&output.q);
                recorded.push(palm_pose(model, &mut data, &q, palm));
            }
            let positions: Vec<Vector3<f64>> =
                recorded.iter().map(|p| p.translation.vector).collect();
            let first = detector
                .first_moving_sample(&positions, ik_settings.dt)
                .ok_or(DoorTaskError::NoMotion { task: task.name() })?;
            let palm_in_door = recorded[first..]
                .iter()
                .step_by(ticks_per_sample)
                .map(|p| to_door * p)
                .collect();
            demonstrations.push(DoorDemonstration {
                task,
                start,
                palm_in_door,
            });
        }
    }
    let options = LearnOptions {
        sample_period: DOOR_SAMPLE_PERIOD,
        ..LearnOptions::default()
    };
    let mut tasks = Vec::new();
    for task in DoorTask::ALL {
        let demos: Vec<DMatrix<f64>> = demonstrations
            .iter()
            .filter(|d| d.task == task)
            .map(|d| pose_rows(d.palm_in_door.iter().copied()))
            .collect();
        let model = PoseProMP::learn(ValueLayout::Pose, &demos, &options)
            .map_err(|source| DoorTaskError::Learn {
                task: task.name(),
                source,
            })?
            .model;
        tasks.push(LinkedTask {
            task: Task {
                name: task.name().to_string(),
                hand: model,
                goal_in_object: Some(door_task_goal(task, door, template, &fingers)?),
            },
            template: (task == DoorTask::OpenLever).then(|| template.clone()),
        });
    }
    Ok(DoorTaskLibrary {
        tasks,
        demonstrations,
        hand,
    })
}

/// The palm frame of `hand`.
pub fn palm_frame(model: &Model, hand: Side) -> Result<FrameIndex, TrialError> {
    let name = match hand {
        Side::Left => crate::control::ik::LEFT_PALM,
        Side::Right => crate::control::ik::RIGHT_PALM,
    };
    model
        .frame_index(name)
        .ok_or(TrialError::MissingFrame(name))
}
