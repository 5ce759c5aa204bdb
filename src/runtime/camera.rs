//! The head camera of a trial with the assistance (DESIGN §5.2): on each camera frame tick it
//! moves perception's occluders with the plant's boxes and observes the door's marker where
//! the ground truth puts it; the assistance reads only its estimate.

use rand_chacha::ChaCha8Rng;

use crate::perception::{FiducialEstimator, OccluderHandle, Occluders};
use crate::pose::Pose;
use crate::robot::FrameIndex;
use crate::sim::{Plant, WorldBox};

/// The head camera watching the door's marker, with the door's boxes as occluders.
pub(super) struct DoorCamera {
    frame: FrameIndex,
    estimator: FiducialEstimator,
    boxes: Vec<WorldBox>,
    occluders: Occluders,
    handles: Vec<OccluderHandle>,
}

impl DoorCamera {
    /// The camera at `frame` with `estimator` (fresh), occluded by the plant's world boxes.
    pub fn new(frame: FrameIndex, estimator: FiducialEstimator, plant: &dyn Plant) -> DoorCamera {
        let mut boxes: Vec<WorldBox> = Vec::new();
        plant.world_boxes_into(&mut boxes);
        let mut occluders = Occluders::new();
        let handles = boxes
            .iter()
            .map(|b| occluders.insert_box(&b.half_extents, &b.pose))
            .collect();
        DoorCamera {
            frame,
            estimator,
            boxes,
            occluders,
            handles,
        }
    }

    /// On a camera frame tick: moves the occluders with the plant's boxes and observes the
    /// marker on the leaf at `leaf_pose` (ground truth, from the runner).
    pub fn observe(
        &mut self,
        tick: u64,
        plant: &dyn Plant,
        leaf_pose: &Pose,
        rng: &mut ChaCha8Rng,
    ) {
        if !self.estimator.camera().is_frame_tick(tick) {
            return;
        }
        plant.world_boxes_into(&mut self.boxes);
        for (h, b) in self.handles.iter().zip(&self.boxes) {
            self.occluders.set_pose(*h, &b.pose);
        }
        let camera = plant.frame_pose(self.frame);
        self.estimator
            .observe(tick, &camera, leaf_pose, &self.occluders, rng);
    }

    /// Perception's current estimate of the door's pose (`None`: not seen).
    pub fn estimate(&self) -> Option<Pose> {
        self.estimator.estimate().map(|e| e.t_world_object)
    }
}
