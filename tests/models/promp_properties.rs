//! Laws of the ProMP engine, (a)–(h), each checked on 256 random problems:
//! dimensions 1–7, basis 5–30 functions (both presets), 2–30 demonstrations of 10 more samples
//! than basis functions up to 60, drawn around a random weight vector. (i)–(j): the factored
//! code path (`Σ_w = U Uᵀ`, taken by learned models) agrees with the dense one.

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use teleassist::pose::{so3_exp, so3_log};
use teleassist::promp::model::{fit_weights, linspace_phases};
use teleassist::promp::recognize::recognize;
use teleassist::promp::{
    Basis, Decision, LearnOptions, Learned, ObservedPrefix, PoseProMP, ProMP, RecognitionOptions,
    ValueLayout, ViaPoint,
};

#[derive(Debug, Clone)]
struct Problem {
    dims: usize,
    basis_count: usize,
    demonstrations: usize,
    dfki: bool,
    seed: u64,
}

fn problem() -> impl Strategy<Value = Problem> {
    (
        1usize..=7,
        5usize..=30,
        2usize..=30,
        any::<bool>(),
        any::<u64>(),
    )
        .prop_map(|(dims, basis_count, demonstrations, dfki, seed)| Problem {
            dims,
            basis_count,
            demonstrations,
            dfki,
            seed,
        })
}

impl Problem {
    fn basis(&self) -> Basis {
        if self.dfki {
            Basis::dfki(self.basis_count).unwrap()
        } else {
            Basis::ihmc(self.basis_count).unwrap()
        }
    }

    fn rng(&self, stream: u64) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(stream);
        rng
    }

    /// Paths `Φ(z) w_i` with `w_i` = a shared smooth weight vector plus `offset` plus a random
    /// perturbation, each at its own length.
    fn demonstrations_around(&self, offset: f64) -> Vec<DMatrix<f64>> {
        let basis = self.basis();
        let m = basis.count();
        let mut rng = self.rng(1);
        (0..self.demonstrations)
            .map(|_| {
                let samples = rng.random_range(m + 10..=60);
                let weights = DMatrix::from_fn(m, self.dims, |i, d| {
                    offset
                        + (0.7 * i as f64 + d as f64).sin()
                        + d as f64
                        + 0.1 * (2.0 * rng.random::<f64>() - 1.0)
                });
                basis.phi(&linspace_phases(samples)) * weights
            })
            .collect()
    }

    fn learn(&self) -> Learned {
        let options = LearnOptions {
            basis: self.basis(),
            ..LearnOptions::default()
        };
        ProMP::learn(&self.demonstrations_around(0.0), &options).unwrap()
    }

    fn scale(&self) -> f64 {
        self.demonstrations_around(0.0)
            .iter()
            .map(|d| d.amax())
            .fold(1.0, f64::max)
    }
}

/// `a` is PSD within `tolerance`: Cholesky of `a + tolerance·I` succeeds.
fn is_psd(a: &DMatrix<f64>, tolerance: f64) -> bool {
    (a + DMatrix::identity(a.nrows(), a.ncols()) * tolerance)
        .cholesky()
        .is_some()
}

fn covariance_scale(promp: &ProMP) -> f64 {
    promp
        .weight_covariance()
        .diagonal()
        .amax()
        .max(f64::MIN_POSITIVE)
}

/// Value of demonstration `i`'s fitted path at phase `z` (inside the learned distribution).
fn fitted_value(promp: &ProMP, weights: &DVector<f64>, z: f64) -> DVector<f64> {
    let m = promp.basis().count();
    let phi = promp.basis().values(z);
    DVector::from_fn(promp.dims(), |d, _| {
        (0..m).map(|i| phi[i] * weights[d * m + i]).sum()
    })
}

