//! Random doors within the ranges real doors span, as scenario files a user could have written
//! (`teleassist generate-doors`): the door of a base scenario (its frame pose, camera, noise and
//! time settings) with a new leaf, lever and latch, and three start poses placed from the new
//! geometry the way the committed door variants place theirs.
//!
//! What is drawn, uniformly and independently (per door, from its own seed):
//!
//! | quantity | range | source |
//! |---|---|---|
//! | handle height | 0.86–1.22 m | ADA 2010 §308.2: operable parts 34–48 in above the floor |
//! | leaf width | 0.76–1.07 m | 2'6"–3'6" leaves, the common US sizes (ADA §404.2.3 asks 32 in clear of a 36 in leaf) |
//! | lever length | 0.10–0.15 m | lever trims of 4–6 in |
//! | hinge side, opening | left or right, push or pull | either, equally |
//! | leaf mass | 15–45 kg | hollow-core (15–20 kg) to solid-core (35–45 kg) wood leaves |
//! | hinge damping | 0.5–5 N·m·s/rad | our choice around the feasibility door's 2 (no survey found) |
//! | hinge friction | 0.1–2 N·m | our choice around the feasibility door's 0.5 |
//! | unlatch angle | 0.35–0.60 rad | 20–35° of lever travel to retract the bolt, as lever locksets |
//! | lever travel | unlatch + 0.17 rad to 0.9 rad | 10° past the unlatch angle to about 50° |
//! | force to unlatch at the grip | 5–22.2 N | ADA 2010 §309.4: at most 5 lbf; the spring follows from it |
//!
//! The rest is the base scenario's door: height, thickness, backset, the marker (moved with the
//! handle: 0.28 m above it and 0.055 m toward the leaf's middle, as on the committed doors).
//!
//! Start poses (names `left`, `centre`, `right` by the world's y, as the committed files):
//! before a push door, 0.34 m from its face, 0.065, 0.285 and 0.485 m from the handle toward the
//! hinge, turned −0.3, 0 and 0.3 rad (`door-feasibility.toml`, `doors/left-hinge.toml`); beside a
//! pull door's latch edge, 0.395, 0.195 and 0 m beyond it, 0.55, 0.45 and 0.75 m from its face or
//! farther where the swing needs it (the validator's clearance plus 2 cm), turned 0.7, 0.5 and
//! 0.3 rad toward the door (`doors/pull.toml`). Every generated file validates without a warning
//! (a test draws hundreds); whether the robot can open each one is what `results/doors.md` asks.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::load::{START_POSE_DOOR_CLEARANCE_M, pose_of};
use super::schema::{Door, HingeSide, Opening, Scenario, StartPose, WorldObject};
use crate::random::uniform;

/// Handle height above the floor, m (ADA 2010 §308.2).
pub const HANDLE_HEIGHT_M: [f64; 2] = [0.86, 1.22];
/// Leaf width, m.
pub const LEAF_WIDTH_M: [f64; 2] = [0.76, 1.07];
/// Lever length, m.
pub const LEVER_LENGTH_M: [f64; 2] = [0.10, 0.15];
/// Leaf mass, kg.
pub const LEAF_MASS_KG: [f64; 2] = [15.0, 45.0];
/// Hinge damping, N·m·s/rad.
pub const HINGE_DAMPING: [f64; 2] = [0.5, 5.0];
/// Hinge friction, N·m.
pub const HINGE_FRICTION_N_M: [f64; 2] = [0.1, 2.0];
/// Lever angle at which the bolt is retracted, rad.
pub const UNLATCH_ANGLE_RAD: [f64; 2] = [0.35, 0.60];
/// Largest lever travel, rad (the smallest is the unlatch angle plus [`TRAVEL_PAST_UNLATCH_RAD`]).
pub const MAX_LEVER_TRAVEL_RAD: f64 = 0.9;
/// Lever travel beyond the unlatch angle at least, rad (10°).
pub const TRAVEL_PAST_UNLATCH_RAD: f64 = 0.17;
/// Force at the grip to reach the unlatch angle, N (ADA 2010 §309.4: ≤ 5 lbf).
pub const UNLATCH_FORCE_N: [f64; 2] = [5.0, 22.2];

/// Why a base scenario cannot carry generated doors.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GenerateError {
    #[error("the base scenario has no door")]
    NoDoor,
    #[error("the base scenario's door pose is not a valid pose")]
    BadPose,
}

