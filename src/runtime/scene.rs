//! What a trial keeps for looking at afterwards: the 50 Hz time history ([`TrialSample`]) and,
//! for an MCAP recording, the scene per history sample ([`SceneTrack`]): the robot's measured
//! configuration, the IK ghost's configuration, the door's leaf and handle poses, the
//! operator's input, and each distinct preview (ghost joint trajectory, palm spline,
//! reference). Buffers are sized before the tick loop, so sampling allocates nothing.

use crate::assist::{AssistState, OperatorInput, Preview};
use crate::pose::Pose;
use crate::sim::DoorState;

/// History samples are kept every this many base ticks (50 Hz at 1 ms).
pub const HISTORY_EVERY_TICKS: u64 = 20;
/// One sample of the time history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialSample {
    pub time_s: f64,
    /// The operator's tracked hand.
    pub hand: Pose,
    /// The palm the robot was commanded to.
    pub palm_target: Pose,
    /// The robot's measured palm.
    pub palm: Pose,
    /// The ghost robot's palm (the IK's output, which the whole-body controller tracks).
    pub ghost_palm: Pose,
    pub state: AssistState,
    pub gripper_closed: bool,
    pub lever_angle_rad: f64,
    pub leaf_angle_rad: f64,
    pub latched: bool,
    /// The blending weight at the play head ([`crate::assist::Autonomy::blend_weight`]).
    pub blend_weight: Option<f64>,
    /// CoM and centre of pressure against the support polygon, and the external wrench
    /// besides the feet ([`crate::runtime::BalanceSample`]).
    pub balance: super::balance::BalanceSample,
}

/// Previews whose buffers are reserved before the trial (a trial shows one or two).
pub const RESERVED_PREVIEWS: usize = 8;
/// Samples per preview reserved before the trial (more only grow the buffers).
pub const RESERVED_PREVIEW_SAMPLES: usize = 256;

/// One distinct preview the trial showed, as spans of [`SceneTrack`]'s flat buffers.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PlanSpan {
    poses_start: usize,
    spline_len: usize,
    reference_len: usize,
    q_start: usize,
    q_samples: usize,
}

/// The scene part of a trial's recording, one entry per history sample (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneTrack {
    nq: usize,
    robot_q: Vec<f64>,
    ghost_q: Vec<f64>,
    leaf: Vec<Pose>,
    handle: Vec<Pose>,
    inputs: Vec<OperatorInput>,
    /// Per sample: the preview the autonomy held (index into `plans`).
    plan_of_sample: Vec<Option<u32>>,
    plans: Vec<PlanSpan>,
    /// Per plan: its palm spline, then its reference.
    plan_poses: Vec<Pose>,
    /// Per plan: the ghost's joint trajectory, `nq` values per sample.
    plan_q: Vec<f64>,
}

impl SceneTrack {
    /// Buffers for `samples` samples of a robot with `nq` coordinates.
    pub fn with_capacity(nq: usize, samples: usize) -> SceneTrack {
        let plan_samples = RESERVED_PREVIEWS * RESERVED_PREVIEW_SAMPLES;
        SceneTrack {
            nq,
            robot_q: Vec::with_capacity(nq * samples),
            ghost_q: Vec::with_capacity(nq * samples),
            leaf: Vec::with_capacity(samples),
            handle: Vec::with_capacity(samples),
            inputs: Vec::with_capacity(samples),
            plan_of_sample: Vec::with_capacity(samples),
            plans: Vec::with_capacity(RESERVED_PREVIEWS),
            plan_poses: Vec::with_capacity(2 * plan_samples),
            plan_q: Vec::with_capacity(nq * plan_samples),
        }
    }

    /// Keeps one sample. `preview`: the autonomy's preview and reference, if it holds one.
    /// Allocates nothing while the reserved capacity lasts (a new preview is copied once).
    pub fn push(
        &mut self,
        robot_q: &[f64],
        ghost_q: &[f64],
        door: &DoorState,
        input: &OperatorInput,
        preview: Option<(&Preview, &[Pose])>,
    ) {
        debug_assert_eq!(robot_q.len(), self.nq);
        debug_assert_eq!(ghost_q.len(), self.nq);
        self.robot_q.extend_from_slice(robot_q);
        self.ghost_q.extend_from_slice(ghost_q);
        self.leaf.push(door.leaf_pose);
        self.handle.push(door.handle_pose);
        self.inputs.push(*input);
        let plan = preview.map(|(p, reference)| self.plan_index(p, reference));
        self.plan_of_sample.push(plan);
    }