/// Offset between the candidate ProMPs of property (e).
const SEPARATION: f64 = 10.0;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// (a) With via-noise 1e-10 the conditioned mean passes through every via-point within
    /// 1e-6 of the trajectory's scale (via-points taken on a demonstration, hence reachable).
    ///
    /// In exact arithmetic the posterior misses the stacked via-points by `σ² S⁻¹ (y* − H μ)`
    /// with `S = H Σ_w Hᵀ + σ² I`; checked first, for every case. That miss is below 1e-6 only
    /// when no eigenvalue of `H Σ_w Hᵀ` is small but non-zero: with few demonstrations two
    /// via-points can constrain a direction the demonstrations barely span (a miss of 1.3e-6
    /// was found at an eigenvalue of 3.6e-9). The 1e-6 bound is checked on the cases
    /// without eigenvalues in `(1e-12, 1e-3) · λ_max`.
    #[test]
    fn a_noise_free_conditioning_passes_through_via_points(
        p in problem(),
        phases in prop::collection::vec(0.0f64..=1.0, 1..=3),
        which in any::<prop::sample::Index>(),
    ) {
        let learned = p.learn();
        let prior = &learned.promp;
        let w = &learned.demonstration_weights[which.index(learned.demonstration_weights.len())];
        let noise = 1e-10;
        let via: Vec<ViaPoint> = phases
            .iter()
            .map(|&z| ViaPoint::new(z, fitted_value(prior, w, z), noise))
            .collect();
        let posterior = prior.condition_on_via_points(&via).unwrap();
        let n = prior.dims();
        let scale = p.scale();
        let miss = DVector::from_fn(via.len() * n, |i, _| {
            via[i / n].value[i % n] - posterior.mean_at(via[i / n].phase)[i % n]
        });

        // The exact miss σ² S⁻¹ (y* − H μ), by an independent LU solve.
        let (predicted, projected) = prior.predictive_distribution(&phases);
        let observed = DVector::from_fn(via.len() * n, |i, _| via[i / n].value[i % n]);
        let s = &projected + DMatrix::identity(projected.nrows(), projected.ncols()) * noise;
        let exact = s.lu().solve(&(observed - predicted)).unwrap() * noise;
        prop_assert!((&miss - &exact).amax() <= 1e-7 * scale, "miss {:e} vs exact {:e}", miss.amax(), exact.amax());

        let eigenvalues = projected.symmetric_eigenvalues();
        let largest = eigenvalues.amax();
        let ill_posed = eigenvalues.iter().any(|&l| l > 1e-12 * largest && l < 1e-3 * largest);
        if !ill_posed {
            prop_assert!(miss.amax() <= 1e-6 * scale, "miss {:e}", miss.amax());
        }
    }

    /// (b) The posterior covariance is symmetric PSD and prior − posterior is PSD.
    #[test]
    fn b_posterior_covariance_is_psd_and_below_prior(
        p in problem(),
        phases in prop::collection::vec(0.0f64..=1.0, 1..=4),
        log_noise in -10.0f64..-1.0,
        shift in -1.0f64..1.0,
    ) {
        let learned = p.learn();
        let prior = &learned.promp;
        let via: Vec<ViaPoint> = phases
            .iter()
            .map(|&z| ViaPoint::new(z, prior.mean_at(z).add_scalar(shift), 10f64.powf(log_noise)))
            .collect();
        let posterior = prior.condition_on_via_points(&via).unwrap();
        let sigma = posterior.weight_covariance();
        prop_assert_eq!(sigma, &sigma.transpose());
        let tolerance = 1e-9 * covariance_scale(prior);
        prop_assert!(is_psd(sigma, tolerance));
        prop_assert!(is_psd(&(prior.weight_covariance() - sigma), tolerance));
    }

    /// (c) Conditioning on the prior mean at a phase leaves the mean unchanged.
    #[test]
    fn c_conditioning_on_the_prior_mean_keeps_the_mean(
        p in problem(),
        z in 0.0f64..=1.0,
        log_noise in -10.0f64..-1.0,
    ) {
        let learned = p.learn();
        let prior = &learned.promp;
        let via = ViaPoint::new(z, prior.mean_at(z), 10f64.powf(log_noise));
        let posterior = prior.condition_on_via_point(&via).unwrap();
        let phases = linspace_phases(30);
        let change = (posterior.mean_trajectory(&phases) - prior.mean_trajectory(&phases)).amax();
        prop_assert!(change <= 1e-9 * p.scale(), "mean moved by {change:e}");
    }

    /// (d) One batch conditioning on two via-points equals two sequential ones within 1e-9.
    #[test]
    fn d_batch_conditioning_equals_sequential(
        p in problem(),
        z1 in 0.0f64..=1.0,
        z2 in 0.0f64..=1.0,
        log_noise in -6.0f64..-1.0,
        shift in -0.5f64..0.5,
        full_covariance in any::<bool>(),
    ) {
        let learned = p.learn();
        let prior = &learned.promp;
        let noise = 10f64.powf(log_noise);
        let make = |z: f64, k: f64| {
            let value = prior.mean_at(z).add_scalar(shift * k);
            if full_covariance {
                let n = prior.dims();
                let c = DMatrix::from_fn(n, n, |i, j| if i == j { 2.0 * noise } else { 0.5 * noise });
                ViaPoint::with_covariance(z, value, c)
            } else {
                ViaPoint::new(z, value, noise)
            }
        };
        let (v1, v2) = (make(z1, 1.0), make(z2, -0.7));
        let batch = prior.condition_on_via_points(&[v1.clone(), v2.clone()]).unwrap();
        let sequential = prior
            .condition_on_via_point(&v1)
            .unwrap()
            .condition_on_via_point(&v2)
            .unwrap();
        let phases = linspace_phases(25);
        let mean_gap = (batch.mean_trajectory(&phases) - sequential.mean_trajectory(&phases)).amax();
        prop_assert!(mean_gap <= 1e-9 * p.scale(), "mean gap {mean_gap:e}");
        let cov_gap = (batch.weight_covariance() - sequential.weight_covariance()).amax();
        prop_assert!(cov_gap <= 1e-9 * covariance_scale(prior), "covariance gap {cov_gap:e}");
    }

    /// (e) Recognition returns the generating ProMP for noise-free prefixes of well-separated
    /// ProMPs (the prefix is the first third of one of its demonstrations).
    ///
    /// The candidates are the same demonstrations shifted by `SEPARATION · k`, so they share
    /// one covariance `S` and the likelihood prefers the wrong one only if `rᵀ S⁻¹ d < −½ dᵀ S⁻¹ d`
    /// (`r` the prefix's residual, `d` the shift). At a shift of 2 (20 times the weight noise)
    /// CI found such a case (9 demonstrations of uneven lengths, whose time warping gives `S` a
    /// large variance along the shift); the bound scales with `|d|`, hence a shift of 10.
    #[test]
    fn e_recognition_returns_the_generating_promp(
        p in problem(),
        candidates in 2usize..=5,
        generator in any::<prop::sample::Index>(),
        which in any::<prop::sample::Index>(),
    ) {
        let options = LearnOptions { basis: p.basis(), ..LearnOptions::default() };
        let models: Vec<ProMP> = (0..candidates)
            .map(|k| ProMP::learn(&p.demonstrations_around(SEPARATION * k as f64), &options).unwrap().promp)
            .collect();
        let k = generator.index(candidates);
        let demos = p.demonstrations_around(SEPARATION * k as f64);
        let demo = &demos[which.index(demos.len())];
        let observed = demo.nrows() / 3;
        let prefix = ObservedPrefix::uniform(demo.rows(0, observed).into_owned(), options.sample_period);
        let refs: Vec<&ProMP> = models.iter().collect();
        let result = recognize(&refs, &prefix, &RecognitionOptions::default()).unwrap();
        prop_assert_eq!(result.nearest_mean, k);
        prop_assert_eq!(result.decision, Decision::Task(k));
    }

    /// (f) The same path sampled at 50 and at 200 samples gives the same weights within 1e-6.
    #[test]
    fn f_weights_do_not_depend_on_the_sampling(p in problem()) {
        let basis = p.basis();
        let m = basis.count();
        let mut rng = p.rng(2);
        let weights = DMatrix::from_fn(m, p.dims, |_, _| 2.0 * rng.random::<f64>() - 1.0);
        let fit = |samples: usize| {
            let phases = linspace_phases(samples);
            fit_weights(&basis, &phases, &(basis.phi(&phases) * &weights), 1e-12).unwrap()
        };
        let gap = (fit(50) - fit(200)).amax();
        prop_assert!(gap <= 1e-6, "weights differ by {gap:e}");
    }

    /// (g) log/exp round-trip, on SO(3) and through a pose ProMP's learned space.
    #[test]
    fn g_log_exp_round_trip(
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in 0.0f64..3.1,
        reference in prop::array::uniform3(-1.5f64..1.5),
        position in prop::array::uniform3(-2.0f64..2.0),
    ) {
        let axis = Vector3::from(axis);
        prop_assume!(axis.norm() > 1e-3);
        let r = axis.normalize() * angle;
        prop_assert!((so3_log(&so3_exp(&r)) - r).norm() <= 1e-12);

        let reference = so3_exp(&Vector3::from(reference));
        let basis = Basis::ihmc(5).unwrap();
        let promp = ProMP::from_weight_distribution(
            basis, 6, DVector::zeros(30), DMatrix::zeros(30, 30), 10, 0.1,
        ).unwrap();
        let model = PoseProMP::from_parts(ValueLayout::Pose, reference, promp).unwrap();
        let q = reference * so3_exp(&r);
        let values = [position[0], position[1], position[2], q.i, q.j, q.k, q.w];
        let back = model.from_learned(model.to_learned(&values).unwrap().as_slice());
        for c in 0..3 {
            prop_assert!((back[c] - values[c]).abs() <= 1e-12);
        }
        let q_back = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(back[6], back[3], back[4], back[5]));
        prop_assert!(q_back.angle_to(&q) <= 1e-9);
    }

    /// (h) The outlier mapping never increases the Mahalanobis distance and leaves inliers
    /// unchanged (and puts outliers on the k-σ ellipsoid).
    #[test]
    fn h_outlier_mapping_never_increases_distance(
        p in problem(),
        points in prop::collection::vec((0.0f64..=1.0, -3.0f64..3.0), 1..=6),
        k in 0.5f64..4.0,
        log_noise in -6.0f64..-2.0,
    ) {
        let learned = p.learn();
        let prior = &learned.promp;
        let noise = 10f64.powf(log_noise);
        let via: Vec<ViaPoint> = points
            .iter()
            .map(|&(z, shift)| ViaPoint::new(z, prior.mean_at(z).add_scalar(shift), noise))
            .collect();
        let report = prior.map_outlier_via_points(&via, k).unwrap();
        for (i, (original, mapped)) in via.iter().zip(&report.via_points).enumerate() {
            let (mean, cov) = prior.observation_distribution(original.phase, &original.noise);
            let before = teleassist::promp::outlier::mahalanobis_distance(&mean, &cov, &original.value).unwrap();
            let after = teleassist::promp::outlier::mahalanobis_distance(&mean, &cov, &mapped.value).unwrap();
            prop_assert!(after <= before * (1.0 + 1e-12) + 1e-12, "via {i}: {before} -> {after}");
            if before <= k {
                prop_assert_eq!(&mapped.value, &original.value);
                prop_assert!(!report.moved[i]);
            } else {
                prop_assert!((after - k).abs() <= 1e-6 * k, "via {i}: on ellipsoid {after} vs {k}");
            }
        }
    }
}