/// Door `index` of the set drawn from `seed`, on the world of `base` (module docs).
pub fn generate_door(base: &Scenario, seed: u64, index: u64) -> Result<Scenario, GenerateError> {
    let mut rng = ChaCha8Rng::seed_from_u64(crate::random::derive_seed(seed, &[index]));
    let mut scenario = base.clone();
    let slot = scenario
        .objects
        .iter()
        .position(|o| matches!(o, WorldObject::Door(_)))
        .ok_or(GenerateError::NoDoor)?;
    // Only the first door stays: a generated world has one.
    scenario
        .objects
        .retain(|o| !matches!(o, WorldObject::Door(_)));
    let WorldObject::Door(mut door) = base.objects[slot].clone() else {
        return Err(GenerateError::NoDoor);
    };
    draw_door(&mut door, &mut rng);
    scenario.robot.start_poses = start_poses(&door)?;
    scenario.objects.insert(0, WorldObject::Door(door));
    Ok(scenario)
}

fn draw_door(door: &mut Door, rng: &mut ChaCha8Rng) {
    // Drawn to the millimetre (gram, milliradian): readable files, and the bounds, all given to
    // three decimals, still hold.
    let draw = |rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]| round_mm(uniform(rng, lo, hi));
    door.handle_height_m = draw(rng, HANDLE_HEIGHT_M);
    door.width_m = draw(rng, LEAF_WIDTH_M);
    door.lever_length_m = draw(rng, LEVER_LENGTH_M);
    door.hinge_side = if draw(rng, [0.0, 1.0]) < 0.5 {
        HingeSide::Left
    } else {
        HingeSide::Right
    };
    door.opening = if draw(rng, [0.0, 1.0]) < 0.5 {
        Opening::Push
    } else {
        Opening::Pull
    };
    door.leaf_mass_kg = draw(rng, LEAF_MASS_KG);
    door.hinge_damping_n_m_s_per_rad = draw(rng, HINGE_DAMPING);
    door.hinge_friction_n_m = draw(rng, HINGE_FRICTION_N_M);
    door.unlatch_angle_rad = draw(rng, UNLATCH_ANGLE_RAD);
    door.handle_range_rad = draw(
        rng,
        [
            door.unlatch_angle_rad + TRAVEL_PAST_UNLATCH_RAD,
            MAX_LEVER_TRAVEL_RAD,
        ],
    );
    let force = draw(rng, UNLATCH_FORCE_N);
    // Spring torque at the unlatch angle over the lever arm is the force at the grip.
    // Rounded down: the force stays within the ADA bound.
    door.handle_spring_stiffness_n_m_per_rad =
        (force * door.lever_length_m / door.unlatch_angle_rad * 1000.0).floor() / 1000.0;
    // The marker moves with the handle: above it, a little toward the leaf's middle.
    let handle_y = handle_y(door);
    let marker = &mut door.marker.pose.position_m;
    marker[1] = round_mm(handle_y - handle_y.signum() * 0.055);
    marker[2] = round_mm(door.handle_height_m + 0.28);
}

/// The handle's lateral coordinate in the door frame: at the latch edge, a backset in.
fn handle_y(door: &Door) -> f64 {
    let latch_y = match door.hinge_side {
        HingeSide::Right => -0.5 * door.width_m,
        HingeSide::Left => 0.5 * door.width_m,
    };
    latch_y - latch_y.signum() * door.handle_inset_m
}

/// Three start poses for `door` (module docs), in the world.
fn start_poses(door: &Door) -> Result<Vec<StartPose>, GenerateError> {
    let t_world_door = pose_of(&door.pose).ok_or(GenerateError::BadPose)?;
    // Door-frame +x is the approach side; +1 toward the hinge along y.
    let toward_hinge = match door.hinge_side {
        HingeSide::Right => 1.0,
        HingeSide::Left => -1.0,
    };
    let handle = handle_y(door);
    // (distance from the face, lateral door-frame y, yaw relative to facing the door), each
    // start's. The yaw's sign turns toward the handle's side for a pull door.
    let starts: Vec<(f64, f64, f64)> = match door.opening {
        Opening::Push => [0.065, 0.285, 0.485]
            .iter()
            .zip([-0.3, 0.0, 0.3])
            .map(|(&along, yaw)| (0.34, handle + toward_hinge * along, yaw * toward_hinge))
            .collect(),
        Opening::Pull => {
            let latch_edge = -toward_hinge * 0.5 * door.width_m;
            [
                (0.395_f64, 0.55_f64, 0.7_f64),
                (0.195, 0.45, 0.5),
                (0.0, 0.75, 0.3),
            ]
            .iter()
            .map(|&(beyond, x, yaw)| {
                let y = latch_edge - toward_hinge * beyond;
                // Outside the swing: the hinge at least w + clearance + 2 cm away.
                let from_hinge_y = (door.width_m + beyond).abs();
                let radius = door.width_m + START_POSE_DOOR_CLEARANCE_M + 0.02;
                let x_min = (radius * radius - from_hinge_y * from_hinge_y)
                    .max(0.0)
                    .sqrt();
                (x.max(x_min), y, -yaw * toward_hinge)
            })
            .collect()
        }
    };
    let mut poses: Vec<StartPose> = starts
        .into_iter()
        .map(|(x, y, yaw)| {
            let world = t_world_door.transform_point(&nalgebra::Point3::new(x, y, 0.0));
            // Facing the door is facing along the door's −x; the yaw turns from there.
            let facing = t_world_door.rotation * nalgebra::Vector3::new(-1.0, 0.0, 0.0);
            let yaw_facing = facing.y.atan2(facing.x);
            StartPose {
                name: String::new(),
                position_m: [round_mm(world.x), round_mm(world.y)],
                approach_yaw_rad: round_mm(wrap(yaw_facing + yaw)),
            }
        })
        .collect();
    // Named by the world's y, left the largest (as the committed files).
    poses.sort_by(|a, b| b.position_m[1].total_cmp(&a.position_m[1]));
    for (pose, name) in poses.iter_mut().zip(["left", "centre", "right"]) {
        pose.name = name.to_string();
    }
    Ok(poses)
}

