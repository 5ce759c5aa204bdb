//! What the two backends share: the feet and palms named by the settings, the commands any
//! backend holds (torques saturated at the effort limits, external wrenches, gripper
//! transitions), and the search for the lever nearest to a palm.

use nalgebra::{DVector, Isometry3, Vector3};

use super::grasp::grasp_offset;
use super::{
    DoorId, DoorState, GraspOffset, GripperCommand, PlantConfig, PlantError, Side, check_force,
    check_vector,
};
use crate::robot::{Force, FrameKind, Model, Se3};

/// A foot: the model body of its link and the sole frame on that body.
#[derive(Debug, Clone, Copy)]
pub(super) struct FootFrame {
    pub body: usize,
    pub sole_in_body: Se3,
}

/// The feet of `config.foot_links` with their `config.sole_frames`.
pub(super) fn foot_frames(
    model: &Model,
    config: &PlantConfig,
) -> Result<[FootFrame; 2], PlantError> {
    let foot = |link: &String, sole: &String| {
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
        Ok(FootFrame {
            body,
            sole_in_body: sole_frame.placement,
        })
    };
    let [left, right] = [0, 1].map(|i| foot(&config.foot_links[i], &config.sole_frames[i]));
    Ok([left?, right?])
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

    /// [`super::Plant::set_joint_torques`]: checked, then saturated at the effort limits.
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

    /// [`super::Plant::set_external_wrench`].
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

/// The closest lever to `palm` among `doors` (in door order) and its offset; ties go to the
/// lower door index, `None` without doors.
pub(super) fn nearest_lever(
    palm: &Isometry3<f64>,
    grasp_axis_in_palm: &Vector3<f64>,
    doors: impl Iterator<Item = DoorState>,
) -> Option<(DoorId, GraspOffset)> {
    let mut best: Option<(DoorId, GraspOffset)> = None;
    for (i, state) in doors.enumerate() {
        let offset = grasp_offset(palm, grasp_axis_in_palm, &state.grip_start, &state.grip_end);
        if best.is_none_or(|(_, b)| offset.distance_m < b.distance_m) {
            best = Some((DoorId(i), offset));
        }
    }
    best
}
