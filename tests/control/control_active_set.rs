//! The dense active-set solver (src/control/active_set/) checked against Clarabel, the
//! reference: small problems with known answers, the exact enumeration optimum of
//! box QPs, random strictly convex QPs of 1–80 variables (feasible and infeasible), its own KKT
//! conditions, every IK problem of real reach runs, warm against cold start, the IK driven by
//! it, and no allocation per solve (counted by the binary's allocator,
//! tests/support/counting_alloc.rs). And the whole-body QP's relaxed solve on its structure
//! ([`RelaxedWbcQp`]) against the general solver on the same problems.

use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use teleassist::control::ik::{LEFT_PALM, RIGHT_PALM, SOLE_CORNERS};
use teleassist::control::wbc::RelaxedWbcQp;
use teleassist::control::{
    ActiveSetQp, ActiveSetSettings, ClarabelQp, ClarabelSettings, Constraint, FrameTarget,
    IkSettings, IkSolver, IkTargets, MinimumJerkPose, QpProblem, QpSolution, QpSolver, QpStatus,
    SolveStart, WbcReferences, WbcSettings, WholeBodyController,
};
use teleassist::pose::geodesic_angle;
use teleassist::robot::{Data, Model, frames_forward_kinematics, nominal_configuration};

use crate::support::box_qp::{box_qp_by_enumeration, random_box_qp};
use crate::support::counting_alloc::allocations_during;
use crate::support::nadia;
use crate::support::qp_cases::{self, close};

fn solve_with(solver: &mut impl QpSolver, problem: &QpProblem) -> QpSolution {
    let mut solution = QpSolution::new(problem.n());
    solver.solve(problem, &mut solution);
    solution
}

fn solve(problem: &QpProblem) -> QpSolution {
    solve_with(&mut ActiveSetQp::default(), problem)
}

/// The reference: Clarabel with a larger iteration limit than the controllers' 50, so that a
/// hard random problem is not reported MaxIterations by the reference.
fn clarabel() -> ClarabelQp {
    ClarabelQp::new(ClarabelSettings {
        max_iterations: 200,
        ..ClarabelSettings::default()
    })
}

fn objective(problem: &QpProblem, x: &DVector<f64>) -> f64 {
    let p = DMatrix::from_fn(problem.n(), problem.n(), |i, j| {
        problem.p[(i.min(j), i.max(j))]
    });
    0.5 * x.dot(&(&p * x)) + problem.q.dot(x)
}

/// Largest violation of any constraint at `x`.
fn max_violation(problem: &QpProblem, x: &DVector<f64>) -> f64 {
    let mut worst = 0.0f64;
    let eq = &problem.a_eq * x - &problem.b_eq;
    worst = worst.max(eq.amax());
    let cx = &problem.c * x;
    for i in 0..cx.len() {
        worst = worst.max(problem.l[i] - cx[i]).max(cx[i] - problem.u[i]);
    }
    for i in 0..x.len() {
        worst = worst
            .max(problem.x_lower[i] - x[i])
            .max(x[i] - problem.x_upper[i]);
    }
    worst
}

/// The first-order optimality conditions of the active-set solution, from the solver's own
/// active set and multipliers: `P x + q = Σ λᵢ nᵢ`, λ ≥ 0 on inequalities, active rows tight.
/// Returns the largest residual, relative to the size of the terms.
fn kkt_residual(problem: &QpProblem, solver: &ActiveSetQp, x: &DVector<f64>) -> f64 {
    let n = problem.n();
    let p = DMatrix::from_fn(n, n, |i, j| problem.p[(i.min(j), i.max(j))]);
    let mut gradient = &p * x + &problem.q;
    let scale = 1.0 + gradient.amax();
    let (active, multipliers) = solver.active_set();
    let mut worst = 0.0f64;
    for (&constraint, &lambda) in active.iter().zip(multipliers) {
        let (normal, b): (DVector<f64>, f64) = match constraint {
            Constraint::Equality(i) => (problem.a_eq.row(i).transpose(), problem.b_eq[i]),
            Constraint::Row { index, upper } => {
                let row = problem.c.row(index).transpose();
                if upper {
                    (-row, -problem.u[index])
                } else {
                    (row, problem.l[index])
                }
            }
            Constraint::Bound { index, upper } => {
                let mut e = DVector::zeros(n);
                e[index] = if upper { -1.0 } else { 1.0 };
                let b = if upper {
                    -problem.x_upper[index]
                } else {
                    problem.x_lower[index]
                };
                (e, b)
            }
        };
        if !matches!(constraint, Constraint::Equality(_)) {
            worst = worst.max(-lambda / scale);
        }
        worst = worst.max((normal.dot(x) - b).abs() / (1.0 + b.abs()));
        gradient -= lambda * normal;
    }
    worst.max(gradient.amax() / scale)
}

#[test]
fn unconstrained_minimizer_solves_p_x_equals_minus_q() {
    let mut problem = QpProblem::new(3, 0, 0);
    // Only the upper triangle is read: the lower one holds garbage on purpose.
    problem.p = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 9.0, 3.0, 0.5, 9.0, 9.0, 2.0]);
    problem.q = DVector::from_row_slice(&[1.0, -2.0, 0.5]);
    let symmetric = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0]);
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    let expected = -symmetric
        .clone()
        .lu()
        .solve(&problem.q)
        .expect("invertible");
    assert!(
        close(&solution.x, expected.as_slice(), 1e-12),
        "{}",
        solution.x
    );
    let f = 0.5 * solution.x.dot(&(&symmetric * &solution.x)) + problem.q.dot(&solution.x);
    assert!((solution.objective - f).abs() < 1e-12);
    assert_eq!(solution.iterations, 0);
}

#[test]
fn equality_constrained_minimum_norm_point_is_the_projection() {
    let (problem, expected) = qp_cases::projection_onto_a_plane();
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &expected, 1e-12), "{}", solution.x);
}

#[test]
fn active_bounds_clip_the_unconstrained_minimizer() {
    let (problem, expected) = qp_cases::clipped_by_bounds();
    let mut solver = ActiveSetQp::default();
    let solution = solve_with(&mut solver, &problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &expected, 1e-12), "{}", solution.x);
    let (active, multipliers) = solver.active_set();
    assert_eq!(active.len(), 2);
    // The multipliers are the gradient's pull against each bound: 1 and 2.
    let mut pairs: Vec<(Constraint, f64)> = active
        .iter()
        .copied()
        .zip(multipliers.iter().copied())
        .collect();
    pairs.sort_by_key(|(c, _)| format!("{c:?}"));
    assert!((pairs[0].1 - 2.0).abs() < 1e-12 || (pairs[0].1 - 1.0).abs() < 1e-12);
    assert!(kkt_residual(&problem, &solver, &solution.x) < 1e-12);
}