fn round_mm(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;
    use crate::scenario::{load_scenario, parse_scenario_with_warnings};

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }

    fn base() -> Scenario {
        load_scenario(&root().join("scenarios/door-feasibility.toml")).expect("base scenario")
    }

    fn door_of(s: &Scenario) -> &Door {
        match &s.objects[0] {
            WorldObject::Door(d) => d,
            other => panic!("not a door: {other:?}"),
        }
    }

    fn within(x: f64, [lo, hi]: [f64; 2]) -> bool {
        (lo..=hi).contains(&x)
    }

    #[test]
    fn every_generated_door_validates_without_a_warning_and_reads_back_the_same() {
        let base = base();
        // Beside the base file: its relative URDF path resolves.
        let path = root().join("scenarios/generated-door.toml");
        let mut kinds = std::collections::BTreeSet::new();
        for index in 0..300 {
            let s = generate_door(&base, 7, index).expect("generated");
            let text = toml::to_string(&s).expect("TOML");
            let (read, warnings) = parse_scenario_with_warnings(&text, &path)
                .unwrap_or_else(|e| panic!("door {index} is refused: {e}\n{text}"));
            assert!(warnings.is_empty(), "door {index}: {warnings:?}\n{text}");
            assert_eq!(read, s, "door {index} does not read back");
            let d = door_of(&s);
            kinds.insert((format!("{:?}", d.hinge_side), format!("{:?}", d.opening)));
            assert!(within(d.handle_height_m, HANDLE_HEIGHT_M));
            assert!(within(d.width_m, LEAF_WIDTH_M));
            assert!(within(d.lever_length_m, LEVER_LENGTH_M));
            assert!(within(d.leaf_mass_kg, LEAF_MASS_KG));
            assert!(within(d.unlatch_angle_rad, UNLATCH_ANGLE_RAD));
            assert!(d.handle_range_rad >= d.unlatch_angle_rad + TRAVEL_PAST_UNLATCH_RAD - 1e-9);
            let force =
                d.handle_spring_stiffness_n_m_per_rad * d.unlatch_angle_rad / d.lever_length_m;
            assert!(
                force <= UNLATCH_FORCE_N[1] + 1e-9,
                "door {index}: {force} N"
            );
            let names = s.robot.start_pose_names();
            assert_eq!(names, ["left", "centre", "right"]);
            assert_eq!(s.objects.len(), 1);
        }
        assert_eq!(kinds.len(), 4, "every hinge side and opening: {kinds:?}");
    }

    #[test]
    fn a_door_is_its_seed_and_index_alone() {
        let base = base();
        let a = generate_door(&base, 3, 5).expect("door");
        assert_eq!(a, generate_door(&base, 3, 5).expect("door"));
        assert_ne!(a, generate_door(&base, 3, 6).expect("door"));
        assert_ne!(a, generate_door(&base, 4, 5).expect("door"));
    }

    #[test]
    fn the_start_poses_follow_the_committed_doors() {
        // A committed door's geometry places its starts where its file does (within the few
        // centimetres by which the files' hand-chosen numbers differ), turned the same.
        for file in [
            "scenarios/door-feasibility.toml",
            "scenarios/doors/left-hinge.toml",
            "scenarios/doors/pull.toml",
        ] {
            let committed = load_scenario(&root().join(file)).expect(file);
            let poses = start_poses(door_of(&committed)).expect("poses");
            for (got, want) in poses.iter().zip(&committed.robot.start_poses) {
                let off = (got.position_m[0] - want.position_m[0])
                    .hypot(got.position_m[1] - want.position_m[1]);
                assert_eq!(got.name, want.name, "{file}");
                assert!(off < 0.05, "{file} {}: {off} m away", got.name);
                assert!(
                    (got.approach_yaw_rad - want.approach_yaw_rad).abs() < 1e-9,
                    "{file} {}",
                    got.name
                );
            }
        }
    }

    #[test]
    fn a_base_without_a_door_is_an_error() {
        let mut base = base();
        base.objects.clear();
        assert_eq!(generate_door(&base, 1, 1), Err(GenerateError::NoDoor));
    }
}
