//! Recognition and conditioning in the estimated object frame (paper §II-B–D, DESIGN §5.5).

use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use teleassist::assist::predict::{PredictOptions, Prediction, Task, predict};
use teleassist::pose::{Pose, geodesic_angle, pose_from_parts};
use teleassist::promp::phase::observation_count;
use teleassist::promp::synthetic::{ReachSpec, reach_demonstrations};
use teleassist::promp::{LearnOptions, PoseProMP, ValueLayout};

const PERIOD: f64 = 0.05;

fn pose_at(demo: &DMatrix<f64>, t: usize) -> Pose {
    let q = nalgebra::Quaternion::new(demo[(t, 6)], demo[(t, 3)], demo[(t, 4)], demo[(t, 5)]);
    pose_from_parts(
        Vector3::new(demo[(t, 0)], demo[(t, 1)], demo[(t, 2)]),
        UnitQuaternion::from_quaternion(q),
    )
}

/// Door reaches from the left and from the right: the same reaches with their start moved
/// 0.3 m to one side (handle frame ±Y), the offset fading out along the motion so that both end
/// on the handle. Two tasks linked to the same object whose first motions differ.
fn from_side(demo: &DMatrix<f64>, side: f64) -> DMatrix<f64> {
    let mut out = demo.clone();
    let last = (demo.nrows() - 1) as f64;
    for t in 0..demo.nrows() {
        let remaining = 1.0 - t as f64 / last;
        out[(t, 1)] += side * 0.3 * remaining;
    }
    out
}

/// Task 0 starts from +Y, task 1 from −Y; demonstration k goes to task k mod 2.
fn sided(demos: &[DMatrix<f64>]) -> Vec<(usize, DMatrix<f64>)> {
    demos
        .iter()
        .enumerate()
        .map(|(k, d)| (k % 2, from_side(d, if k % 2 == 0 { 1.0 } else { -1.0 })))
        .collect()
}

fn reaches(seed: u64, count: usize) -> Vec<DMatrix<f64>> {
    let spec = ReachSpec {
        count,
        sample_period: PERIOD,
        ..ReachSpec::default()
    };
    reach_demonstrations(&spec, &mut ChaCha8Rng::seed_from_u64(seed))
}

fn library() -> Vec<Task> {
    let demos = sided(&reaches(11, 40));
    let of_task = |task| -> Vec<DMatrix<f64>> {
        demos
            .iter()
            .filter(|(t, _)| *t == task)
            .map(|(_, d)| d.clone())
            .collect()
    };
    let (left, right) = (of_task(0), of_task(1));
    let options = LearnOptions {
        sample_period: PERIOD,
        ..LearnOptions::default()
    };
    [("from-left", left), ("from-right", right)]
        .into_iter()
        .map(|(name, demos)| Task {
            name: name.into(),
            hand: PoseProMP::learn(ValueLayout::Pose, &demos, &options)
                .unwrap()
                .model,
            goal_in_object: None,
        })
        .collect()
}

fn some_object_pose(k: usize) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(1.5 + 0.1 * k as f64, -0.3, 0.2),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2.5 + 0.3 * k as f64),
    )
}

#[test]
fn the_side_a_reach_starts_from_is_recognized() {
    let tasks = library();
    let options = PredictOptions::default();
    let (mut right, mut wrong, mut ambiguous) = (0, 0, 0);
    let held_out = sided(&reaches(99, 60));
    for (k, (intended, demo)) in held_out.iter().enumerate() {
        let intended = *intended;
        let t_world_object = some_object_pose(k);
        let n = observation_count(demo.nrows(), 1.0 / 3.0);
        let observed: Vec<Pose> = (0..n).map(|t| t_world_object * pose_at(demo, t)).collect();
        match predict(&tasks, &observed, &t_world_object, &options).unwrap() {
            Prediction::Task(p) if p.task == intended => right += 1,
            Prediction::Task(_) => wrong += 1,
            Prediction::Ambiguous { .. } => ambiguous += 1,
        }
    }
    println!("right {right}, wrong {wrong}, ambiguous {ambiguous} of 60");
    // ≥ 95 % right (the bar for recognition in context); a wrong call costs a
    // rejected preview, an ambiguous one only more observation.
    assert!(
        wrong <= 3,
        "right {right}, wrong {wrong}, ambiguous {ambiguous}"
    );
    assert!(
        right >= 57,
        "right {right}, wrong {wrong}, ambiguous {ambiguous}"
    );
}