#[test]
fn two_sided_inequality_rows_hold_at_the_optimum() {
    let (problem, expected) = qp_cases::two_sided_rows();
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &expected, 1e-12), "{}", solution.x);
}

#[test]
fn equal_lower_and_upper_sides_act_as_an_equality() {
    // l = u = 1 on x₀ + x₁ and the bound x₀ = x_lower = x_upper = 0.25.
    let mut problem = QpProblem::new(2, 0, 1);
    problem.p.fill_with_identity();
    problem.c.fill(1.0);
    problem.l[0] = 1.0;
    problem.u[0] = 1.0;
    problem.x_lower[0] = 0.25;
    problem.x_upper[0] = 0.25;
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &[0.25, 0.75], 1e-12), "{}", solution.x);
}

#[test]
fn contradictory_equalities_are_reported_infeasible() {
    let mut problem = qp_cases::contradictory_equalities();
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Infeasible);
    assert!(solution.objective.is_nan());
    // The same rows with consistent right-hand sides are redundant, not infeasible.
    problem.b_eq[1] = 1.0;
    let solution = solve(&problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &[0.5, 0.5], 1e-12), "{}", solution.x);
}

#[test]
fn bounds_excluding_an_inequality_row_are_reported_infeasible() {
    assert_eq!(
        solve(&qp_cases::bounds_excluding_a_row()).status,
        QpStatus::Infeasible
    );
}

#[test]
fn malformed_data_and_indefinite_hessians_are_refused_without_panic() {
    qp_cases::assert_malformed_data_is_refused(solve);
    // Semidefinite and indefinite P: not strictly convex, a reported status.
    let mut singular = QpProblem::new(2, 0, 0);
    singular.p[(0, 0)] = 1.0;
    assert_eq!(solve(&singular).status, QpStatus::NumericalError);
    singular.p[(1, 1)] = -1.0;
    assert_eq!(solve(&singular).status, QpStatus::NumericalError);
    // ... which a documented regularization makes strictly convex.
    singular.p[(1, 1)] = 0.0;
    let mut regularized = ActiveSetQp::new(ActiveSetSettings {
        regularization: 1e-6,
        ..ActiveSetSettings::default()
    });
    assert_eq!(
        solve_with(&mut regularized, &singular).status,
        QpStatus::Solved
    );
}

#[test]
fn solver_is_reusable_after_an_infeasible_problem_and_a_size_change() {
    let mut solver = ActiveSetQp::default();
    let mut problem = qp_cases::contradictory_equalities();
    assert_eq!(
        solve_with(&mut solver, &problem).status,
        QpStatus::Infeasible
    );
    problem.b_eq[1] = 1.0;
    let solution = solve_with(&mut solver, &problem);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(close(&solution.x, &[0.5, 0.5], 1e-12), "{}", solution.x);
    let mut bigger = QpProblem::new(3, 0, 1);
    bigger.p.fill_with_identity();
    bigger.q.fill(-1.0);
    bigger.c.fill(1.0);
    bigger.u[0] = 1.5;
    let solution = solve_with(&mut solver, &bigger);
    assert_eq!(solution.status, QpStatus::Solved);
    assert!(
        close(&solution.x, &[0.5, 0.5, 0.5], 1e-12),
        "{}",
        solution.x
    );
}

#[test]
fn iteration_limit_is_reported() {
    let mut problem = QpProblem::new(3, 0, 0);
    problem.p.fill_with_identity();
    problem.q.fill(-2.0);
    problem.x_upper.fill(1.0);
    let mut solver = ActiveSetQp::new(ActiveSetSettings {
        max_iterations: 2,
        ..ActiveSetSettings::default()
    });
    assert_eq!(
        solve_with(&mut solver, &problem).status,
        QpStatus::MaxIterations
    );
}

/// A small deterministic generator (SplitMix64) for the random problems: proptest draws the
/// seed and the sizes, the generator fills the matrices.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// How a random problem is made infeasible, if at all.
#[derive(Debug, Clone, Copy)]
enum Infeasibility {
    None,
    /// An equality row repeated with its right-hand side moved by 0.5.
    ContradictoryEqualities,
    /// Every variable boxed, and row 0 asked for more than its maximum over the box.
    RowBeyondTheBox,
}

/// A random strictly convex QP: `P = M Mᵀ/n + μ I` with μ ∈ [0.5, 1.5], constraints built
/// around a random point `x_f` (so the problem is feasible before the infeasibility is
/// added), about a third of each kind of side left infinite, and a linear cost large enough
/// to push the unconstrained minimizer through many of them.
fn random_problem(
    seed: u64,
    n: usize,
    n_eq: usize,
    n_in: usize,
    infeasibility: Infeasibility,
) -> QpProblem {
    let mut rng = SplitMix(seed);
    let mut problem = QpProblem::new(n, n_eq, n_in);
    let m = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
    let mu = rng.uniform(0.5, 1.5);
    problem.p = &m * m.transpose() / n as f64 + DMatrix::identity(n, n) * mu;
    problem.q = DVector::from_fn(n, |_, _| rng.uniform(-3.0, 3.0));
    let x_f = DVector::from_fn(n, |_, _| rng.uniform(-1.0, 1.0));
    problem.a_eq = DMatrix::from_fn(n_eq, n, |_, _| rng.uniform(-1.0, 1.0));
    problem.b_eq = &problem.a_eq * &x_f;
    problem.c = DMatrix::from_fn(n_in, n, |_, _| rng.uniform(-1.0, 1.0));
    let cx = &problem.c * &x_f;
    let box_all = matches!(infeasibility, Infeasibility::RowBeyondTheBox);
    for i in 0..n_in {
        let (lower, upper) = (rng.next(), rng.next());
        if lower > 0.33 {
            problem.l[i] = cx[i] - rng.uniform(0.0, 1.0);
        }
        if upper > 0.33 {
            problem.u[i] = cx[i] + rng.uniform(0.0, 1.0);
        }
    }
    for i in 0..n {
        let (lower, upper) = (rng.next(), rng.next());
        if lower > 0.33 || box_all {
            problem.x_lower[i] = x_f[i] - rng.uniform(0.0, 1.0);
        }
        if upper > 0.33 || box_all {
            problem.x_upper[i] = x_f[i] + rng.uniform(0.0, 1.0);
        }
    }
    match infeasibility {
        Infeasibility::None => {}
        Infeasibility::ContradictoryEqualities => {
            // The last equality row becomes a copy of the first with another right-hand side.
            let first = problem.a_eq.row(0).clone_owned();
            problem.a_eq.row_mut(n_eq - 1).copy_from(&first);
            problem.b_eq[n_eq - 1] = problem.b_eq[0] + 0.5;
        }
        Infeasibility::RowBeyondTheBox => {
            let row = problem.c.row(0).clone_owned();
            let most = (0..n)
                .map(|j| {
                    row[j]
                        * if row[j] > 0.0 {
                            problem.x_upper[j]
                        } else {
                            problem.x_lower[j]
                        }
                })
                .sum::<f64>();
            problem.l[0] = most + 0.5;
            problem.u[0] = f64::INFINITY;
        }
    }
    problem
}