/// The same ProMP without its covariance factor: the dense code path.
fn dense_twin(promp: &ProMP) -> ProMP {
    ProMP::from_weight_distribution(
        promp.basis().clone(),
        promp.dims(),
        promp.mean_weights().clone(),
        promp.weight_covariance().clone(),
        promp.mean_length(),
        promp.sample_period(),
    )
    .unwrap()
}

/// Largest gaps between the factored and the dense conditioning, relative to the trajectory
/// and covariance scales: (mean trajectory, Σ̂, mean trajectory of the mean-only μ̂, variance
/// trajectory; variances, not standard deviations, whose square root amplifies rounding
/// near zero).
fn factored_vs_dense_gaps(p: &Problem, prior: &ProMP, via: &[ViaPoint]) -> [f64; 4] {
    let dense = dense_twin(prior);
    assert!(
        prior.weight_covariance_factor().is_some() && dense.weight_covariance_factor().is_none()
    );
    let factored_posterior = prior.condition_on_via_points(via).unwrap();
    let dense_posterior = dense.condition_on_via_points(via).unwrap();
    assert!(factored_posterior.weight_covariance_factor().is_some());
    let phases = linspace_phases(40);
    let (scale, cov_scale) = (p.scale(), covariance_scale(prior));
    let mean_only_gap =
        prior.conditioned_mean_weights(via).unwrap() - dense.conditioned_mean_weights(via).unwrap();
    let (m, n) = (prior.basis().count(), prior.dims());
    let mean_only_trajectory_gap =
        prior.basis().phi(&phases) * DMatrix::from_column_slice(m, n, mean_only_gap.as_slice());
    [
        (factored_posterior.mean_trajectory(&phases) - dense_posterior.mean_trajectory(&phases))
            .amax()
            / scale,
        (factored_posterior.weight_covariance() - dense_posterior.weight_covariance()).amax()
            / cov_scale,
        mean_only_trajectory_gap.amax() / scale,
        (factored_posterior.std_trajectory(&phases).map(|s| s * s)
            - dense_posterior.std_trajectory(&phases).map(|s| s * s))
        .amax()
            / cov_scale,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// (i) Conditioning a learned ProMP in the space of its covariance factor `Σ_w = U Uᵀ`
    /// equals the dense update within 1e-9 (relative to the trajectory and covariance scales)
    /// for via-noise ≥ 1e-8, scalar or full, with fewer or more observations than the rank.
    #[test]
    fn i_factored_conditioning_equals_dense(
        p in problem(),
        points in prop::collection::vec((0.0f64..=1.0, -0.5f64..0.5), 1..=12),
        log_noise in -8.0f64..-1.0,
        full_covariance in any::<bool>(),
    ) {
        let learned = p.learn();
        let prior = &learned.promp;
        prop_assume!(prior.weight_covariance_factor().is_some());
        let noise = 10f64.powf(log_noise);
        let n = prior.dims();
        let via: Vec<ViaPoint> = points
            .iter()
            .map(|&(z, shift)| {
                let value = prior.mean_at(z).add_scalar(shift);
                if full_covariance {
                    let c = DMatrix::from_fn(n, n, |i, j| if i == j { 2.0 * noise } else { 0.5 * noise });
                    ViaPoint::with_covariance(z, value, c)
                } else {
                    ViaPoint::new(z, value, noise)
                }
            })
            .collect();
        let gaps = factored_vs_dense_gaps(&p, prior, &via);
        for (gap, what) in gaps.iter().zip(["mean", "covariance", "mean-only", "variance"]) {
            prop_assert!(*gap <= 1e-9, "{what} gap {gap:e}");
        }
    }

    /// (j) The log-likelihood of a factored model equals the dense one within 1e-9 relative.
    #[test]
    fn j_factored_log_likelihood_equals_dense(p in problem(), offset in -0.3f64..0.3) {
        let learned = p.learn();
        let prior = &learned.promp;
        prop_assume!(prior.weight_covariance_factor().is_some());
        let demo = &p.demonstrations_around(offset)[0];
        let prefix = ObservedPrefix::uniform(demo.rows(0, demo.nrows() / 3).into_owned(), prior.sample_period());
        let variance = teleassist::promp::recognize::DEFAULT_RECOGNITION_VARIANCE;
        let factored = teleassist::promp::recognize::log_likelihood(prior, &prefix, variance, 1.0).unwrap();
        let dense = teleassist::promp::recognize::log_likelihood(&dense_twin(prior), &prefix, variance, 1.0).unwrap();
        prop_assert!((factored - dense).abs() <= 1e-9 * dense.abs().max(1.0), "{factored} vs {dense}");
    }
}
