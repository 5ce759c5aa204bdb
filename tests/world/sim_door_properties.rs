//! Laws of the door geometry and the grasp test, for every hinge side, swing and size:
//! the leaf turns about its hinge line (the hinge edge stays, the latch edge goes to the swing
//! side by `w sin θ`), the lever's grip end goes down when turned, and the grasp offset is
//! the distance to the nearest point of the grip segment, invariant under rigid motions.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use teleassist::scenario::{HingeSide, Opening};
use teleassist::sim::{DoorConfig, DoorGeometry, grasp_offset};

use crate::support::world;

fn door_strategy() -> impl Strategy<Value = teleassist::scenario::Door> {
    (
        prop::bool::ANY,
        prop::bool::ANY,
        0.6..1.2_f64,
        0.03..0.06_f64,
        0.08..0.15_f64,
        0.8..1.2_f64,
    )
        .prop_map(|(right, push, width, thickness, lever, height)| {
            let mut d = world::door_of(&world::scenario("scenarios/door-feasibility.toml"));
            d.hinge_side = if right {
                HingeSide::Right
            } else {
                HingeSide::Left
            };
            d.opening = if push { Opening::Push } else { Opening::Pull };
            d.width_m = width;
            d.thickness_m = thickness;
            d.lever_length_m = lever;
            d.handle_height_m = height;
            d
        })
}

proptest! {
    #[test]
    fn the_leaf_turns_about_its_hinge_toward_the_swing_side(
        door in door_strategy(),
        angle in 0.01..1.5_f64,
    ) {
        let g = DoorGeometry::new(&door, &DoorConfig::default()).expect("a valid door");
        let leaf = g.leaf_in_door(angle);
        let moved_hinge = leaf * g.hinge_point;
        prop_assert!((moved_hinge - g.hinge_point).norm() < 1e-12);
        let w = door.width_m;
        let hinge_y = g.hinge_point.y;
        let swing = match door.opening { Opening::Push => -1.0, Opening::Pull => 1.0 };
        let right = door.hinge_side == HingeSide::Right;
        prop_assert_eq!(hinge_y > 0.0, right, "the hinge on the file's side");
        // The latch edge on the hinge's face: `w` from the hinge line.
        let latch = Point3::new(g.hinge_point.x, -hinge_y, 0.0);
        let moved = leaf * latch;
        prop_assert!((swing * (moved.x - latch.x) - w * angle.sin()).abs() < 1e-9);
        // The lever's grip end goes down when turned.
        let turn = UnitQuaternion::from_scaled_axis(g.handle_axis * 0.3);
        let end = turn * g.grip_end;
        prop_assert!(end.z < -0.2 * door.lever_length_m);
    }

    #[test]
    fn the_grasp_offset_is_the_nearest_segment_point_and_rigid_invariant(
        a in prop::array::uniform3(-0.3..0.3_f64),
        b in prop::array::uniform3(-0.3..0.3_f64),
        p in prop::array::uniform3(-0.3..0.3_f64),
        r in prop::array::uniform3(-3.0..3.0_f64),
        motion in prop::array::uniform3(-3.0..3.0_f64),
        shift in prop::array::uniform3(-1.0..1.0_f64),
    ) {
        let (start, end) = (Point3::from(a), Point3::from(b));
        prop_assume!((end - start).norm() > 1e-3);
        let palm = Isometry3::from_parts(
            Translation3::from(Vector3::from(p)),
            UnitQuaternion::from_scaled_axis(Vector3::from(r)),
        );
        let offset = grasp_offset(&palm, &Vector3::x(), &start, &end);
        // No sampled point of the segment is nearer; the nearest sample is within the spacing.
        let n = 2000;
        let spacing = (end - start).norm() / n as f64;
        let nearest_sample = (0..=n)
            .map(|i| (start + (end - start) * (i as f64 / n as f64) - palm.translation.vector).coords.norm())
            .fold(f64::INFINITY, f64::min);
        prop_assert!(offset.distance_m <= nearest_sample + 1e-12);
        prop_assert!(nearest_sample - offset.distance_m <= spacing);
        prop_assert!((0.0..=std::f64::consts::FRAC_PI_2 + 1e-12).contains(&offset.angle_rad));
        let m = Isometry3::from_parts(
            Translation3::from(Vector3::from(shift)),
            UnitQuaternion::from_scaled_axis(Vector3::from(motion)),
        );
        let moved = grasp_offset(&(m * palm), &Vector3::x(), &(m * start), &(m * end));
        prop_assert!((moved.distance_m - offset.distance_m).abs() < 1e-9);
        prop_assert!((moved.angle_rad - offset.angle_rad).abs() < 1e-6);
    }
}