#[test]
fn conditioning_on_the_first_third_beats_the_prior_and_the_goal_pulls_the_end() {
    let mut tasks = library();
    let held_out = sided(&reaches(5, 30));
    let options = PredictOptions::default();
    let (mut prior_sq, mut posterior_sq, mut count) = (0.0, 0.0, 0usize);
    let (mut miss_with_goal, mut miss_without_goal) = (0.0, 0.0);
    for (k, (task, demo)) in held_out.iter().enumerate() {
        let task = *task;
        let end = pose_at(demo, demo.nrows() - 1);
        let t_world_object = some_object_pose(k);
        let goal = t_world_object * end;
        let n = observation_count(demo.nrows(), 1.0 / 3.0);
        let observed: Vec<Pose> = (0..n).map(|t| t_world_object * pose_at(demo, t)).collect();
        let end_miss = |tasks: &[Task]| {
            let Prediction::Task(p) = predict(tasks, &observed, &t_world_object, &options).unwrap()
            else {
                panic!("demonstration {k}: ambiguous");
            };
            assert_eq!(p.task, task, "demonstration {k}");
            let last = p.world_poses.last().unwrap();
            (
                (last.translation.vector - goal.translation.vector).norm(),
                p,
            )
        };
        let (miss, _) = end_miss(&tasks);
        miss_without_goal += miss;
        tasks[task].goal_in_object = Some(end);
        let (miss, p) = end_miss(&tasks);
        miss_with_goal += miss;
        tasks[task].goal_in_object = None;
        // Compare on the demo's own timeline (the prediction resampled by phase).
        let prior = tasks[task]
            .hand
            .mean_values(&teleassist::promp::model::linspace_phases(demo.nrows()));
        for t in 0..demo.nrows() {
            let z = t as f64 / (demo.nrows() - 1) as f64;
            let i = (z * (p.world_poses.len() - 1) as f64).round() as usize;
            let truth = t_world_object * pose_at(demo, t);
            let prior_pose = t_world_object * pose_at(&prior, t);
            posterior_sq +=
                (p.world_poses[i].translation.vector - truth.translation.vector).norm_squared();
            prior_sq += (prior_pose.translation.vector - truth.translation.vector).norm_squared();
            count += 1;
        }
    }
    let (prior_rms, posterior_rms) = (
        (prior_sq / count as f64).sqrt(),
        (posterior_sq / count as f64).sqrt(),
    );
    let n = held_out.len() as f64;
    println!(
        "position RMS: prior {prior_rms:.4} m, conditioned {posterior_rms:.4} m; \
         mean end miss {:.4} m with the goal, {:.4} m without",
        miss_with_goal / n,
        miss_without_goal / n
    );
    assert!(
        posterior_rms < 0.5 * prior_rms,
        "{posterior_rms} vs {prior_rms}"
    );
    assert!(miss_with_goal < miss_without_goal);
}

#[test]
fn moving_the_object_moves_the_prediction_rigidly() {
    let tasks = library();
    let demo = &reaches(3, 1)[0];
    let n = observation_count(demo.nrows(), 1.0 / 3.0);
    let in_object: Vec<Pose> = (0..n).map(|t| pose_at(demo, t)).collect();
    let options = PredictOptions::default();
    let run = |t_world_object: &Pose| {
        let observed: Vec<Pose> = in_object.iter().map(|p| t_world_object * p).collect();
        match predict(&tasks, &observed, t_world_object, &options).unwrap() {
            Prediction::Task(p) => p,
            Prediction::Ambiguous { .. } => panic!("a clear start is ambiguous"),
        }
    };
    let (a_pose, b_pose) = (some_object_pose(0), some_object_pose(3));
    let (a, b) = (run(&a_pose), run(&b_pose));
    assert_eq!(a.task, b.task);
    assert_eq!(a.world_poses.len(), b.world_poses.len());
    let a_to_b = b_pose * a_pose.inverse();
    for (pa, pb) in a.world_poses.iter().zip(&b.world_poses) {
        let moved = a_to_b * pa;
        // Equal up to the pace search's tolerance: the two frames round the observations
        // differently in the last bits, and the estimated speeds differ by ~1e-8.
        assert!((moved.translation.vector - pb.translation.vector).norm() < 1e-6);
        assert!(geodesic_angle(&moved.rotation, &pb.rotation) < 1e-6);
    }
    assert!(a.current_index > 0 && a.current_index < a.world_poses.len());
}
