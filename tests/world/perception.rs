//! Fiducial perception (DESIGN §5.2): no estimate when the marker is out of view, too far, too
//! oblique or occluded; the error statistics follow the scenario's noise formula; the filter
//! reduces variance as a first-order filter must; the override wins; same seed, same bits.

use nalgebra::{Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use teleassist::perception::{
    EstimateSource, FiducialEstimator, HiddenReason, Occluders, PerceptionError, PoseFilter,
    Visibility, door_leaf_box,
};
use teleassist::pose::{Pose, geodesic_angle, so3_exp, so3_log};
use teleassist::random::standard_normal;
use teleassist::scenario::{Door, Scenario, WorldObject, load_scenario};

use crate::support::root;

fn feasibility() -> Scenario {
    let path = root().join("scenarios/door-feasibility.toml");
    load_scenario(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn door_of(s: &Scenario) -> &Door {
    match &s.objects[0] {
        WorldObject::Door(d) => d,
        other => panic!("objects[0] is not a door: {other:?}"),
    }
}

fn pose_of(spec: &teleassist::scenario::PoseSpec) -> Pose {
    teleassist::scenario::pose_of(spec).expect("validated pose")
}

/// A camera at `eye` with its optical axis (camera X) toward `target` and camera Z up.
fn looking_at(eye: Point3<f64>, target: Point3<f64>) -> Pose {
    let x = (target - eye).normalize();
    let y = Vector3::z().cross(&x).normalize();
    let z = x.cross(&y);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Pose::from_parts(
        Translation3::from(eye.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// World pose of the feasibility door and of its marker.
struct World {
    scenario: Scenario,
    t_world_door: Pose,
    t_world_marker: Pose,
}

impl World {
    fn new(scenario: Scenario) -> Self {
        let door = door_of(&scenario);
        let t_world_door = pose_of(&door.pose);
        let t_world_marker = t_world_door * pose_of(&door.marker.pose);
        Self {
            scenario,
            t_world_door,
            t_world_marker,
        }
    }

    fn marker_centre(&self) -> Point3<f64> {
        Point3::from(self.t_world_marker.translation.vector)
    }

    /// A camera `d` from the marker centre, the line of sight turned by `theta` from the marker
    /// normal about world Z, looking at the centre.
    fn camera_at(&self, d: f64, theta: f64) -> Pose {
        let normal = self.t_world_marker.rotation * Vector3::x();
        let lateral = Vector3::z().cross(&normal);
        let eye = self.marker_centre() + d * (theta.cos() * normal + theta.sin() * lateral);
        looking_at(eye, self.marker_centre())
    }

    fn estimator(&self) -> FiducialEstimator {
        FiducialEstimator::for_door(&self.scenario, 0).expect("feasibility door")
    }
}

fn feasibility_world() -> World {
    World::new(feasibility())
}

/// One frame at tick 0 from `t_world_camera`.
fn one_frame(world: &World, t_world_camera: &Pose, occluders: &Occluders) -> (Visibility, bool) {
    let mut estimator = world.estimator();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let v = estimator
        .observe(0, t_world_camera, &world.t_world_door, occluders, &mut rng)
        .expect("tick 0 is a frame tick");
    (v, estimator.estimate().is_some())
}

fn assert_hidden(
    world: &World,
    t_world_camera: &Pose,
    occluders: &Occluders,
    reason: HiddenReason,
) {
    let (v, has_estimate) = one_frame(world, t_world_camera, occluders);
    assert_eq!(v, Visibility::NotVisible(reason));
    assert!(!has_estimate, "an estimate although {reason:?}");
}

fn assert_visible(world: &World, t_world_camera: &Pose, occluders: &Occluders) {
    let (v, has_estimate) = one_frame(world, t_world_camera, occluders);
    assert!(v.is_visible(), "{v:?}");
    assert!(has_estimate);
}

/// The camera rotated about its own Z (yaw) or Y (pitch) by `angle` after looking at the marker.
fn turned(camera: &Pose, axis: Vector3<f64>, angle: f64) -> Pose {
    camera * UnitQuaternion::from_scaled_axis(axis * angle)
}

#[test]
fn frame_tick_divisor_is_the_camera_period_in_base_ticks() {
    let world = feasibility_world();
    let estimator = world.estimator();
    // 31.25 Hz on a 1 ms tick: every 32nd tick.
    assert_eq!(estimator.tick_divisor(), 32);
    assert!((estimator.camera().period_s() - 0.032).abs() < 1e-15);
}

#[test]
fn no_frame_and_no_random_draw_between_camera_ticks() {
    let world = feasibility_world();
    let mut estimator = world.estimator();
    let camera = world.camera_at(1.5, 0.0);
    let occluders = Occluders::new();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for tick in 1..32 {
        assert_eq!(
            estimator.observe(tick, &camera, &world.t_world_door, &occluders, &mut rng),
            None
        );
    }
    assert_eq!(rng, ChaCha8Rng::seed_from_u64(3));
    assert!(estimator.visibility().is_none() && estimator.estimate().is_none());
    assert!(
        estimator
            .observe(32, &camera, &world.t_world_door, &occluders, &mut rng)
            .is_some()
    );
}

#[test]
fn marker_facing_the_camera_is_detected() {
    let world = feasibility_world();
    assert_visible(&world, &world.camera_at(1.5, 0.0), &Occluders::new());
}

#[test]
fn no_estimate_when_the_marker_is_beyond_the_horizontal_field_of_view() {
    let world = feasibility_world();
    let half = 0.5 * world.scenario.head_camera.horizontal_fov_rad;
    let camera = world.camera_at(2.0, 0.0);
    // The marker's half width subtends 0.075 / 2 ≈ 0.04 rad at 2 m.
    assert_visible(
        &world,
        &turned(&camera, Vector3::z(), half - 0.08),
        &Occluders::new(),
    );
    assert_hidden(
        &world,
        &turned(&camera, Vector3::z(), half + 0.01),
        &Occluders::new(),
        HiddenReason::OutOfView,
    );
    assert_hidden(
        &world,
        &turned(&camera, Vector3::z(), -half - 0.01),
        &Occluders::new(),
        HiddenReason::OutOfView,
    );
}

#[test]
fn no_estimate_when_the_marker_is_beyond_the_vertical_field_of_view() {
    let world = feasibility_world();
    let half = 0.5 * world.scenario.head_camera.vertical_fov_rad;
    let camera = world.camera_at(2.0, 0.0);
    assert_visible(
        &world,
        &turned(&camera, Vector3::y(), half - 0.08),
        &Occluders::new(),
    );
    // The horizontal FOV is wider: this pitch keeps the marker inside it horizontally.
    assert_hidden(
        &world,
        &turned(&camera, Vector3::y(), half + 0.01),
        &Occluders::new(),
        HiddenReason::OutOfView,
    );
}

#[test]
fn no_estimate_when_only_one_corner_leaves_the_view() {
    let world = feasibility_world();
    let half = 0.5 * world.scenario.head_camera.horizontal_fov_rad;
    // Centre inside by 0.01 rad, outer corners outside by ≈ 0.03 rad.
    let camera = turned(&world.camera_at(2.0, 0.0), Vector3::z(), half - 0.01);
    assert_hidden(&world, &camera, &Occluders::new(), HiddenReason::OutOfView);
}

#[test]
fn no_estimate_when_the_marker_is_behind_the_camera() {
    let world = feasibility_world();
    let camera = turned(
        &world.camera_at(1.5, 0.0),
        Vector3::z(),
        std::f64::consts::PI,
    );
    assert_hidden(&world, &camera, &Occluders::new(), HiddenReason::OutOfView);
}

#[test]
fn no_estimate_beyond_the_camera_range() {
    let world = feasibility_world();
    let range = world.scenario.head_camera.max_range_m;
    assert_visible(
        &world,
        &world.camera_at(range - 0.05, 0.0),
        &Occluders::new(),
    );
    assert_hidden(
        &world,
        &world.camera_at(range + 0.05, 0.0),
        &Occluders::new(),
        HiddenReason::TooFar,
    );
}

#[test]
fn no_estimate_beyond_the_maximum_viewing_angle() {
    let world = feasibility_world();
    let max = world.scenario.fiducial_noise.max_viewing_angle_rad;
    assert_visible(&world, &world.camera_at(1.5, max - 0.03), &Occluders::new());
    assert_hidden(
        &world,
        &world.camera_at(1.5, max + 0.03),
        &Occluders::new(),
        HiddenReason::TooOblique,
    );
    // From behind the marker (viewing angle > π/2).
    assert_hidden(
        &world,
        &world.camera_at(1.5, 2.5),
        &Occluders::new(),
        HiddenReason::TooOblique,
    );
}

#[test]
fn no_estimate_when_a_box_is_between_camera_and_marker() {
    let world = feasibility_world();
    let camera = world.camera_at(2.0, 0.0);
    let midway =
        Point3::from(0.5 * (camera.translation.vector + world.t_world_marker.translation.vector));
    let mut occluders = Occluders::new();
    // The door leaf itself does not hide its own marker from the front.
    let door = door_of(&world.scenario);
    let (leaf_half, t_door_leaf) = door_leaf_box(door);
    let leaf = occluders.insert_box(&leaf_half, &(world.t_world_door * t_door_leaf));
    assert_visible(&world, &camera, &occluders);
    let obstacle = occluders.insert_box(
        &Vector3::new(0.05, 0.05, 0.05),
        &Pose::from_parts(
            Translation3::from(midway.coords),
            UnitQuaternion::identity(),
        ),
    );
    assert_ne!(leaf, obstacle);
    assert_hidden(
        &world,
        &camera,
        &occluders,
        HiddenReason::Occluded { by: obstacle },
    );
    // Moved away through its handle, it no longer hides the marker.
    occluders.set_pose(
        obstacle,
        &Pose::from_parts(
            Translation3::from(midway.coords + Vector3::new(0.0, 0.0, 2.0)),
            UnitQuaternion::identity(),
        ),
    );
    assert_visible(&world, &camera, &occluders);
}

#[test]
fn a_box_hiding_a_single_corner_hides_the_marker() {
    let world = feasibility_world();
    let camera = world.camera_at(1.0, 0.0);
    let eye = Point3::from(camera.translation.vector);
    let corner = world.t_world_marker * Point3::new(0.0, 0.075, 0.075);
    let centre = world.marker_centre();
    // A 1 cm cube on the ray to one corner, 10 cm in front of the marker: the ray to the
    // centre passes ≥ 6 cm away from it.
    let at = corner + 0.1 * (eye - corner).normalize();
    assert!((at - centre).norm() > 0.1);
    let mut occluders = Occluders::new();
    let h = occluders.insert_box(
        &Vector3::new(0.005, 0.005, 0.005),
        &Pose::from_parts(Translation3::from(at.coords), UnitQuaternion::identity()),
    );
    assert_hidden(
        &world,
        &camera,
        &occluders,
        HiddenReason::Occluded { by: h },
    );
}

#[test]
fn reasons_are_reported_in_order_view_range_angle_occlusion() {
    let world = feasibility_world();
    let range = world.scenario.head_camera.max_range_m;
    // Too far and too oblique at once: the range is reported.
    assert_hidden(
        &world,
        &world.camera_at(range + 0.5, 1.45),
        &Occluders::new(),
        HiddenReason::TooFar,
    );
}

/// Sample statistics of `n` error vectors.
struct Stats {
    mean: Vector3<f64>,
    sd: Vector3<f64>,
    norm_mean: f64,
    norm_sd: f64,
}

fn stats(errors: &[Vector3<f64>]) -> Stats {
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<Vector3<f64>>() / n;
    let var = errors
        .iter()
        .map(|e| (e - mean).component_mul(&(e - mean)))
        .sum::<Vector3<f64>>()
        / (n - 1.0);
    let norms: Vec<f64> = errors.iter().map(|e| e.norm()).collect();
    let norm_mean = norms.iter().sum::<f64>() / n;
    let norm_var = norms.iter().map(|x| (x - norm_mean).powi(2)).sum::<f64>() / (n - 1.0);
    Stats {
        mean,
        sd: var.map(f64::sqrt),
        norm_mean,
        norm_sd: norm_var.sqrt(),
    }
}

/// Checks errors against an isotropic 3-D Gaussian of per-axis σ: per-axis mean (|m| ≤ 0.15 σ,
/// 4.7 standard errors at n = 1000), per-axis SD and the error magnitude's mean and SD
/// (Maxwell: 2σ√(2/π) and σ√(3 − 8/π)), each within 10 %.
fn assert_isotropic_gaussian(errors: &[Vector3<f64>], sigma: f64, what: &str) {
    let s = stats(errors);
    for axis in 0..3 {
        assert!(
            s.mean[axis].abs() <= 0.15 * sigma,
            "{what}: mean[{axis}] = {} for σ = {sigma}",
            s.mean[axis]
        );
        assert!(
            (s.sd[axis] / sigma - 1.0).abs() <= 0.1,
            "{what}: SD[{axis}] = {} for σ = {sigma}",
            s.sd[axis]
        );
    }
    let pi = std::f64::consts::PI;
    let norm_mean = 2.0 * sigma * (2.0 / pi).sqrt();
    let norm_sd = sigma * (3.0 - 8.0 / pi).sqrt();
    assert!(
        (s.norm_mean / norm_mean - 1.0).abs() <= 0.1,
        "{what}: mean |e| = {} expected {norm_mean}",
        s.norm_mean
    );
    assert!(
        (s.norm_sd / norm_sd - 1.0).abs() <= 0.1,
        "{what}: SD |e| = {} expected {norm_sd}",
        s.norm_sd
    );
}

/// Position and orientation errors of `n` unfiltered estimates from a fixed camera.
fn estimate_errors(
    world: &World,
    camera: &Pose,
    n: usize,
    seed: u64,
) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let mut estimator = world.estimator();
    let occluders = Occluders::new();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let divisor = estimator.tick_divisor();
    let mut position = Vec::with_capacity(n);
    let mut orientation = Vec::with_capacity(n);
    for k in 0..n as u64 {
        let v = estimator.observe(
            k * divisor,
            camera,
            &world.t_world_door,
            &occluders,
            &mut rng,
        );
        assert!(v.is_some_and(|v| v.is_visible()), "{v:?}");
        let estimate = estimator.estimate().expect("visible");
        assert_eq!(
            estimate.source,
            EstimateSource::Camera {
                frame_tick: k * divisor
            }
        );
        let t = estimate.t_world_marker;
        position.push(t.translation.vector - world.t_world_marker.translation.vector);
        orientation.push(so3_log(
            &(world.t_world_marker.rotation.inverse() * t.rotation),
        ));
    }
    (position, orientation)
}

#[test]
fn error_statistics_follow_the_configured_distance_and_angle_law() {
    let mut scenario = feasibility();
    scenario.fiducial_noise.filter_time_constant_s = 0.0; // the raw measurement model
    let world = World::new(scenario);
    let n = &world.scenario.fiducial_noise;
    // The scenario's law (schema.rs), written out here independently of the implementation:
    // σ = σ₁ · d² · (1 + 0.5 θ) for this file's exponent 2 and gain 0.5.
    assert_eq!(
        (n.distance_exponent, n.viewing_angle_gain_per_rad),
        (2.0, 0.5)
    );
    // A wrong exponent or gain moves σ by ≥ 1.4× in at least one of these three geometries.
    for (k, (d, theta)) in [(1.0, 0.0), (2.5, 0.0), (2.0, 0.8)].into_iter().enumerate() {
        let scale = d * d * (1.0 + 0.5 * theta);
        let (position, orientation) =
            estimate_errors(&world, &world.camera_at(d, theta), 1000, 100 + k as u64);
        let what = format!("d = {d} m, θ = {theta} rad");
        assert_isotropic_gaussian(
            &position,
            n.position_sigma_at_1m_m * scale,
            &format!("position at {what}"),
        );
        assert_isotropic_gaussian(
            &orientation,
            n.orientation_sigma_at_1m_rad * scale,
            &format!("orientation at {what}"),
        );
    }
}

#[test]
fn error_statistics_with_a_linear_distance_law() {
    let mut scenario = feasibility();
    scenario.fiducial_noise.filter_time_constant_s = 0.0;
    scenario.fiducial_noise.distance_exponent = 1.0;
    scenario.fiducial_noise.viewing_angle_gain_per_rad = 0.0;
    let world = World::new(scenario);
    let sigma = world.scenario.fiducial_noise.position_sigma_at_1m_m * 3.0;
    let (position, _) = estimate_errors(&world, &world.camera_at(3.0, 0.6), 1000, 7);
    assert_isotropic_gaussian(&position, sigma, "position, exponent 1, d = 3 m");
}

#[test]
fn object_pose_is_the_marker_pose_through_the_known_placement() {
    let world = feasibility_world();
    let mut estimator = world.estimator();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let camera = world.camera_at(1.5, 0.3);
    estimator.observe(0, &camera, &world.t_world_door, &Occluders::new(), &mut rng);
    let e = estimator.estimate().expect("visible");
    let t_door_marker = pose_of(&door_of(&world.scenario).marker.pose);
    let back = e.t_world_object * t_door_marker;
    assert!((back.translation.vector - e.t_world_marker.translation.vector).norm() < 1e-12);
    assert!(geodesic_angle(&back.rotation, &e.t_world_marker.rotation) < 1e-12);
    // And the object estimate is near the true door: σ at 1.5 m is under 1 cm.
    assert!(
        (e.t_world_object.translation.vector - world.t_world_door.translation.vector).norm() < 0.2
    );
}

#[test]
fn filter_restarts_after_a_long_loss_and_keeps_its_state_over_a_short_one() {
    let world = feasibility_world();
    let visible = world.camera_at(1.5, 0.0);
    let away = turned(&visible, Vector3::z(), std::f64::consts::PI);
    let occluders = Occluders::new();
    let divisor = world.estimator().tick_divisor();
    for (lost_frames, restarts) in [(3_u64, false), (20, true)] {
        let mut estimator = world.estimator();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut tick = 0;
        for _ in 0..10 {
            estimator.observe(tick, &visible, &world.t_world_door, &occluders, &mut rng);
            tick += divisor;
        }
        for _ in 0..lost_frames {
            estimator.observe(tick, &away, &world.t_world_door, &occluders, &mut rng);
            assert!(estimator.estimate().is_none());
            tick += divisor;
        }
        estimator.observe(tick, &visible, &world.t_world_door, &occluders, &mut rng);
        let estimate = estimator.estimate().expect("visible again").t_world_marker;
        let raw = *estimator.measurement().expect("measured");
        assert_eq!(estimate == raw, restarts, "lost for {lost_frames} frames");
    }
}

#[test]
fn override_replaces_the_estimate_until_cleared() {
    let world = feasibility_world();
    let mut estimator = world.estimator();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let occluders = Occluders::new();
    let dragged = world.t_world_door
        * Pose::from_parts(
            Translation3::new(0.05, -0.02, 0.01),
            so3_exp(&Vector3::new(0.0, 0.0, 0.1)),
        );
    let visible = world.camera_at(1.5, 0.0);
    let away = turned(&visible, Vector3::z(), std::f64::consts::PI);
    estimator.set_override(&dragged);
    for (k, camera) in [visible, away, visible].iter().enumerate() {
        estimator.observe(
            k as u64 * 32,
            camera,
            &world.t_world_door,
            &occluders,
            &mut rng,
        );
        let e = estimator.estimate().expect("override");
        assert_eq!(e.source, EstimateSource::Override);
        assert!((e.t_world_object.translation.vector - dragged.translation.vector).norm() < 1e-12);
        assert!(geodesic_angle(&e.t_world_object.rotation, &dragged.rotation) < 1e-12);
    }
    estimator.clear_override();
    let e = estimator.estimate().expect("camera sees the marker");
    assert_eq!(e.source, EstimateSource::Camera { frame_tick: 64 });
    estimator.observe(96, &away, &world.t_world_door, &occluders, &mut rng);
    assert!(estimator.estimate().is_none());
}

fn run_trial(world: &World, seed: u64) -> Vec<[f64; 7]> {
    let mut estimator = world.estimator();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut occluders = Occluders::new();
    let arm = occluders.insert_box(&Vector3::new(0.05, 0.05, 0.3), &Pose::identity());
    let mut out = Vec::new();
    for tick in 0..3000_u64 {
        // A camera sweeping sideways and an arm crossing the line of sight now and then.
        let theta = 1.4 * (tick as f64 * 1e-3).sin();
        let camera = world.camera_at(1.2 + 0.3 * (tick as f64 * 2e-3).cos(), theta);
        let eye = camera.translation.vector;
        let crossing = eye
            + 0.5 * (world.t_world_marker.translation.vector - eye)
            + Vector3::new(0.0, 0.4 * (tick as f64 * 5e-3).sin(), 0.0);
        occluders.set_pose(
            arm,
            &Pose::from_parts(Translation3::from(crossing), UnitQuaternion::identity()),
        );
        if estimator
            .observe(tick, &camera, &world.t_world_door, &occluders, &mut rng)
            .is_some()
            && let Some(e) = estimator.estimate()
        {
            let t = e.t_world_object;
            let q = t.rotation;
            out.push([
                t.translation.x,
                t.translation.y,
                t.translation.z,
                q.i,
                q.j,
                q.k,
                q.w,
            ]);
        }
    }
    out
}

#[test]
fn same_seed_gives_bit_identical_estimates() {
    let world = feasibility_world();
    let a = run_trial(&world, 42);
    let b = run_trial(&world, 42);
    let c = run_trial(&world, 43);
    assert!(
        a.len() > 10,
        "the sweep should see the marker: {} estimates",
        a.len()
    );
    let bits = |v: &[[f64; 7]]| -> Vec<u64> { v.iter().flatten().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn only_doors_carry_a_marker() {
    let path = root().join("scenarios/punch-rms.toml");
    let punch = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(
        FiducialEstimator::for_door(&punch, 0),
        Err(PerceptionError::NotADoor { index: 0 })
    ));
    assert!(matches!(
        FiducialEstimator::for_door(&feasibility(), 3),
        Err(PerceptionError::NoSuchObject { index: 3, count: 1 })
    ));
}

/// Variance of the filtered output around the fixed truth over `n` frames after a burn-in.
fn filtered_variance_ratio(
    alpha_tau_s: f64,
    period_s: f64,
    seed: u64,
    n: usize,
) -> (f64, f64, f64) {
    let mut filter = PoseFilter::new(alpha_tau_s, period_s);
    let sigma_p = 0.01;
    let sigma_o = 0.02;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut sq_p = 0.0;
    let mut sq_o = 0.0;
    // Burn-in: the initial state's weight (1−α)^k is below 1e-6 after this many frames.
    let burn_in = (14.0 / filter.smoothing_factor()).ceil() as usize;
    let mut normals = || {
        Vector3::new(
            standard_normal(&mut rng),
            standard_normal(&mut rng),
            standard_normal(&mut rng),
        )
    };
    for k in 0..burn_in + n {
        let z = Pose::from_parts(
            Translation3::from(normals() * sigma_p),
            so3_exp(&(normals() * sigma_o)),
        );
        let x = filter.filter(&z);
        if k >= burn_in {
            sq_p += x.translation.vector.norm_squared();
            sq_o += so3_log(&x.rotation).norm_squared();
        }
    }
    let var_p = sq_p / (3 * n) as f64;
    let var_o = sq_o / (3 * n) as f64;
    (
        var_p / (sigma_p * sigma_p),
        var_o / (sigma_o * sigma_o),
        filter.stationary_variance_ratio(),
    )
}

proptest! {
    /// A first-order filter's stationary output variance is α / (2 − α) of its white input's.
    #[test]
    fn filter_variance_is_the_first_order_ratio(tau in 0.02_f64..0.3, seed in any::<u64>()) {
        let (ratio_p, ratio_o, expected) = filtered_variance_ratio(tau, 0.032, seed, 50_000);
        prop_assert!((ratio_p / expected - 1.0).abs() < 0.1, "position {ratio_p} vs {expected}");
        prop_assert!((ratio_o / expected - 1.0).abs() < 0.1, "orientation {ratio_o} vs {expected}");
        prop_assert!(expected < 1.0);
    }

    /// After a step to a constant pose, the remaining offset decays as (1 − α)^k, the
    /// first-order step response, in position and in angle.
    #[test]
    fn filter_step_response_decays_geometrically(
        tau in 0.0_f64..1.0,
        k in 1_usize..60,
        offset in prop::array::uniform3(-1.0_f64..1.0),
        angle in prop::array::uniform3(-1.0_f64..1.0),
    ) {
        let mut filter = PoseFilter::new(tau, 0.032);
        let alpha = filter.smoothing_factor();
        let start = Pose::identity();
        let target = Pose::from_parts(Translation3::from(Vector3::from(offset)), so3_exp(&Vector3::from(angle)));
        filter.filter(&start);
        let mut x = start;
        for _ in 0..k {
            x = filter.filter(&target);
        }
        let remaining = (1.0 - alpha).powi(k as i32);
        let p_err = x.translation.vector - target.translation.vector * (1.0 - remaining);
        prop_assert!(p_err.norm() < 1e-9, "{p_err}");
        let angle_left = geodesic_angle(&x.rotation, &target.rotation);
        let angle0 = Vector3::from(angle).norm();
        prop_assert!((angle_left - remaining * angle0).abs() < 1e-9, "{angle_left} vs {}", remaining * angle0);
    }
}

#[test]
fn zero_time_constant_passes_measurements_through() {
    let filter = PoseFilter::new(0.0, 0.032);
    assert_eq!(filter.smoothing_factor(), 1.0);
    assert_eq!(filter.stationary_variance_ratio(), 1.0);
}

#[test]
fn estimator_smooths_by_the_first_order_ratio() {
    // The feasibility scenario's τ = 0.1 s at 32 ms frames: α = 1 − e^−0.32 ≈ 0.274,
    // variance ratio ≈ 0.159.
    let world = feasibility_world();
    let mut estimator = world.estimator();
    let alpha = estimator.filter().smoothing_factor();
    assert!((alpha - (1.0 - (-0.32_f64).exp())).abs() < 1e-12);
    let camera = world.camera_at(2.0, 0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let occluders = Occluders::new();
    let truth = world.t_world_marker.translation.vector;
    let (mut raw, mut smooth) = (0.0, 0.0);
    let frames = 20_000_u64;
    for k in 0..frames + 100 {
        estimator.observe(k * 32, &camera, &world.t_world_door, &occluders, &mut rng);
        if k >= 100 {
            raw += (estimator.measurement().expect("visible").translation.vector - truth)
                .norm_squared();
            smooth += (estimator
                .estimate()
                .expect("visible")
                .t_world_marker
                .translation
                .vector
                - truth)
                .norm_squared();
        }
    }
    let ratio = smooth / raw;
    let expected = alpha / (2.0 - alpha);
    assert!(
        (ratio / expected - 1.0).abs() < 0.1,
        "{ratio} vs {expected}"
    );
}

proptest! {
    /// The detector's decision equals an independent statement of the rules: every corner
    /// within ±h/2 and ±v/2 in angle (atan2 form, not the implementation's tangent form),
    /// the centre within range, the viewing angle below the maximum (acos of the normal's
    /// dot product with the unit line of sight); no occluders here.
    #[test]
    fn visibility_follows_the_stated_rules(
        eye in prop::array::uniform3(-1.0_f64..1.0),
        yaw in -1.5_f64..1.5,
        pitch in -0.8_f64..0.8,
        roll in -0.3_f64..0.3,
    ) {
        let world = feasibility_world();
        let cam = &world.scenario.head_camera;
        let max_angle = world.scenario.fiducial_noise.max_viewing_angle_rad;
        // Eyes spread over a 5 m × 6 m × 2 m block on the approach side of the door (x < 2).
        let eye = Point3::new(1.9 - 2.5 * (eye[0] + 1.0), 3.0 * eye[1], 1.25 + eye[2]);
        let towards = looking_at(eye, world.marker_centre());
        let camera = towards * UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let (v, has_estimate) = one_frame(&world, &camera, &Occluders::new());
        prop_assert_eq!(v.is_visible(), has_estimate);

        let corners_in_view = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)].iter().all(|(a, b)| {
            let corner = world.t_world_marker * Point3::new(0.0, 0.075 * a, 0.075 * b);
            let p = camera.inverse_transform_point(&corner);
            p.x > 0.0
                && p.y.atan2(p.x).abs() <= 0.5 * cam.horizontal_fov_rad
                && p.z.atan2(p.x).abs() <= 0.5 * cam.vertical_fov_rad
        });
        let to_eye = eye - world.marker_centre();
        let in_range = to_eye.norm() <= cam.max_range_m;
        let normal = world.t_world_marker.rotation * Vector3::x();
        let angle = normal.dot(&to_eye.normalize()).clamp(-1.0, 1.0).acos();
        let expected = if !corners_in_view {
            Some(HiddenReason::OutOfView)
        } else if !in_range {
            Some(HiddenReason::TooFar)
        } else if angle >= max_angle {
            Some(HiddenReason::TooOblique)
        } else {
            None
        };
        match (expected, v) {
            (None, Visibility::Visible { distance_m, viewing_angle_rad }) => {
                prop_assert!((distance_m - to_eye.norm()).abs() < 1e-12);
                prop_assert!((viewing_angle_rad - angle).abs() < 1e-9);
            }
            (Some(reason), Visibility::NotVisible(got)) => prop_assert_eq!(reason, got),
            (expected, got) => prop_assert!(false, "expected {:?}, got {:?}", expected, got),
        }
    }
}

#[test]
fn the_leaf_does_not_hide_a_marker_printed_flush_on_it() {
    let mut scenario = feasibility();
    let WorldObject::Door(door) = &mut scenario.objects[0] else {
        panic!("a door")
    };
    door.marker.pose.position_m[0] = 0.5 * door.thickness_m;
    let world = World::new(scenario);
    let (leaf_half, t_door_leaf) = door_leaf_box(door_of(&world.scenario));
    let mut occluders = Occluders::new();
    occluders.insert_box(&leaf_half, &(world.t_world_door * t_door_leaf));
    for theta in [0.0, 0.6, 1.25] {
        assert_visible(&world, &world.camera_at(1.5, theta), &occluders);
    }
}
