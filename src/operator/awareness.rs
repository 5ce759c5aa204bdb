//! The operator's situational awareness (DESIGN §7): what it believes about the remote scene.
//!
//! The operator sees the door and the robot's hand through the robot's head camera. Every point
//! of that view is misjudged the same way (a far-field error `E(p)`):
//!
//! - its depth along the line of sight is underestimated — perceived distance is `β·d` of the
//!   true `d` (Renner, Velichkovsky & Helmert 2013: about 74 % in virtual environments);
//! - and scattered by noise of SD `noise_per_metre · d` along the line of sight and a third of
//!   that across it, its directions drawn once per operator and trial (a person's misjudgement
//!   is persistent: looking again does not redraw it).
//!
//! The operator moves the robot's hand by what it sees of the offset between hand and object,
//! so what matters is the error of that offset: `E(object) − E(hand)` — large while the hand is
//! far (a first reach undershoots by about `1 − β` of its depth), small once the hand is beside
//! the object, where the same misjudgement shifts both. Close to the object the offset is seen
//! directly and only a residual of SD `contact_judgement_m` along the line of sight (a third
//! across) remains: with `s = min(1, |hand − object| / near_hand_shrink_distance_m)`,
//! the belief's error is `s·(E(object) − E(hand)) + (1 − s)·e_contact`.
//!
//! After a failed attempt the operator has seen its error and corrects the fraction
//! `learning_rate` of it: a missed grasp scales both noise terms by `1 − learning_rate` and
//! moves the depth fraction toward the truth, `β ← β + learning_rate·(1 − β)` (so the whole error
//! scales by `1 − learning_rate`); a push against a door that stayed latched moves the believed
//! turn toward the lever's full travel, `f ← f + learning_rate·(1 − f)`. The latch itself is never
//! seen.

use nalgebra::Vector3;
use rand::Rng;

use super::profile::AwarenessParams;
use crate::random::standard_normal;

/// Noise across the line of sight, as a fraction of the noise along it (depth judgements from
/// a remote camera view are poorer than direction judgements; our choice).
pub const LATERAL_NOISE_RATIO: f64 = 1.0 / 3.0;

/// One operator's belief of the remote scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Awareness {
    params: AwarenessParams,
    /// Current perceived-to-true distance ratio (starts at the operator's bias, learns).
    depth_fraction: f64,
    /// Scale of both noise terms (1 at the start, shrinks after missed grasps).
    noise_scale: f64,
    /// Standard normal draws of the far noise: along the line of sight, then two across.
    far_draw: Vector3<f64>,
    /// Standard normal draws of the contact residual, same order.
    contact_draw: Vector3<f64>,
    /// Fraction of the lever's travel the operator turns it by.
    turn_fraction: f64,
}

impl Awareness {
    /// The belief of an operator with `params`; draws its persistent misjudgement from `rng`
    /// (six standard normals, far then contact).
    pub fn new(params: AwarenessParams, rng: &mut impl Rng) -> Awareness {
        let mut draw = || {
            Vector3::new(
                standard_normal(rng),
                standard_normal(rng),
                standard_normal(rng),
            )
        };
        let far_draw = draw();
        let contact_draw = draw();
        Awareness {
            params,
            depth_fraction: params.depth_bias_fraction,
            noise_scale: 1.0,
            far_draw,
            contact_draw,
            turn_fraction: params.unlatch_turn_fraction,
        }
    }

    pub fn params(&self) -> &AwarenessParams {
        &self.params
    }

    /// Perceived-to-true distance ratio now.
    pub fn depth_fraction(&self) -> f64 {
        self.depth_fraction
    }

    /// Fraction of the lever's travel the operator would turn it by now.
    pub fn turn_fraction(&self) -> f64 {
        self.turn_fraction
    }

    /// Where the operator believes the scene point `truth` is, relative to the robot's hand at
    /// `hand`, seen from `eye` (world positions).
    pub fn believed_point(
        &self,
        truth: &Vector3<f64>,
        eye: &Vector3<f64>,
        hand: &Vector3<f64>,
    ) -> Vector3<f64> {
        truth + self.error(truth, eye, hand)
    }

    /// The far-field misjudgement of the scene point `truth` seen from `eye` (module
    /// documentation): depth bias and distance-proportional noise.
    pub fn far_error(&self, truth: &Vector3<f64>, eye: &Vector3<f64>) -> Vector3<f64> {
        let ray = truth - eye;
        let distance = ray.norm();
        let Some(along) = ray.try_normalize(1e-9) else {
            return Vector3::zeros();
        };
        -along * ((1.0 - self.depth_fraction) * distance)
            + spread(&along, &self.far_draw)
                * (self.noise_scale * self.params.noise_per_metre * distance)
    }

    /// The error of the belief of `truth` relative to the robot's hand at `hand`, seen from
    /// `eye` (module documentation): what the operator gets wrong when it moves the hand there.
    pub fn error(
        &self,
        truth: &Vector3<f64>,
        eye: &Vector3<f64>,
        hand: &Vector3<f64>,
    ) -> Vector3<f64> {
        let Some(along) = (truth - eye).try_normalize(1e-9) else {
            return Vector3::zeros();
        };
        let far = self.far_error(truth, eye) - self.far_error(hand, eye);
        let contact = spread(&along, &self.contact_draw)
            * (self.noise_scale * self.params.contact_judgement_m);
        let s = ((hand - truth).norm() / self.params.near_hand_shrink_distance_m).min(1.0);
        far * s + contact * (1.0 - s)
    }

    /// The operator saw its hand close beside the grip: it corrects `learning_rate` of its
    /// misjudgement.
    pub fn learn_from_missed_grasp(&mut self) {
        let rate = self.params.learning_rate;
        self.noise_scale *= 1.0 - rate;
        self.depth_fraction += rate * (1.0 - self.depth_fraction);
    }

    /// The door stayed latched after the turn: the operator turns farther next time.
    pub fn learn_from_latched_push(&mut self) {
        self.turn_fraction += self.params.learning_rate * (1.0 - self.turn_fraction);
    }
}

/// Standard normal draws (along, across, across) laid along `along` (unit) and across it, the
/// across part scaled by [`LATERAL_NOISE_RATIO`].
fn spread(along: &Vector3<f64>, draw: &Vector3<f64>) -> Vector3<f64> {
    let (across_1, across_2) = perpendiculars(along);
    along * draw.x + (across_1 * draw.y + across_2 * draw.z) * LATERAL_NOISE_RATIO
}

/// Two unit vectors completing `axis` (unit) to a right-handed orthonormal frame, chosen
/// continuously away from the world's vertical (the line of sight is never vertical here).
fn perpendiculars(axis: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if axis.z.abs() < 0.9 {
        Vector3::z()
    } else {
        Vector3::x()
    };
    let first = helper.cross(axis).normalize();
    (first, axis.cross(&first))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perpendiculars_complete_an_orthonormal_frame() {
        for axis in [
            Vector3::x(),
            Vector3::new(0.3, -0.2, -0.9).normalize(),
            Vector3::z(),
        ] {
            let (a, b) = perpendiculars(&axis);
            assert!(a.dot(&axis).abs() < 1e-12 && b.dot(&axis).abs() < 1e-12);
            assert!(a.dot(&b).abs() < 1e-12);
            assert!((a.norm() - 1.0).abs() < 1e-12 && (b.norm() - 1.0).abs() < 1e-12);
            assert!((axis.cross(&a) - b).norm() < 1e-12);
        }
    }
}
