//! Blending the ProMP's reference into the affordance template (paper §II-F, eqs. 9–10;
//! DESIGN §5.4).
//!
//! Over the last `N_b` samples of the conditioned ProMP the reference becomes
//! `y' = (1 − α) y_ProMP + α y⁰_AT` (positions lerp, orientations slerp), with
//! `α(x) = 1 / (1 + a e^{−b (x − c)})` at `x = i / N_b`, `i = 0 … N_b`.
//!
//! The paper asks for `α(0) = 0`, `α(1) = 1` and `0.8 < α(0.7) < 0.9`. A logistic never reaches 0
//! or 1, so the default profile is normalized, `(α(x) − α(0)) / (α(1) − α(0))`, which meets the
//! end conditions exactly for any increasing logistic. IHMC's public implementation uses the raw
//! logistic with `a = 4, b = 18, c = 0.2, N_b = 25`; its `α(0.7) ≈ 0.9995` is outside the paper's
//! band and `α(0) ≈ 0.007`, but it runs as [`BlendProfile::ihmc`] for comparison.

use crate::pose::{Pose, interpolate_pose};

/// The logistic `α(x) = 1 / (1 + a e^{−b (x − c)})` of paper eq. 10.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sigmoid {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

impl Sigmoid {
    /// The raw logistic at `x`.
    pub fn raw(&self, x: f64) -> f64 {
        1.0 / (1.0 + self.a * (-self.b * (x - self.c)).exp())
    }
}

/// Whether α is the raw logistic or rescaled to span exactly [0, 1] over x ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Normalization {
    /// `(α(x) − α(0)) / (α(1) − α(0))`: exactly 0 at 0 and 1 at 1 (the paper's conditions).
    Normalized,
    /// The logistic as written in eq. 10 (IHMC's implementation).
    Raw,
}

/// A blending profile: the sigmoid, its normalization and the number of blending samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlendProfile {
    pub sigmoid: Sigmoid,
    pub normalization: Normalization,
    /// `N_b`: the blend spans the last `N_b + 1` samples of the ProMP (`i = 0 … N_b`).
    pub samples: usize,
}

/// A profile that cannot be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BlendError {
    #[error("blending parameter `{field}` is {value}, expected {expected}")]
    InvalidParameter {
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("the number of blending samples is 0, expected at least 1")]
    NoSamples,
    #[error(
        "the sigmoid is flat over [0, 1] in floating point (α(0) = α(1) = {value}); it cannot be normalized"
    )]
    Flat { value: f64 },
    #[error(
        "no b in [{b_min}, {b_max}] gives α(0.7) = {target} with a = {a}, c = {c} (normalized)"
    )]
    NoSolution {
        a: f64,
        c: f64,
        target: f64,
        b_min: f64,
        b_max: f64,
    },
}

/// One of the paper's three conditions that a profile misses, with the value it has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PaperCondition {
    /// `α(0) = 0` (the blend starts on the ProMP).
    StartsAtZero { alpha_at_0: f64 },
    /// `α(1) = 1` (the blend ends on the template).
    EndsAtOne { alpha_at_1: f64 },
    /// `0.8 < α(0.7) < 0.9` (an early hand-over that still leaves a smooth tail).
    BandAt07 { alpha_at_07: f64 },
    /// `α ∈ [0, 1]` and non-decreasing over x ∈ [0, 1] (a raw logistic with `a < 0` exceeds 1;
    /// with `a · b < 0` it decreases).
    NotIncreasingInUnitInterval { a: f64, b: f64 },
}

/// Where the paper's band on `α(0.7)` lies (open interval).
pub const PAPER_BAND_AT_07: (f64, f64) = (0.8, 0.9);

/// The target `α(0.7)` of the default profile: the middle of the paper's band.
pub const DEFAULT_ALPHA_AT_07: f64 = 0.85;

impl Default for BlendProfile {
    fn default() -> Self {
        BlendProfile::paper()
    }
}

impl BlendProfile {
    /// The default: IHMC's `a = 4`, `c = 0.2`, `N_b = 25`, normalized, with `b` such that
    /// `α(0.7) = 0.85` (the middle of the paper's band; [`find_b`] reproduces it, see the tests).
    pub fn paper() -> BlendProfile {
        BlendProfile {
            sigmoid: Sigmoid {
                a: 4.0,
                b: PAPER_DEFAULT_B,
                c: 0.2,
            },
            normalization: Normalization::Normalized,
            samples: 25,
        }
    }

    /// IHMC's public implementation: raw logistic, `a = 4, b = 18, c = 0.2, N_b = 25`.
    pub fn ihmc() -> BlendProfile {
        BlendProfile {
            sigmoid: Sigmoid {
                a: 4.0,
                b: 18.0,
                c: 0.2,
            },
            normalization: Normalization::Raw,
            samples: 25,
        }
    }