/// The active-set solution of `problem` agrees with Clarabel's: same status; when solved, the
/// objective within 1e-6 (1 + |f|), x within 1e-3 (1 + ‖x‖∞) — Clarabel stops at a duality gap
/// of 1e-8 and may leave a bound with a near-zero multiplier ~1e-4 away (see
/// tests/control/control_qp.rs) — and the active-set point feasible to 1e-8 and KKT to 1e-8.
fn agrees_with_clarabel(
    problem: &QpProblem,
    solver: &mut ActiveSetQp,
    reference: &mut ClarabelQp,
) -> Result<(), String> {
    let ours = solve_with(solver, problem);
    let theirs = solve_with(reference, problem);
    let same_status = ours.status == theirs.status
        || (ours.status == QpStatus::Solved && theirs.status == QpStatus::AlmostSolved);
    if !same_status {
        return Err(format!(
            "status {:?} vs Clarabel {:?}",
            ours.status, theirs.status
        ));
    }
    if !ours.status.has_solution() {
        return Ok(());
    }
    let f = objective(problem, &ours.x);
    if (ours.objective - f).abs() > 1e-9 * (1.0 + f.abs()) {
        return Err(format!("reported objective {} vs {f}", ours.objective));
    }
    let f_ref = objective(problem, &theirs.x);
    if (f - f_ref).abs() > 1e-6 * (1.0 + f.abs()) {
        return Err(format!("objective {f} vs Clarabel {f_ref}"));
    }
    let dx = (&ours.x - &theirs.x).amax();
    if dx > 1e-3 * (1.0 + ours.x.amax()) {
        return Err(format!("x differs from Clarabel's by {dx}"));
    }
    let violation = max_violation(problem, &ours.x);
    if violation > 1e-8 {
        return Err(format!("constraint violated by {violation}"));
    }
    let kkt = kkt_residual(problem, solver, &ours.x);
    if kkt > 1e-8 {
        return Err(format!("KKT residual {kkt}"));
    }
    Ok(())
}