    /// The index of this preview among the kept ones, keeping it if it is new (the autonomy
    /// makes a new preview per recognition; comparing its spline tells them apart).
    fn plan_index(&mut self, preview: &Preview, reference: &[Pose]) -> u32 {
        if let Some(last) = self.plans.len().checked_sub(1) {
            let span = self.plans[last];
            let spline = &self.plan_poses[span.poses_start..span.poses_start + span.spline_len];
            let same_q = span.q_samples == preview.joint_trajectory.len();
            if same_q && spline == preview.palm_spline.as_slice() {
                return last as u32;
            }
        }
        let span = PlanSpan {
            poses_start: self.plan_poses.len(),
            spline_len: preview.palm_spline.len(),
            reference_len: reference.len(),
            q_start: self.plan_q.len(),
            q_samples: preview.joint_trajectory.len(),
        };
        self.plan_poses.extend_from_slice(&preview.palm_spline);
        self.plan_poses.extend_from_slice(reference);
        for q in &preview.joint_trajectory {
            // A configuration of another size would misalign the buffer: pad or cut to nq.
            let n = q.len().min(self.nq);
            self.plan_q.extend_from_slice(&q.as_slice()[..n]);
            self.plan_q.extend(std::iter::repeat_n(0.0, self.nq - n));
        }
        self.plans.push(span);
        (self.plans.len() - 1) as u32
    }

    /// Samples kept.
    pub fn len(&self) -> usize {
        self.leaf.len()
    }

    pub fn is_empty(&self) -> bool {
        self.leaf.is_empty()
    }

    /// Coordinates per configuration.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// The robot's measured configuration at sample `i`.
    pub fn robot_q(&self, i: usize) -> &[f64] {
        &self.robot_q[i * self.nq..(i + 1) * self.nq]
    }

    /// The IK ghost's configuration at sample `i`.
    pub fn ghost_q(&self, i: usize) -> &[f64] {
        &self.ghost_q[i * self.nq..(i + 1) * self.nq]
    }

    /// Door leaf and handle poses (world) at sample `i`.
    pub fn door_poses(&self, i: usize) -> (Pose, Pose) {
        (self.leaf[i], self.handle[i])
    }

    /// The operator's input at sample `i`.
    pub fn input(&self, i: usize) -> &OperatorInput {
        &self.inputs[i]
    }

    /// The preview the autonomy held at sample `i` (an index of [`SceneTrack::plan_count`]).
    pub fn plan_at(&self, i: usize) -> Option<usize> {
        self.plan_of_sample[i].map(|p| p as usize)
    }

    /// Distinct previews kept.
    pub fn plan_count(&self) -> usize {
        self.plans.len()
    }

    /// Preview `p`'s palm spline (what the gray ghost's palm follows).
    pub fn plan_spline(&self, p: usize) -> &[Pose] {
        let s = self.plans[p];
        &self.plan_poses[s.poses_start..s.poses_start + s.spline_len]
    }

    /// Preview `p`'s reference (the conditioned ProMP and the template).
    pub fn plan_reference(&self, p: usize) -> &[Pose] {
        let s = self.plans[p];
        let start = s.poses_start + s.spline_len;
        &self.plan_poses[start..start + s.reference_len]
    }

    /// Samples of preview `p`'s ghost joint trajectory.
    pub fn plan_samples(&self, p: usize) -> usize {
        self.plans[p].q_samples
    }

    /// Sample `k` of preview `p`'s ghost joint trajectory.
    pub fn plan_q(&self, p: usize, k: usize) -> &[f64] {
        let s = self.plans[p];
        let start = s.q_start + k * self.nq;
        &self.plan_q[start..start + self.nq]
    }
}