    /// Checks that α is defined and finite on [0, 1]: finite parameters, `b ≠ 0`, no pole
    /// (`1 + a e^{−b (x − c)} = 0` at `x* = c + ln(−a) / b` when `a < 0`) in [0, 1], `N_b ≥ 1`,
    /// and, normalized, `α(1) ≠ α(0)` in floating point. The paper takes `a, b, c ∈ ℝ`, so
    /// negative values are allowed here; whether the result meets the paper's conditions is
    /// [`BlendProfile::paper_violations`]'s question.
    pub fn validate(&self) -> Result<(), BlendError> {
        let Sigmoid { a, b, c } = self.sigmoid;
        let invalid = |field, value, expected| BlendError::InvalidParameter {
            field,
            value,
            expected,
        };
        if !a.is_finite() {
            return Err(invalid("a", a, "a finite number"));
        }
        if !(b.is_finite() && b != 0.0) {
            return Err(invalid("b", b, "a finite number other than 0"));
        }
        if !c.is_finite() {
            return Err(invalid("c", c, "a finite number"));
        }
        if a < 0.0 {
            let pole = c + (-a).ln() / b;
            if (0.0..=1.0).contains(&pole) {
                return Err(invalid(
                    "a",
                    a,
                    "no pole of α in [0, 1] (with a < 0, x = c + ln(−a)/b must lie outside)",
                ));
            }
        }
        if self.samples == 0 {
            return Err(BlendError::NoSamples);
        }
        let (start, end) = (self.sigmoid.raw(0.0), self.sigmoid.raw(1.0));
        if !(start.is_finite() && end.is_finite()) {
            return Err(invalid("a", a, "α finite at 0 and 1"));
        }
        if self.normalization == Normalization::Normalized && end == start {
            return Err(BlendError::Flat { value: start });
        }
        Ok(())
    }

    /// `α(x)` for `x` clamped to [0, 1]. Assumes [`BlendProfile::validate`] passed.
    pub fn alpha(&self, x: f64) -> f64 {
        let x = x.clamp(0.0, 1.0);
        match self.normalization {
            Normalization::Raw => self.sigmoid.raw(x),
            Normalization::Normalized => {
                let start = self.sigmoid.raw(0.0);
                (self.sigmoid.raw(x) - start) / (self.sigmoid.raw(1.0) - start)
            }
        }
    }

    /// `α` at blending sample `i` of `0 … N_b`.
    pub fn alpha_at_sample(&self, i: usize) -> f64 {
        self.alpha(i as f64 / self.samples as f64)
    }

    /// The paper's conditions this profile misses (empty: it conforms). `α(0)` and `α(1)` are
    /// compared exactly, as the paper states them. Assumes [`BlendProfile::validate`] passed.
    pub fn paper_violations(&self) -> Vec<PaperCondition> {
        let mut missed = Vec::new();
        let (at_0, at_1, at_07) = (self.alpha(0.0), self.alpha(1.0), self.alpha(0.7));
        if at_0 != 0.0 {
            missed.push(PaperCondition::StartsAtZero { alpha_at_0: at_0 });
        }
        if at_1 != 1.0 {
            missed.push(PaperCondition::EndsAtOne { alpha_at_1: at_1 });
        }
        if !(at_07 > PAPER_BAND_AT_07.0 && at_07 < PAPER_BAND_AT_07.1) {
            missed.push(PaperCondition::BandAt07 { alpha_at_07: at_07 });
        }
        // Without a pole, α is monotone with the sign of a·b (dα/dx = a b e^{−b(x−c)} α²); the
        // normalized form is then increasing from 0 to 1 whatever that sign. The raw form is
        // increasing and inside (0, 1) only for a, b > 0.
        let Sigmoid { a, b, .. } = self.sigmoid;
        if self.normalization == Normalization::Raw && !(a >= 0.0 && b > 0.0) {
            missed.push(PaperCondition::NotIncreasingInUnitInterval { a, b });
        }
        missed
    }

    /// Whether the profile is valid and meets all three of the paper's conditions.
    pub fn meets_paper_conditions(&self) -> bool {
        self.validate().is_ok() && self.paper_violations().is_empty()
    }