/// A random QP with the relaxed whole-body QP's structure: `nv` free variables with
/// `P_q = M Mᵀ/nv + μ I`, `n_rho` bounded ones with a diagonal Hessian (weights over four
/// decades, as ρ's 1e-5 against the tasks'), `n_eq` equality rows of which only the first
/// `coupled` see the bounded variables, bounds anywhere in [−1, 1], a cost that pushes many
/// of the bounded variables onto their bounds.
fn random_relaxed_problem(
    seed: u64,
    nv: usize,
    n_rho: usize,
    n_eq: usize,
    coupled: usize,
) -> QpProblem {
    let mut rng = SplitMix(seed);
    let n = nv + n_rho;
    let mut problem = QpProblem::new(n, n_eq, 0);
    let m = DMatrix::from_fn(nv, nv, |_, _| rng.uniform(-1.0, 1.0));
    let p_q = &m * m.transpose() / nv as f64 + DMatrix::identity(nv, nv) * rng.uniform(0.5, 1.5);
    problem.p.view_mut((0, 0), (nv, nv)).copy_from(&p_q);
    for i in nv..n {
        problem.p[(i, i)] = 10f64.powf(rng.uniform(-3.0, 1.0));
        problem.x_lower[i] = rng.uniform(-1.0, 1.0);
    }
    for i in 0..n {
        problem.q[i] = rng.uniform(-3.0, 3.0);
    }
    for r in 0..n_eq {
        for c in 0..nv {
            problem.a_eq[(r, c)] = rng.uniform(-1.0, 1.0);
        }
        if r < coupled {
            for c in nv..n {
                problem.a_eq[(r, c)] = rng.uniform(-1.0, 1.0);
            }
        }
        problem.b_eq[r] = rng.uniform(-1.0, 1.0);
    }
    problem
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    fn infeasibility() -> impl Strategy<Value = Infeasibility> {
        prop_oneof![
            6 => Just(Infeasibility::None),
            1 => Just(Infeasibility::ContradictoryEqualities),
            1 => Just(Infeasibility::RowBeyondTheBox),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Box QPs against the exact optimum of the active-set enumeration.
        #[test]
        fn box_qp_solution_matches_active_set_enumeration(
            a in proptest::collection::vec(-1.0f64..1.0, 16),
            q in proptest::collection::vec(-3.0f64..3.0, 4),
            half_widths in proptest::collection::vec(0.1f64..2.0, 4),
        ) {
            let problem = random_box_qp(&a, &q, &half_widths);
            let solution = solve(&problem);
            prop_assert_eq!(solution.status, QpStatus::Solved);
            let exact = box_qp_by_enumeration(&problem);
            // Both are exact active-set solutions: they agree to rounding.
            prop_assert!((&solution.x - &exact).amax() < 1e-9, "x {} vs exact {}", solution.x, exact);
        }

        /// Random QPs with the relaxed whole-body QP's structure: [`RelaxedWbcQp`] and the
        /// general active-set solver are both exact, so they agree to rounding; solved twice
        /// (the second from the first's working set) and then another problem of the same
        /// sizes (from a wrong working set). A Hessian coupling of a bounded variable, which
        /// the structure excludes, is refused.
        #[test]
        fn relaxed_wbc_solve_agrees_with_the_active_set_solver(
            seed in any::<u64>(),
            nv in 1usize..=40,
            n_rho in 1usize..=32,
            eq_fraction in 0.0f64..=1.0,
            coupled_fraction in 0.0f64..=1.0,
        ) {
            let n_eq = ((eq_fraction * nv as f64) as usize).min(nv);
            let coupled = (coupled_fraction * n_eq as f64) as usize;
            let mut ours = RelaxedWbcQp::new(nv, n_rho, n_eq, coupled);
            let mut general = ActiveSetQp::default();
            for (k, problem_seed) in [seed, seed, seed ^ 0x5DEE_CE66].into_iter().enumerate() {
                let problem = random_relaxed_problem(problem_seed, nv, n_rho, n_eq, coupled);
                let mine = solve_with(&mut ours, &problem);
                let theirs = solve_with(&mut general, &problem);
                prop_assert_eq!(mine.status, QpStatus::Solved, "solve {}", k);
                prop_assert_eq!(theirs.status, QpStatus::Solved, "solve {}", k);
                let scale = 1.0 + theirs.x.amax();
                prop_assert!((&mine.x - &theirs.x).amax() <= 1e-8 * scale, "solve {}: {} vs {}", k, mine.x, theirs.x);
                prop_assert!((mine.objective - theirs.objective).abs() <= 1e-10 * (1.0 + theirs.objective.abs()), "solve {}", k);
                prop_assert!(max_violation(&problem, &mine.x) <= 1e-9, "solve {}", k);
            }
            let mut coupled_hessian = random_relaxed_problem(seed, nv, n_rho, n_eq, coupled);
            coupled_hessian.p[(0, nv)] = 0.1;
            coupled_hessian.p[(nv, 0)] = 0.1;
            prop_assert_eq!(solve_with(&mut ours, &coupled_hessian).status, QpStatus::InvalidProblem);
        }

        /// The relaxed QP with guessed active q̈ bounds held ([`RelaxedWbcQp::solve_relaxation_fixing`]):
        /// a q̈ bound that the relaxed minimizer breaks is active at the bounded problem's
        /// minimizer; holding the bounds the general solver finds active gives that minimizer,
        /// with every held bound pulling; holding a bound that is not active is never accepted
        /// as the minimizer (its multiplier has the wrong sign or another bound breaks). More
        /// than the most, a bound twice or an infinite one are refused.
        #[test]
        fn relaxed_wbc_solve_holding_active_bounds_is_the_bounded_minimizer(
            seed in any::<u64>(),
            nv in 2usize..=40,
            n_rho in 1usize..=32,
            eq_fraction in 0.0f64..=0.8,
            coupled_fraction in 0.0f64..=1.0,
            push in 0.05f64..2.0,
        ) {
            use teleassist::control::wbc::MAX_FIXED_ACCELERATIONS;
            let n_eq = ((eq_fraction * nv as f64) as usize).min(nv - 1);
            let coupled = (coupled_fraction * n_eq as f64) as usize;
            let mut ours = RelaxedWbcQp::new(nv, n_rho, n_eq, coupled);
            let mut general = ActiveSetQp::default();
            let mut problem = random_relaxed_problem(seed, nv, n_rho, n_eq, coupled);
            let free = solve_with(&mut general, &problem);
            prop_assert_eq!(free.status, QpStatus::Solved);
            // One lower bound the relaxed minimizer breaks (the rest free, so that the
            // equalities stay feasible); then another q̈ bounded loosely from below, well under
            // the bounded minimizer, which it leaves where it is.
            let pushed = (seed % nv as u64) as usize;
            let loose = (pushed + 1) % nv;
            problem.x_lower[pushed] = free.x[pushed] + push * (1.0 + free.x[pushed].abs());
            problem.x_upper[pushed] = problem.x_lower[pushed] + 10.0;
            let bounded = solve_with(&mut general, &problem);
            prop_assert_eq!(bounded.status, QpStatus::Solved);
            problem.x_lower[loose] = bounded.x[loose] - 1.0 - bounded.x[loose].abs();
            let on = |value: f64, bound: f64| {
                bound.is_finite() && (value - bound).abs() <= 1e-9 * (1.0 + bound.abs())
            };
            let active: Vec<(usize, bool)> = (0..nv)
                .filter_map(|i| {
                    if on(bounded.x[i], problem.x_lower[i]) {
                        Some((i, true))
                    } else if on(bounded.x[i], problem.x_upper[i]) {
                        Some((i, false))
                    } else {
                        None
                    }
                })
                .collect();
            prop_assert!(active.contains(&(pushed, true)), "the broken bound is active: {:?}", active);
            if active.len() <= MAX_FIXED_ACCELERATIONS {
                let mut held = QpSolution::new(problem.n());
                let status = ours.solve_relaxation_fixing(&problem, &active, &mut held);
                prop_assert_eq!(status, QpStatus::Solved);
                prop_assert!(ours.fixed_bounds_hold(), "the active bounds pull");
                let scale = 1.0 + bounded.x.amax();
                prop_assert!((&held.x - &bounded.x).amax() <= 1e-8 * scale, "{} vs {}", held.x, bounded.x);
                prop_assert!(max_violation(&problem, &held.x) <= 1e-9);
            }
            // A bound that is not active, held: never the minimizer.
            if active.iter().all(|&(j, _)| j != loose) {
                let mut held = QpSolution::new(problem.n());
                if ours.solve_relaxation_fixing(&problem, &[(loose, true)], &mut held) == QpStatus::Solved {
                    let feasible = max_violation(&problem, &held.x) <= 1e-9;
                    prop_assert!(!(ours.fixed_bounds_hold() && feasible), "an inactive bound accepted");
                }
            }
            let mut refused = QpSolution::new(problem.n());
            let twice = [(pushed, true), (pushed, false)];
            prop_assert_eq!(ours.solve_relaxation_fixing(&problem, &twice, &mut refused), QpStatus::InvalidProblem);
            let too_many: Vec<(usize, bool)> = (0..=MAX_FIXED_ACCELERATIONS).map(|i| (i % nv, true)).collect();
            prop_assert_eq!(ours.solve_relaxation_fixing(&problem, &too_many, &mut refused), QpStatus::InvalidProblem);
            problem.x_upper[pushed] = f64::INFINITY;
            prop_assert_eq!(ours.solve_relaxation_fixing(&problem, &[(pushed, false)], &mut refused), QpStatus::InvalidProblem);
        }

        /// Random strictly convex QPs of 1–80 variables with equalities, two-sided rows and
        /// bounds, some infeasible, against Clarabel; solved twice by one solver (the second
        /// solve warm-started from the first's active set), then a different problem of the
        /// same sizes (warm-started from a wrong guess); all must agree.
        #[test]
        fn random_qp_agrees_with_clarabel(
            seed in any::<u64>(),
            n in 1usize..=80,
            eq_fraction in 0.0f64..0.5,
            in_fraction in 0.0f64..1.5,
            infeasibility in infeasibility(),
        ) {
            let mut n_eq = (eq_fraction * n as f64) as usize;
            let mut n_in = (in_fraction * n as f64) as usize;
            match infeasibility {
                // Two equality rows are needed to contradict one another.
                Infeasibility::ContradictoryEqualities => n_eq = n_eq.max(2).min(n + 1),
                Infeasibility::RowBeyondTheBox => n_in = n_in.max(1),
                Infeasibility::None => {}
            }
            let problem = random_problem(seed, n, n_eq, n_in, infeasibility);
            let mut solver = ActiveSetQp::default();
            let mut reference = clarabel();
            let cold = agrees_with_clarabel(&problem, &mut solver, &mut reference);
            prop_assert!(cold.is_ok(), "cold: {:?}", cold);
            let warm = agrees_with_clarabel(&problem, &mut solver, &mut reference);
            prop_assert!(warm.is_ok(), "warm: {:?}", warm);
            // Another problem of the same sizes: the remembered active set is now a wrong guess
            // that the warm start must reject or repair.
            let other = random_problem(seed ^ 0x5DEE_CE66, n, n_eq, n_in, infeasibility);
            let next = agrees_with_clarabel(&other, &mut solver, &mut reference);
            prop_assert!(next.is_ok(), "next problem: {:?}", next);
        }
    }
}

fn pose_of(model: &Model, data: &mut Data, q: &DVector<f64>, frame: &str) -> Isometry3<f64> {
    frames_forward_kinematics(model, data, q);
    data.o_m_f[model.frame_index(frame).expect("frame exists")].to_isometry()
}

/// A minimum-jerk reach of `frame` over 1.5 s from the nominal pose to `goal(start)`.
struct Reach {
    frame: &'static str,
    reference: MinimumJerkPose,
    with_orientation: bool,
}

impl Reach {
    fn new(
        model: &Model,
        frame: &'static str,
        goal: impl Fn(&Isometry3<f64>) -> Isometry3<f64>,
        with_orientation: bool,
    ) -> Reach {
        let mut data = Data::new(model);
        let start = pose_of(model, &mut data, &nominal_configuration(model), frame);
        Reach {
            frame,
            reference: MinimumJerkPose {
                start,
                end: goal(&start),
                duration: 1.5,
            },
            with_orientation,
        }
    }

    fn target(&self, t: f64) -> FrameTarget {
        let sample = self.reference.sample(t);
        FrameTarget {
            position: Some(sample.pose.translation.vector),
            orientation: self.with_orientation.then_some(sample.pose.rotation),
            linear_velocity: sample.linear_velocity,
            angular_velocity: if self.with_orientation {
                sample.angular_velocity
            } else {
                Vector3::zeros()
            },
        }
    }
}

/// The handle reach of tests/control/control_ik.rs: 0.35 m forward on the arm's side at 1.0 m,
/// the hand pitched forward.
fn handle_reach(model: &Model, frame: &'static str, side: f64) -> Reach {
    let pitch = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    Reach::new(
        model,
        frame,
        |start| {
            Isometry3::from_parts(
                Translation3::new(0.35, 0.25 * side, 1.0),
                pitch * start.rotation,
            )
        },
        true,
    )
}

/// A target 1.3 m forward, beyond the arm: the CoM rows of the support polygon become active.
fn far_reach(model: &Model) -> Reach {
    Reach::new(
        model,
        RIGHT_PALM,
        |start| Isometry3::from_parts(Translation3::new(1.3, -0.25, 1.0), start.rotation),
        false,
    )
}

fn targets_at(reaches: &[Reach], chest: bool, t: f64) -> IkTargets {
    let mut targets = IkTargets {
        chest: chest.then(|| FrameTarget::orientation(UnitQuaternion::identity())),
        ..IkTargets::default()
    };
    for reach in reaches {
        let target = Some(reach.target(t));
        if reach.frame == LEFT_PALM {
            targets.left_palm = target;
        } else {
            targets.right_palm = target;
        }
    }
    targets
}

/// The QP of every tick of an IK run with `solver` over `duration` s.
fn ik_problems<S: QpSolver>(
    model: &Model,
    solver: S,
    reaches: &[Reach],
    chest: bool,
    duration: f64,
) -> Vec<QpProblem> {
    let settings = IkSettings::default();
    let dt = settings.dt;
    let mut q = nominal_configuration(model);
    let mut ik = IkSolver::with_solver(model, settings, solver, &q).expect("IK builds");
    let ticks = (duration / dt).round() as usize;
    let mut problems = Vec::with_capacity(ticks);
    for tick in 0..ticks {
        let targets = targets_at(reaches, chest, (tick + 1) as f64 * dt);
        let output = ik.solve_tick(model, &q, &targets);
        assert_eq!(output.status, QpStatus::Solved, "tick {tick}");
        q.copy_from(&output.q);
        problems.push(ik.problem().clone());
    }
    problems
}

/// Every IK problem of three Clarabel-driven runs — right-palm reach, both palms with the
/// chest upright, and the far reach that activates the CoM rows — solved by the active-set
/// solver (warm-started tick to tick, as in the IK) and by Clarabel.
#[test]
fn every_ik_problem_of_reach_runs_agrees_with_clarabel() {
    let model = nadia();
    let runs = [
        (vec![handle_reach(&model, RIGHT_PALM, -1.0)], false),
        (
            vec![
                handle_reach(&model, RIGHT_PALM, -1.0),
                handle_reach(&model, LEFT_PALM, 1.0),
            ],
            true,
        ),
        (vec![far_reach(&model)], false),
    ];
    let mut polygon_rows_active = 0;
    for (r, (reaches, chest)) in runs.iter().enumerate() {
        let problems = ik_problems(&model, ClarabelQp::default(), reaches, *chest, 2.0);
        let mut solver = ActiveSetQp::default();
        let mut reference = clarabel();
        for (tick, problem) in problems.iter().enumerate() {
            if let Err(error) = agrees_with_clarabel(problem, &mut solver, &mut reference) {
                panic!("run {r}, tick {tick}: {error}");
            }
            polygon_rows_active += solver
                .active_set()
                .0
                .iter()
                .filter(|c| matches!(c, Constraint::Row { .. }))
                .count();
        }
    }
    // The far reach leans onto the shrunk polygon's front edge: the rows were exercised.
    assert!(polygon_rows_active > 0);
}

/// On the consecutive ticks of a reach, the warm-started solver needs fewer active-set changes
/// than a cold one and finds the same points (both are exact solutions on the same active set).
/// The far reach, because on the handle reach no inequality is ever active (the IK's figures
/// stay well inside the limits) and warm and cold start are the same.
#[test]
fn warm_start_needs_fewer_iterations_on_consecutive_ik_ticks_and_gives_the_cold_answers() {
    let model = nadia();
    let reaches = [far_reach(&model)];
    let problems = ik_problems(&model, ClarabelQp::default(), &reaches, false, 2.5);
    let mut warm = ActiveSetQp::default();
    let mut cold = ActiveSetQp::new(ActiveSetSettings {
        warm_start: false,
        ..ActiveSetSettings::default()
    });
    let (mut warm_iterations, mut cold_iterations) = (0, 0);
    let (mut largest_active, mut direct) = (0, 0);
    for (tick, problem) in problems.iter().enumerate() {
        let a = solve_with(&mut warm, problem);
        let b = solve_with(&mut cold, problem);
        assert_eq!(a.status, QpStatus::Solved, "tick {tick}");
        assert_eq!(b.status, QpStatus::Solved, "tick {tick}");
        let dx = (&a.x - &b.x).amax();
        assert!(
            dx < 1e-9 * (1.0 + b.x.amax()),
            "tick {tick}: warm and cold differ by {dx}"
        );
        direct += usize::from(warm.last_start() == SolveStart::RememberedSetDirect);
        assert_eq!(cold.last_start(), SolveStart::Cold);
        warm_iterations += a.iterations;
        cold_iterations += b.iterations;
        largest_active = largest_active.max(cold.active_set().0.len());
    }
    eprintln!(
        "{} ticks: warm {warm_iterations} iterations ({direct} solved directly on the previous active set), cold {cold_iterations}; largest active set {largest_active}",
        problems.len()
    );
    // The active set changes on few ticks: most are solved directly on the previous one.
    assert!(direct * 10 > problems.len() * 9, "{direct} direct solves");
    assert!(
        largest_active > 12,
        "no inequality was ever active: the comparison is empty"
    );
    assert!(
        2 * warm_iterations < cold_iterations,
        "warm {warm_iterations} vs cold {cold_iterations}"
    );
}

/// Final palm errors of an IK run driven by `solver` (nominal start, 3 s), with the checks of
/// tests/control/control_ik.rs at every tick: solved, feet fixed, joint limits.
fn reach_errors<S: QpSolver>(model: &Model, solver: S, reach: &Reach) -> (f64, f64, DVector<f64>) {
    let settings = IkSettings::default();
    let dt = settings.dt;
    let mut data = Data::new(model);
    let mut q = nominal_configuration(model);
    let corners0: Vec<Vector3<f64>> = SOLE_CORNERS
        .iter()
        .map(|c| pose_of(model, &mut data, &q, c).translation.vector)
        .collect();
    let mut ik = IkSolver::with_solver(model, settings, solver, &q).expect("IK builds");
    let (mut position, mut orientation) = (0.0f64, 0.0f64);
    let goal = reach.reference.end;
    for tick in 0..600 {
        let t = (tick + 1) as f64 * dt;
        let output = ik.solve_tick(
            model,
            &q,
            &targets_at(std::slice::from_ref(reach), false, t),
        );
        assert_eq!(output.status, QpStatus::Solved, "tick {tick}");
        for (j, joint) in model.joints().iter().enumerate() {
            let qj = output.q[7 + j];
            assert!(qj >= joint.lower_limit - 1e-12 && qj <= joint.upper_limit + 1e-12);
            assert!(output.v[6 + j].abs() <= joint.velocity_limit + 1e-12);
        }
        q.copy_from(&output.q);
        for (corner, p0) in SOLE_CORNERS.iter().zip(&corners0) {
            let p = pose_of(model, &mut data, &q, corner).translation.vector;
            assert!((p - p0).norm() < 1e-6, "tick {tick}: foot drift");
        }
        if t >= 2.0 - 1e-9 {
            let pose = pose_of(model, &mut data, &q, reach.frame);
            position = position.max((pose.translation.vector - goal.translation.vector).norm());
            orientation = orientation.max(geodesic_angle(&pose.rotation, &goal.rotation));
        }
    }
    (position, orientation, q)
}

#[test]
fn ik_reach_with_the_active_set_solver_tracks_as_with_clarabel() {
    let model = nadia();
    let reach = handle_reach(&model, RIGHT_PALM, -1.0);
    let (p_as, o_as, q_as) = reach_errors(&model, ActiveSetQp::default(), &reach);
    let (p_cl, o_cl, q_cl) = reach_errors(&model, ClarabelQp::default(), &reach);
    eprintln!("active set: {p_as} m, {o_as} rad; clarabel: {p_cl} m, {o_cl} rad");
    assert!(p_as < 5e-3 && o_as < 0.05, "{p_as} m, {o_as} rad");
    assert!(p_as <= p_cl + 1e-4 && o_as <= o_cl + 1e-3);
    let dq = (&q_as - &q_cl).amax();
    assert!(dq < 1e-3, "final configurations differ by {dq}");
}

#[test]
fn solves_allocate_nothing_once_the_workspace_is_sized() {
    let model = nadia();
    let reaches = [far_reach(&model)];
    let problems = ik_problems(&model, ClarabelQp::default(), &reaches, false, 1.0);
    let mut infeasible = problems[0].clone();
    infeasible.b_eq[0] += 10.0;
    infeasible
        .a_eq
        .row_mut(1)
        .copy_from(&problems[0].a_eq.row(0).clone_owned());
    infeasible.b_eq[1] = problems[0].b_eq[0];
    let mut solver = ActiveSetQp::default();
    let mut solution = QpSolution::new(problems[0].n());
    // The counter sees allocations at all.
    assert!(
        allocations_during(|| drop(ActiveSetQp::with_capacity(
            ActiveSetSettings::default(),
            37,
            12,
            8
        ))) > 0
    );
    solver.solve(&problems[0], &mut solution);
    let allocations = allocations_during(|| {
        for problem in &problems {
            assert_eq!(solver.solve(problem, &mut solution), QpStatus::Solved);
        }
        assert_eq!(
            solver.solve(&infeasible, &mut solution),
            QpStatus::Infeasible
        );
        assert_eq!(solver.solve(&problems[5], &mut solution), QpStatus::Solved);
    });
    assert_eq!(allocations, 0);
}

/// The whole-body controller solves each tick's QP without its inequality rows and, when
/// their check fails, with them: one solver alternating between two sizes. After the first
/// pair nothing is allocated, and the second solve of a pair, which starts from the first
/// one's factorization with the equalities in it, gives the bits a fresh solver gives.
#[test]
fn alternating_sizes_allocate_nothing_and_reuse_the_equality_factorization_exactly() {
    let model = nadia();
    let problems = ik_problems(
        &model,
        ClarabelQp::default(),
        &[far_reach(&model)],
        false,
        1.0,
    );
    assert!(problems[0].c.nrows() > 0 && problems[0].a_eq.nrows() > 0);
    let without_rows = |full: &QpProblem| {
        let mut relaxed = QpProblem::new(full.n(), full.a_eq.nrows(), 0);
        relaxed.p.copy_from(&full.p);
        relaxed.q.copy_from(&full.q);
        relaxed.a_eq.copy_from(&full.a_eq);
        relaxed.b_eq.copy_from(&full.b_eq);
        relaxed.x_lower.copy_from(&full.x_lower);
        relaxed.x_upper.copy_from(&full.x_upper);
        relaxed
    };
    let pairs: Vec<_> = problems.iter().map(|p| (without_rows(p), p)).collect();
    let n = problems[0].n();
    let mut solver = ActiveSetQp::default();
    let mut solution = QpSolution::new(n);
    solver.solve(&pairs[0].0, &mut solution);
    solver.solve(pairs[0].1, &mut solution);
    let mut alternating = DMatrix::zeros(n, pairs.len());
    let allocations = allocations_during(|| {
        for (k, (relaxed, full)) in pairs.iter().enumerate() {
            assert_eq!(solver.solve(relaxed, &mut solution), QpStatus::Solved);
            assert_eq!(solver.solve(full, &mut solution), QpStatus::Solved);
            // The size changed, so the warm start was forgotten: a cold start.
            assert_eq!(solver.last_start(), SolveStart::Cold);
            alternating.column_mut(k).copy_from(&solution.x);
        }
    });
    assert_eq!(allocations, 0, "{allocations} allocations");
    for (k, (_, full)) in pairs.iter().enumerate() {
        let fresh = solve(full);
        for i in 0..n {
            assert_eq!(
                alternating[(i, k)].to_bits(),
                fresh.x[i].to_bits(),
                "problem {k}, x[{i}]"
            );
        }
    }
}

/// Calls `visit(run, tick, problem)` with every whole-body QP along two reaches. The WBC runs
/// open loop on the IK's ghost with the measured state perturbed each tick (joints ±0.02 rad,
/// base ±5 mm and ±0.01 rad, velocities ±0.1), so that the contact forces, the friction
/// pyramids and the feet rows see the variety a closed loop gives. The WBC's own solver is
/// Clarabel; `problem` is its full QP (torque rows and acceleration bounds included).
fn for_each_wbc_problem_of_reach_runs(
    model: &Model,
    mut visit: impl FnMut(usize, usize, &QpProblem),
) {
    use teleassist::robot::integrate;
    let runs = [
        (
            vec![
                handle_reach(model, RIGHT_PALM, -1.0),
                handle_reach(model, LEFT_PALM, 1.0),
            ],
            true,
        ),
        (vec![far_reach(model)], false),
    ];
    let mut noise = SplitMix(41);
    for (r, (reaches, chest)) in runs.iter().enumerate() {
        let settings = IkSettings::default();
        let dt = settings.dt;
        let q0 = nominal_configuration(model);
        let mut ik = IkSolver::new(model, settings, &q0).expect("IK builds");
        let mut wbc =
            WholeBodyController::new(model, WbcSettings::default(), &q0).expect("WBC builds");
        let mut ghost_q = q0.clone();
        let mut offset = DVector::zeros(model.nv());
        let mut measured_q = q0.clone();
        for tick in 0..400 {
            let targets = targets_at(reaches, *chest, (tick + 1) as f64 * dt);
            let output = ik.solve_tick(model, &ghost_q, &targets).clone();
            ghost_q.copy_from(&output.q);
            for (i, o) in offset.iter_mut().enumerate() {
                *o = match i {
                    0..3 => noise.uniform(-0.005, 0.005),
                    3..6 => noise.uniform(-0.01, 0.01),
                    _ => noise.uniform(-0.02, 0.02),
                };
            }
            integrate(model, &output.q, &offset, 1.0, &mut measured_q);
            for (j, joint) in model.joints().iter().enumerate() {
                measured_q[7 + j] = measured_q[7 + j].clamp(joint.lower_limit, joint.upper_limit);
            }
            let measured_v = output.v.map(|x| x + noise.uniform(-0.1, 0.1));
            let references = WbcReferences {
                ghost_q: &output.q,
                ghost_v: &output.v,
                targets: &targets,
            };
            wbc.compute_torques(&measured_q, &measured_v, &references);
            visit(r, tick, wbc.problem());
        }
    }
}

/// Every whole-body QP along two reaches (`for_each_wbc_problem_of_reach_runs`), solved by the
/// active-set solver (warm-started tick to tick, as in a controller) and by Clarabel.
#[test]
fn every_wbc_problem_of_reach_runs_agrees_with_clarabel() {
    let model = nadia();
    let (mut compared, mut rows_active, mut bounds_active) = (0, 0, 0);
    let mut worst = (0.0f64, 0.0f64);
    let mut solver = ActiveSetQp::default();
    let mut reference = clarabel();
    for_each_wbc_problem_of_reach_runs(&model, |r, tick, problem| {
        if tick == 0 {
            solver.forget_warm_start();
        }
        let ours = solve_with(&mut solver, problem);
        let theirs = solve_with(&mut reference, problem);
        let at = format!("run {r}, tick {tick}");
        assert_eq!(ours.status, QpStatus::Solved, "{at}");
        assert!(
            theirs.status.has_solution(),
            "{at}: Clarabel {:?}",
            theirs.status
        );
        // The active-set point is exact (feasible and KKT to 1e-8); Clarabel stops at a
        // 1e-8 relative gap, so ours is never worse and within 1e-6 of its objective.
        let (f, f_ref) = (objective(problem, &ours.x), objective(problem, &theirs.x));
        assert!(
            f <= f_ref + 1e-9 * (1.0 + f.abs()),
            "{at}: {f} vs Clarabel {f_ref}"
        );
        assert!(
            (f - f_ref).abs() <= 1e-6 * (1.0 + f.abs()),
            "{at}: {f} vs {f_ref}"
        );
        assert!(max_violation(problem, &ours.x) <= 1e-8, "{at}");
        assert!(kkt_residual(problem, &solver, &ours.x) <= 1e-8, "{at}");
        // The motion agrees closely. The split of the contact force over the pyramid edges
        // does not: with ρ weighted 1e-5, moving 1 N between edges changes the objective by
        // ~1e-5, inside Clarabel's stopping gap, so ρ gets a 1 N bound (of ~250 N per foot).
        let nv = model.nv();
        let n_rho = ours.x.len() - nv;
        let dqdd = (ours.x.rows(0, nv) - theirs.x.rows(0, nv)).amax();
        let drho = (ours.x.rows(nv, n_rho) - theirs.x.rows(nv, n_rho)).amax();
        assert!(dqdd < 1e-3, "{at}: q̈ differs by {dqdd} rad/s²");
        assert!(drho < 1.0, "{at}: ρ differs by {drho} N");
        worst = (worst.0.max(dqdd), worst.1.max(drho));
        compared += 1;
        for c in solver.active_set().0 {
            match c {
                Constraint::Row { .. } => rows_active += 1,
                Constraint::Bound { .. } => bounds_active += 1,
                Constraint::Equality(_) => {}
            }
        }
    });
    eprintln!(
        "{compared} WBC problems agree (q̈ within {:.1e} rad/s², ρ within {:.2} N); active over all ticks: {rows_active} torque rows, {bounds_active} bounds",
        worst.0, worst.1
    );
    // Unloaded sole corners put ρ on its lower bound, and the perturbed states drive a few
    // torque rows onto their limits: both kinds of inequality were exercised.
    assert!(bounds_active > 0 && rows_active > 0);
}

/// The whole-body QP without its torque rows and q̈ bounds (what the WBC solves first with
/// [`RelaxedWbcQp`]) of a full one.
fn relaxed_wbc_problem(full: &QpProblem, nv: usize) -> QpProblem {
    let mut relaxed = QpProblem::new(full.n(), full.a_eq.nrows(), 0);
    relaxed.p.copy_from(&full.p);
    relaxed.q.copy_from(&full.q);
    relaxed.a_eq.copy_from(&full.a_eq);
    relaxed.b_eq.copy_from(&full.b_eq);
    for i in nv..full.n() {
        relaxed.x_lower[i] = full.x_lower[i];
    }
    relaxed
}

/// Every relaxed whole-body QP of the reach runs, solved on its structure by [`RelaxedWbcQp`]
/// (warm-started tick to tick, as in the controller) and as a general QP by the active-set
/// solver: both methods are exact, so the points agree to rounding, the equalities hold and
/// no ρ is below its bound. The bounds are active on unloaded corners, so the working set is
/// exercised. [`RelaxedWbcQp::solve_relaxation`] on the full problem gives the copy's bits.
#[test]
fn every_relaxed_wbc_problem_of_reach_runs_agrees_with_the_active_set_solver() {
    let model = nadia();
    let nv = model.nv();
    let mut ours = RelaxedWbcQp::new(nv, 32, 18, 6);
    let mut in_place = RelaxedWbcQp::new(nv, 32, 18, 6);
    let mut general = ActiveSetQp::default();
    let (mut compared, mut at_bound, mut changes) = (0, 0, 0);
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for_each_wbc_problem_of_reach_runs(&model, |r, tick, full| {
        let problem = relaxed_wbc_problem(full, nv);
        let at = format!("run {r}, tick {tick}");
        let mine = solve_with(&mut ours, &problem);
        let theirs = solve_with(&mut general, &problem);
        // The controller's call: the full problem read in place, its rows and q̈ bounds set
        // aside — the same bits as the copy.
        let mut read_in_place = QpSolution::new(full.n());
        in_place.solve_relaxation(full, &mut read_in_place);
        let bits = |x: &DVector<f64>| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(read_in_place.status, mine.status, "{at}");
        assert_eq!(
            bits(&read_in_place.x),
            bits(&mine.x),
            "{at}: in place vs copy"
        );
        assert_eq!(mine.status, QpStatus::Solved, "{at}");
        assert_eq!(theirs.status, QpStatus::Solved, "{at}");
        let (f, f_ref) = (mine.objective, theirs.objective);
        let df = (f - f_ref).abs() / (1.0 + f.abs());
        let dqdd = (mine.x.rows(0, nv) - theirs.x.rows(0, nv)).amax();
        let drho = (mine.x.rows(nv, 32) - theirs.x.rows(nv, 32)).amax();
        assert!(df <= 1e-11, "{at}: objective {f} vs {f_ref}");
        assert!(dqdd <= 1e-7, "{at}: q̈ differs by {dqdd} rad/s²");
        assert!(drho <= 1e-6, "{at}: ρ differs by {drho} N");
        assert!(max_violation(&problem, &mine.x) <= 1e-8, "{at}");
        worst = (worst.0.max(df), worst.1.max(dqdd), worst.2.max(drho));
        at_bound += (nv..problem.n())
            .filter(|&i| mine.x[i] == problem.x_lower[i])
            .count();
        changes += mine.iterations;
        compared += 1;
    });
    eprintln!(
        "{compared} relaxed WBC problems agree (objective within {:.1e} relative, q̈ within {:.1e} rad/s², ρ within {:.1e} N); {at_bound} ρ at their bound over all ticks, {changes} working-set changes",
        worst.0, worst.1, worst.2
    );
    assert!(at_bound > 0 && changes > 0);
}
