//! The ghost robot alone: a driver's targets streamed through the IK with no plant, as the
//! kinematics streaming previews them (DESIGN §6.2). The demonstrator records its
//! demonstrations this way: the ghost's frames, in the task's frame, are the recordings.

use std::ops::RangeInclusive;

use nalgebra::DVector;

use crate::assist::AssistState;
use crate::control::ik::{CHEST, palm_frame_name};
use crate::control::{ActiveSetQp, FrameTarget, IkError, IkSettings, IkSolver, IkTargets};
use crate::operator::{Command, DisplayedScene, Operator};
use crate::pose::Pose;
use crate::robot::{
    Data, FrameIndex, HEAD_CAMERA, MissingFrame, Model, forward_kinematics, update_frame_placement,
};
use crate::sim::Side;

/// Why the ghost could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum GhostError {
    #[error(transparent)]
    MissingFrame(#[from] MissingFrame),
    #[error("IK: {0}")]
    Ik(#[from] IkError),
}

/// The IK's ghost robot driven by an [`Operator`] (module documentation).
pub struct Ghost<'m> {
    model: &'m Model,
    ik: IkSolver<ActiveSetQp>,
    dt: f64,
    q: DVector<f64>,
    data: Data,
    hand: Side,
    palms: [FrameIndex; 2],
    chest: FrameIndex,
    eye: FrameIndex,
}

impl<'m> Ghost<'m> {
    /// The ghost at `q0`, streaming at `settings.dt`; `hand` is the operated hand (the palm its
    /// scene shows).
    pub fn new(
        model: &'m Model,
        settings: IkSettings,
        q0: &DVector<f64>,
        hand: Side,
    ) -> Result<Ghost<'m>, GhostError> {
        let frame = |name: &'static str| model.frame_index(name).ok_or(MissingFrame(name));
        let palms = [
            frame(palm_frame_name(Side::Left))?,
            frame(palm_frame_name(Side::Right))?,
        ];
        let chest = frame(CHEST)?;
        let eye = frame(HEAD_CAMERA)?;
        let dt = settings.dt;
        let ik = IkSolver::with_solver(model, settings, ActiveSetQp::default(), q0)?;
        let mut data = Data::new(model);
        forward_kinematics(model, &mut data, q0);
        Ok(Ghost {
            model,
            ik,
            dt,
            q: q0.clone(),
            data,
            hand,
            palms,
            chest,
            eye,
        })
    }

    /// The ghost's configuration.
    pub fn configuration(&self) -> &DVector<f64> {
        &self.q
    }

    /// The ghost's forward kinematics at its configuration (to read frames from).
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    /// A frame of the ghost at its configuration.
    pub fn frame_pose(&mut self, frame: FrameIndex) -> Pose {
        update_frame_placement(self.model, &mut self.data, frame).to_isometry()
    }

    /// What a display of the ghost shows at `t`.
    fn scene(&mut self, t: f64) -> DisplayedScene<'static> {
        let palms = self.palms.map(|f| self.frame_pose(f));
        let chest = self.frame_pose(self.chest);
        let eye = self.frame_pose(self.eye).translation.vector;
        DisplayedScene {
            time_s: t,
            eye,
            palm: palms[self.hand.index()],
            palms,
            chest,
            gripper_closed: false,
            door: Pose::identity(),
            lever_angle_rad: 0.0,
            leaf_angle_rad: 0.0,
            panel: AssistState::Disengaged,
            preview: None,
            preview_shown: 1.0,
        }
    }

    /// Streams `operator` for control ticks `ticks` (time `tick · dt`), each IK output becoming
    /// the ghost's configuration; after each tick `record` sees the model and the ghost's
    /// forward kinematics. Returns how many ticks the IK held instead of solving.
    pub fn stream(
        &mut self,
        operator: &mut dyn Operator,
        ticks: RangeInclusive<usize>,
        mut record: impl FnMut(&Model, &mut Data),
    ) -> usize {
        let mut holds = 0;
        let first = *ticks.start() as f64 * self.dt;
        operator.begin(&self.scene(first));
        for tick in ticks {
            let scene = self.scene(tick as f64 * self.dt);
            let targets = match operator.act(&scene) {
                Command::Stream { targets, .. } => targets,
                // No assistance on the ghost alone: the controller's hand is the palm target.
                Command::Controllers(input) => {
                    IkTargets::palm(self.hand, FrameTarget::pose(&input.hand))
                }
            };
            let output = self.ik.solve_tick(self.model, &self.q, &targets);
            holds += usize::from(output.is_hold());
            self.q.copy_from(&output.q);
            forward_kinematics(self.model, &mut self.data, &self.q);
            record(self.model, &mut self.data);
        }
        holds
    }
}