    /// Blends the tail of a ProMP reference into the template's first waypoint, in place: the
    /// last `N_b + 1` samples get `α(i / N_b)`, `i = 0 … N_b`, so the first of them is the ProMP
    /// and the last is `at_first`. A reference with `N_b` samples or fewer is blended over all
    /// of its samples with the same end conditions (`x = i / (len − 1)`).
    pub fn blend_tail(&self, reference: &mut [Pose], at_first: &Pose) {
        let len = reference.len();
        if len == 0 {
            return;
        }
        let span = self.samples.min(len - 1);
        let first = len - 1 - span;
        for (i, pose) in reference[first..].iter_mut().enumerate() {
            let x = if span == 0 {
                1.0
            } else {
                i as f64 / span as f64
            };
            *pose = blend_pose(pose, at_first, self.alpha(x));
        }
    }
}

/// Paper eq. 9 for one sample: `(1 − α) y_ProMP + α y⁰_AT`, orientation by slerp.
pub fn blend_pose(promp: &Pose, template_first: &Pose, alpha: f64) -> Pose {
    interpolate_pose(promp, template_first, alpha)
}

/// `b` of the default profile: `find_b(4, 0.2, 0.85)`, kept as a constant so that the default
/// needs no search (the tests check that the two agree).
const PAPER_DEFAULT_B: f64 = 5.989_837_496_131_592;

/// Search range of [`find_b`].
const B_RANGE: (f64, f64) = (1e-3, 1e3);

/// The smallest `b` in `[1e-3, 1e3]` for which the normalized sigmoid with `a` and `c` has
/// `α(0.7) = target` (to 1e-12), i.e. the gentlest profile with that hand-over.
///
/// `α(0.7)` is not monotone in `b` for every `(a, c)` (with `c > 0.7` it first rises, then
/// falls toward 0), so a geometric scan finds the first bracket and bisection refines it.
pub fn find_b(a: f64, c: f64, target: f64) -> Result<f64, BlendError> {
    if !(target.is_finite() && target > 0.0 && target < 1.0) {
        return Err(BlendError::InvalidParameter {
            field: "target",
            value: target,
            expected: "a number in (0, 1)",
        });
    }
    let residual = |b: f64| -> Option<f64> {
        let profile = BlendProfile {
            sigmoid: Sigmoid { a, b, c },
            normalization: Normalization::Normalized,
            samples: 1,
        };
        profile.validate().ok()?;
        Some(profile.alpha(0.7) - target)
    };
    BlendProfile {
        sigmoid: Sigmoid { a, b: 1.0, c },
        normalization: Normalization::Raw,
        samples: 1,
    }
    .validate()?;
    const STEPS: usize = 600;
    let ratio = (B_RANGE.1 / B_RANGE.0).powf(1.0 / STEPS as f64);
    let mut lower = B_RANGE.0;
    let mut lower_residual = residual(lower);
    for step in 1..=STEPS {
        let upper = B_RANGE.0 * ratio.powi(step as i32);
        let upper_residual = residual(upper);
        if let (Some(r_lo), Some(r_hi)) = (lower_residual, upper_residual) {
            if r_lo == 0.0 {
                return Ok(lower);
            }
            if r_lo.signum() != r_hi.signum() {
                return Ok(bisect(&residual, lower, upper, r_lo));
            }
        }
        lower = upper;
        lower_residual = upper_residual;
    }
    Err(BlendError::NoSolution {
        a,
        c,
        target,
        b_min: B_RANGE.0,
        b_max: B_RANGE.1,
    })
}

fn bisect(residual: &impl Fn(f64) -> Option<f64>, mut lo: f64, mut hi: f64, r_lo: f64) -> f64 {
    let sign_lo = r_lo.signum();
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        match residual(mid) {
            Some(r) if r.signum() == sign_lo => lo = mid,
            Some(_) => hi = mid,
            None => break,
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_b_is_what_find_b_returns() {
        let b = find_b(4.0, 0.2, DEFAULT_ALPHA_AT_07).expect("a solution exists");
        assert!(
            (b - PAPER_DEFAULT_B).abs() < 1e-9,
            "find_b gives {b:.15}, the constant is {PAPER_DEFAULT_B}"
        );
        let alpha = BlendProfile::paper().alpha(0.7);
        assert!((alpha - DEFAULT_ALPHA_AT_07).abs() < 1e-9, "{alpha}");
    }

    #[test]
    fn paper_profile_conforms_and_ihmc_does_not() {
        assert!(BlendProfile::paper().meets_paper_conditions());
        let ihmc = BlendProfile::ihmc();
        assert!(ihmc.validate().is_ok());
        let missed = ihmc.paper_violations();
        assert_eq!(missed.len(), 3, "{missed:?}");
        let PaperCondition::BandAt07 { alpha_at_07 } = missed[2] else {
            panic!("{missed:?}");
        };
        // DESIGN §5.4: IHMC's parameters give α(0.7) ≈ 0.9995.
        assert!((alpha_at_07 - 0.9995).abs() < 1e-4, "{alpha_at_07}");
    }
}
