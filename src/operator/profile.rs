//! Operator profiles (DESIGN §7): a TOML file describes a population of operators as one
//! distribution per parameter; an operator is one seeded draw from it.
//!
//! # File format
//!
//! ```toml
//! name = "expert"
//! description = "trained teleoperators"
//!
//! [motor]
//! fitts_intercept_s = { normal = { mean = 0.15, sd = 0.02 } }
//! fitts_slope_s_per_bit = { uniform = { low = 0.10, high = 0.15 } }
//! # ... every parameter of [motor], [tracking], [timing] and [awareness] below, and, if the
//! # optional [cognition] section is given, every parameter of it
//! ```
//!
//! A distribution is exactly one of `{ fixed = x }`, `{ normal = { mean, sd } }`,
//! `{ uniform = { low, high } }` (draws in `[low, high)`) or `{ lognormal = { median, sigma } }`
//! (`sigma` the standard deviation of the logarithm).
//!
//! # Physical bounds
//!
//! Every parameter has a domain (a duration is positive, a standard deviation non-negative, a
//! learning rate in (0, 1]). Validation requires each distribution to fit it: a fixed value or
//! a uniform's interval inside it, a normal's `mean ± 3 sd` inside it, a lognormal only for
//! quantities bounded below by zero and with `median·exp(3 sigma)` below any upper bound. A draw
//! outside the domain (probability below 0.14 % per bound for a valid file) is redrawn, at most
//! [`MAX_REDRAWS`] times; should every redraw fail (probability below 1e-180) the distribution's
//! centre (mean or median, inside the domain by validation) is used. Nothing is clamped.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use toml::Spanned;

use crate::random::{standard_normal, uniform};
use crate::scenario::Problem;
use crate::scenario::load::{FileError, Validator, toml_problem};
use crate::scenario::ranges::QuantityRange;
use std::f64::consts::PI;

/// Redraws of an out-of-domain normal or lognormal draw before falling back to its centre.
pub const MAX_REDRAWS: usize = 64;

/// The interval a parameter lives in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    pub low: f64,
    pub high: f64,
    /// `low` itself excluded.
    pub low_open: bool,
    /// `high` itself excluded.
    pub high_open: bool,
}

impl Domain {
    /// `[0, ∞)`: standard deviations, amplitudes.
    pub const NON_NEGATIVE: Domain = Domain {
        low: 0.0,
        high: f64::INFINITY,
        low_open: false,
        high_open: true,
    };
    /// `(0, ∞)`: durations, frequencies, slopes.
    pub const POSITIVE: Domain = Domain {
        low: 0.0,
        high: f64::INFINITY,
        low_open: true,
        high_open: true,
    };
    /// `(0, 1]`: learning rates.
    pub const UNIT_FRACTION: Domain = Domain {
        low: 0.0,
        high: 1.0,
        low_open: true,
        high_open: false,
    };
    /// `[0, 1)`: coefficients of variation of a positive duration.
    pub const SMALL_FRACTION: Domain = Domain {
        low: 0.0,
        high: 1.0,
        low_open: false,
        high_open: true,
    };
    /// `(0, 45)` Hz: below the Nyquist frequency of the 90 Hz tracker.
    pub const BELOW_TRACKER_NYQUIST_HZ: Domain = Domain {
        low: 0.0,
        high: 45.0,
        low_open: true,
        high_open: true,
    };

    /// Whether `x` lies in the domain (never for a non-finite `x`).
    pub fn contains(&self, x: f64) -> bool {
        let above = if self.low_open {
            x > self.low
        } else {
            x >= self.low
        };
        let below = if self.high_open {
            x < self.high
        } else {
            x <= self.high
        };
        x.is_finite() && above && below
    }

    fn describe(&self) -> String {
        let open = if self.low_open { '(' } else { '[' };
        let close = if self.high_open { ')' } else { ']' };
        let high = if self.high.is_infinite() {
            "∞".to_string()
        } else {
            self.high.to_string()
        };
        format!("{open}{}, {high}{close}", self.low)
    }
}

/// A validated population distribution of one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    Fixed(f64),
    Normal {
        mean: f64,
        sd: f64,
    },
    /// Draws in `[low, high)`.
    Uniform {
        low: f64,
        high: f64,
    },
    /// `exp(ln(median) + sigma·N(0, 1))`.
    LogNormal {
        median: f64,
        sigma: f64,
    },
}

impl Distribution {
    /// One draw inside `domain` (module documentation: redraws, never clamps).
    fn draw(&self, rng: &mut ChaCha8Rng, domain: Domain) -> f64 {
        let (draw, centre): (&dyn Fn(&mut ChaCha8Rng) -> f64, f64) = match *self {
            Distribution::Fixed(x) => return x,
            // [low, high) lies inside the domain by validation.
            Distribution::Uniform { low, high } => return uniform(rng, low, high),
            Distribution::Normal { mean, sd } => (&move |r| mean + sd * standard_normal(r), mean),
            Distribution::LogNormal { median, sigma } => (
                &move |r| median * (sigma * standard_normal(r)).exp(),
                median,
            ),
        };
        (0..MAX_REDRAWS)
            .map(|_| draw(rng))
            .find(|x| domain.contains(*x))
            .unwrap_or(centre)
    }

    /// The population standard deviation (the lognormal's from its moments).
    pub fn sd(&self) -> f64 {
        match *self {
            Distribution::Fixed(_) => 0.0,
            Distribution::Normal { sd, .. } => sd,
            Distribution::Uniform { low, high } => (high - low) / 12f64.sqrt(),
            Distribution::LogNormal { median, sigma } => {
                let s2 = sigma * sigma;
                median * ((s2.exp() - 1.0) * s2.exp()).sqrt()
            }
        }
    }

    /// The population mean.
    pub fn mean(&self) -> f64 {
        match *self {
            Distribution::Fixed(x) => x,
            Distribution::Normal { mean, .. } => mean,
            Distribution::Uniform { low, high } => 0.5 * (low + high),
            Distribution::LogNormal { median, sigma } => median * (0.5 * sigma * sigma).exp(),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct NormalFile {
    mean: f64,
    sd: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct UniformFile {
    low: f64,
    high: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct LogNormalFile {
    median: f64,
    sigma: f64,
}

/// A distribution as written: exactly one of the keys must be present (checked after parsing,
/// so that the error names the parameter and its line).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct DistributionFile {
    fixed: Option<f64>,
    normal: Option<NormalFile>,
    uniform: Option<UniformFile>,
    lognormal: Option<LogNormalFile>,
}

fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// What validating a profile found: problems (the file is refused) and warnings.
#[derive(Default)]
struct Found {
    problems: Vec<Problem>,
    warnings: Vec<Problem>,
}

/// Checks one parameter's distribution against its domain, then against its physical range
/// (`range.field` names it): the spread (a fixed value, a uniform's ends, a normal's mean ± 3 sd,
/// a lognormal's median·exp(±3 sigma)) must stay meaningful, and the centre (the value, the mean,
/// the median, the uniform's middle) should be plausible, else a warning. Every problem and
/// warning carries the parameter's line.
fn validate_distribution(
    text: &str,
    spanned: &Spanned<DistributionFile>,
    domain: Domain,
    quantity: &QuantityRange,
    found: &mut Found,
) -> Option<Distribution> {
    let field = quantity.field;
    let line = line_of(text, spanned.span().start);
    let mut v = Validator::default();
    let file = spanned.get_ref();
    let inside = |x: f64| domain.contains(x);
    let range = domain.describe();
    let given = [
        file.fixed.is_some(),
        file.normal.is_some(),
        file.uniform.is_some(),
        file.lognormal.is_some(),
    ]
    .iter()
    .filter(|&&g| g)
    .count();
    let distribution = if given != 1 {
        v.fail(
            field,
            format!(
                "exactly one of `fixed`, `normal`, `uniform`, `lognormal`; found {given} of them"
            ),
        );
        None
    } else if let Some(x) = file.fixed {
        if !inside(x) {
            v.fail(format!("{field}.fixed"), format!("{x} is outside {range}"));
        }
        Some(Distribution::Fixed(x))
    } else if let Some(NormalFile { mean, sd }) = file.normal {
        let mean_ok = inside(mean);
        if !mean_ok {
            v.fail(
                format!("{field}.normal.mean"),
                format!("{mean} is outside {range}"),
            );
        }
        if !(sd.is_finite() && sd > 0.0) {
            v.fail(
                format!("{field}.normal.sd"),
                format!("{sd} is not a positive finite number (use `fixed` for no spread)"),
            );
        } else if mean_ok && !(inside(mean - 3.0 * sd) && inside(mean + 3.0 * sd)) {
            v.fail(
                format!("{field}.normal.sd"),
                format!(
                    "mean ± 3 sd = [{}, {}] must lie inside {range} (use a lognormal or a \
                     uniform for a quantity this spread near its bound)",
                    mean - 3.0 * sd,
                    mean + 3.0 * sd
                ),
            );
        }
        Some(Distribution::Normal { mean, sd })
    } else if let Some(UniformFile { low, high }) = file.uniform {
        if !inside(low) {
            v.fail(
                format!("{field}.uniform.low"),
                format!("{low} is outside {range}"),
            );
        }
        let high_ok = high.is_finite() && high > low && (inside(high) || high == domain.high);
        if !high_ok {
            v.fail(
                format!("{field}.uniform.high"),
                format!("{high} must be finite, above low = {low} and at most the end of {range}"),
            );
        }
        Some(Distribution::Uniform { low, high })
    } else if let Some(LogNormalFile { median, sigma }) = file.lognormal {
        if domain.low > 0.0 {
            v.fail(
                format!("{field}.lognormal"),
                format!("a distribution that fits {range}; a lognormal spans (0, ∞)"),
            );
        }
        let median_ok = median.is_finite() && median > 0.0 && inside(median);
        if !median_ok {
            v.fail(
                format!("{field}.lognormal.median"),
                format!("{median} must be positive and inside {range}"),
            );
        }
        if !(sigma.is_finite() && sigma > 0.0) {
            v.fail(
                format!("{field}.lognormal.sigma"),
                format!("{sigma} is not a positive finite number (use `fixed` for no spread)"),
            );
        } else if median_ok && !inside(median * (3.0 * sigma).exp()) {
            v.fail(
                format!("{field}.lognormal.sigma"),
                format!(
                    "median·exp(3 sigma) = {} must lie inside {range}",
                    median * (3.0 * sigma).exp()
                ),
            );
        }
        Some(Distribution::LogNormal { median, sigma })
    } else {
        None
    };
    if let Some(d) = distribution.filter(|_| v.problems.is_empty()) {
        let (centre, [low, high]) = match d {
            Distribution::Fixed(x) => (x, [x, x]),
            Distribution::Normal { mean, sd } => (mean, [mean - 3.0 * sd, mean + 3.0 * sd]),
            Distribution::Uniform { low, high } => (0.5 * (low + high), [low, high]),
            Distribution::LogNormal { median, sigma } => (
                median,
                [median * (-3.0 * sigma).exp(), median * (3.0 * sigma).exp()],
            ),
        };
        let [m0, m1] = quantity.meaningful;
        let reach = if low < m0 { low } else { high };
        if low < m0 || high > m1 {
            v.physical_of(field, "the population reaches", reach, quantity);
        } else {
            v.physical_of(field, "its centre", centre, quantity);
        }
    }
    let ok = v.problems.is_empty();
    let at_line = |p: Problem| Problem {
        line: Some(line),
        ..p
    };
    found.problems.extend(v.problems.into_iter().map(at_line));
    found.warnings.extend(v.warnings.into_iter().map(at_line));
    distribution.filter(|_| ok)
}

/// Declares one `[section]` of a profile: its file struct, its validated distributions, its
/// drawn values and the domain of each parameter, from one list.
macro_rules! parameter_section {
    (
        $(#[$profile_doc:meta])* $Profile:ident,
        $(#[$params_doc:meta])* $Params:ident,
        $File:ident, $section:literal {
            $( $(#[$doc:meta])* $field:ident: $domain:expr,
               $unit:literal, [$p0:expr, $p1:expr], [$m0:expr, $m1:expr], $source:literal; )+
        }
    ) => {
        #[derive(Debug, Clone, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct $File {
            $( $field: Spanned<DistributionFile>, )+
        }

        $(#[$profile_doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $Profile {
            $( $(#[$doc])* pub $field: Distribution, )+
        }

        $(#[$params_doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $Params {
            $( $(#[$doc])* pub $field: f64, )+
        }

        impl $File {
            /// The section's physical ranges, in file order.
            const RANGES: &'static [QuantityRange] = &[$(
                QuantityRange {
                    field: concat!($section, ".", stringify!($field)),
                    unit: $unit,
                    plausible: [$p0, $p1],
                    meaningful: [$m0, $m1],
                    source: $source,
                },
            )+];

            fn validate(&self, text: &str, found: &mut Found) -> Option<$Profile> {
                let mut ranges = Self::RANGES.iter();
                $(
                    let $field = validate_distribution(
                        text,
                        &self.$field,
                        $domain,
                        ranges.next()?,
                        found,
                    );
                )+
                Some($Profile { $( $field: $field?, )+ })
            }
        }

        impl $Profile {
            /// One draw of every parameter, in declaration order.
            fn draw(&self, rng: &mut ChaCha8Rng) -> $Params {
                $Params { $( $field: self.$field.draw(rng, $domain), )+ }
            }
        }

        impl $Params {
            /// Whether every value lies in its parameter's domain.
            pub fn in_domain(&self) -> bool {
                true $( && $domain.contains(self.$field) )+
            }
        }
    };
}

parameter_section! {
    /// Population distributions of the motor model's parameters.
    MotorProfile,
    /// One operator's motor parameters.
    MotorParams,
    MotorFile, "motor" {
        /// Fitts' law intercept `a` of `MT = a + b log₂(D/W + 1)`, s.
        fitts_intercept_s: Domain::NON_NEGATIVE,
            "s", [0.0, 0.4], [0.0, 10.0],
            "MacKenzie 1992: Fitts intercepts of 0.1–0.2 s";
        /// Fitts' law slope `b`, s/bit.
        fitts_slope_s_per_bit: Domain::POSITIVE,
            "s/bit", [0.05, 0.4], [0.0, 10.0],
            "MacKenzie 1992: slopes of 0.1–0.2 s/bit, slower through a remote robot";
        /// Per-axis SD of the aimed endpoint's offset from the goal, m (speed-independent).
        constant_noise_m: Domain::NON_NEGATIVE,
            "m", [0.0, 0.03], [0.0, 1.0],
            "aimed endpoints scatter by millimetres to a couple of centimetres per axis";
        /// Per-axis SD of the aimed orientation's offset from the goal, rad.
        constant_noise_rad: Domain::NON_NEGATIVE,
            "rad", [0.0, 0.2], [0.0, PI],
            "aimed orientations scatter by a few degrees";
        /// Signal-dependent noise: per-axis SD of the path deviation per unit of current
        /// speed, m per m/s (and rad per rad/s for orientation), s.
        signal_dependent_noise_s: Domain::NON_NEGATIVE,
            "s", [0.0, 0.05], [0.0, 1.0],
            "Harris & Wolpert 1998: noise SD proportional to speed, a few percent of it";
        /// Correlation time of the signal-dependent deviation (a unit-variance
        /// Ornstein–Uhlenbeck process scaled by the speed), s.
        noise_correlation_s: Domain::POSITIVE,
            "s", [0.01, 1.0], [0.0, 60.0],
            "a path deviation smooth over a fraction of a reach";
        /// Physiological tremor frequency, Hz.
        tremor_frequency_hz: Domain::BELOW_TRACKER_NYQUIST_HZ,
            "Hz", [4.0, 12.0], [0.0, 45.0],
            "Elble & Koller 1990: physiological tremor 8–12 Hz, pathological down to 4 Hz";
        /// Physiological tremor amplitude per axis (peak of the sinusoid), m.
        tremor_amplitude_m: Domain::NON_NEGATIVE,
            "m", [0.0, 0.002], [0.0, 0.1],
            "Elble & Koller 1990: physiological tremor below 1 mm";
        /// Peak hand speed the operator allows itself when driving the robot, m/s: a reach
        /// takes at least `1.875·D/v` (the minimum-jerk peak is 1.875 times the mean speed), so
        /// that the robot can follow; `D` counts a turn at 0.1 m per radian.
        peak_speed_m_per_s: Domain::POSITIVE,
            "m/s", [0.05, 2.0], [0.0, 20.0],
            "human reaching peaks at 1–2 m/s; driving a robot, a few tenths";
    }
}

parameter_section! {
    /// Population distributions of the VR tracking noise.
    TrackingProfile,
    /// The tracking noise one operator's controller sees.
    TrackingParams,
    TrackingFile, "tracking" {
        /// Per-axis SD of the white position jitter of each tracked sample, m.
        jitter_m: Domain::NON_NEGATIVE,
            "m", [0.0, 0.005], [0.0, 0.5],
            "Niehorster et al. 2017: VR controller jitter sub-mm to mm";
        /// Per-axis SD of the white orientation jitter of each tracked sample, rad.
        jitter_rad: Domain::NON_NEGATIVE,
            "rad", [0.0, 0.05], [0.0, PI],
            "the same trackers' orientation jitter, hundredths of a degree to a few degrees";
    }
}

parameter_section! {
    /// Population distributions of the operator's timing.
    TimingProfile,
    /// One operator's mean times and their trial-to-trial variability.
    TimingParams,
    TimingFile, "timing" {
        /// Mean simple reaction time, s.
        reaction_time_s: Domain::POSITIVE,
            "s", [0.1, 1.0], [0.0, 60.0],
            "Card, Moran & Newell 1983: simple reaction time about 0.25 s, choice reactions longer";
        /// Mean time to read the assistance panel, s.
        panel_reading_s: Domain::POSITIVE,
            "s", [0.2, 10.0], [0.0, 600.0],
            "reading a few words at 3–5 words a second, with search";
        /// Mean time to judge a previewed motion, s.
        preview_judging_s: Domain::POSITIVE,
            "s", [0.2, 20.0], [0.0, 600.0],
            "one to a few looks along a previewed path";
        /// Trial-to-trial coefficient of variation of each of these times.
        trial_variability_cv: Domain::SMALL_FRACTION,
            "", [0.0, 0.6], [0.0, 1.0],
            "response-time coefficients of variation of 0.1–0.5";
        /// Mean time to look at the remote scene and judge where the hand is after a move
        /// (also the length of a pause in driving the joystick), s.
        visual_check_s: Domain::POSITIVE,
            "s", [0.1, 10.0], [0.0, 600.0],
            "a glance and a decision, a few reaction times";
        /// Joystick tilt held while executing an accepted motion, of full tilt.
        joystick_tilt: Domain::UNIT_FRACTION,
            "", [0.1, 1.0], [0.0, 1.0],
            "a tilt below a tenth barely moves the motion on";
        /// Rate of pauses while driving the joystick, per s (0: steady).
        joystick_pause_rate_per_s: Domain::NON_NEGATIVE,
            "1/s", [0.0, 2.0], [0.0, 100.0],
            "a pause every few seconds at most while executing";
    }
}

parameter_section! {
    /// Population distributions of the operator's perception of the remote scene.
    AwarenessProfile,
    /// One operator's awareness parameters.
    AwarenessParams,
    AwarenessFile, "awareness" {
        /// Perceived distance as a fraction of the true viewing distance.
        depth_bias_fraction: Domain::POSITIVE,
            "", [0.5, 1.2], [0.0, 10.0],
            "Renner, Velichkovsky & Helmert 2013: VR distances judged at 74 % on average, individual studies spread widely around it";
        /// SD of the believed position per metre of viewing distance.
        noise_per_metre: Domain::NON_NEGATIVE,
            "", [0.0, 0.2], [0.0, 10.0],
            "distance judgements scatter by a few to about twenty percent";
        /// Hand-to-object distance below which bias and noise shrink in proportion, m.
        near_hand_shrink_distance_m: Domain::POSITIVE,
            "m", [0.05, 1.0], [0.0, 10.0],
            "the hand-object offset is seen directly within tens of cm";
        /// Fraction of an observed error corrected in the belief after a failed attempt.
        learning_rate: Domain::UNIT_FRACTION,
            "", [0.05, 1.0], [0.0, 1.0],
            "a fraction of an observed error corrected on the next attempt";
        /// SD of the judged hand-to-object offset along the line of sight once the hand is at
        /// the object, m (the residual that remains when the offset is seen directly).
        contact_judgement_m: Domain::NON_NEGATIVE,
            "m", [0.0, 0.05], [0.0, 1.0],
            "residual depth misjudgement at the object: millimetres to a few cm";
        /// Believed hand-to-object offset below which the operator closes the gripper, m.
        align_tolerance_m: Domain::POSITIVE,
            "m", [0.002, 0.05], [0.0, 1.0],
            "closing the gripper within millimetres to a few cm of the grip";
        /// Fraction of the lever's travel the operator first turns it by, believing that
        /// unlatches the door (the latch itself is unseen).
        unlatch_turn_fraction: Domain::UNIT_FRACTION,
            "", [0.2, 1.0], [0.0, 1.0],
            "a first turn of a lever of a fifth to all of its travel";
    }
}

parameter_section! {
    /// Population distributions of the operator's decisions and orientation (DESIGN §7,
    /// human factors); an optional section.
    CognitionProfile,
    /// One operator's decision and orientation times ([`CognitionParams::NONE`] without the
    /// section: decisions cost no time beyond the other sections' reactions and looks).
    CognitionParams,
    CognitionFile, "cognition" {
        /// Mean time to prepare each decision that follows something gone wrong (diagnosing a
        /// failed attempt before the retry, giving up on the assistance before taking over)
        /// and each decision of the assisted workflow (pressing assist, accepting or rejecting
        /// a preview), s.
        mental_preparation_s: Domain::NON_NEGATIVE,
            "s", [0.0, 5.0], [0.0, 600.0],
            "Card, Moran & Newell 1980: the keystroke-level model's mental preparation M = 1.35 s";
        /// Mean time to get oriented in the remote scene at the start of a trial, before the
        /// first action (by either method), s.
        orientation_s: Domain::NON_NEGATIVE,
            "s", [0.0, 30.0], [0.0, 600.0],
            "Chen, Haas & Barnes 2007: remote views cost situational awareness; how long is free (to be calibrated)";
    }
}

impl CognitionParams {
    /// No decision or orientation time (a profile without `[cognition]`).
    pub const NONE: CognitionParams = CognitionParams {
        mental_preparation_s: 0.0,
        orientation_s: 0.0,
    };
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    name: String,
    description: String,
    motor: MotorFile,
    tracking: TrackingFile,
    timing: TimingFile,
    awareness: AwarenessFile,
    cognition: Option<CognitionFile>,
}

/// A validated operator population.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatorProfile {
    pub name: String,
    pub description: String,
    pub motor: MotorProfile,
    pub tracking: TrackingProfile,
    pub timing: TimingProfile,
    pub awareness: AwarenessProfile,
    /// `None`: the file has no `[cognition]` section.
    pub cognition: Option<CognitionProfile>,
}

/// One operator: a draw of every parameter of a profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatorParams {
    pub motor: MotorParams,
    pub tracking: TrackingParams,
    pub timing: TimingParams,
    pub awareness: AwarenessParams,
    pub cognition: CognitionParams,
}

impl OperatorParams {
    /// Whether every parameter lies in its domain.
    pub fn in_domain(&self) -> bool {
        self.motor.in_domain()
            && self.tracking.in_domain()
            && self.timing.in_domain()
            && self.awareness.in_domain()
            && self.cognition.in_domain()
    }
}

impl OperatorProfile {
    /// One operator of the population: a pure function of the profile and `seed` (one
    /// `ChaCha8Rng` seeded from it, parameters drawn in file-schema order; the optional
    /// sections last, so that adding one leaves the other sections' draws as they were).
    pub fn sample(&self, seed: u64) -> OperatorParams {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        OperatorParams {
            motor: self.motor.draw(&mut rng),
            tracking: self.tracking.draw(&mut rng),
            timing: self.timing.draw(&mut rng),
            awareness: self.awareness.draw(&mut rng),
            cognition: self
                .cognition
                .map_or(CognitionParams::NONE, |c| c.draw(&mut rng)),
        }
    }
}

/// A profile file that cannot be used.
pub type ProfileError = FileError;

/// Reads and validates a profile file.
pub fn load_profile(path: &Path) -> Result<OperatorProfile, ProfileError> {
    let text = std::fs::read_to_string(path).map_err(|source| FileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_profile(&text, path)
}

/// Parses and validates profile text; `path` names the file in errors. Every semantic problem
/// is reported, each with its field path and the line of its parameter.
pub fn parse_profile(text: &str, path: &Path) -> Result<OperatorProfile, ProfileError> {
    parse_profile_with_warnings(text, path).map(|(profile, _)| profile)
}

/// Every parameter's physical range ([`crate::scenario::ranges`]'s rule), in file order.
pub fn profile_ranges() -> Vec<QuantityRange> {
    [
        MotorFile::RANGES,
        TrackingFile::RANGES,
        TimingFile::RANGES,
        AwarenessFile::RANGES,
        CognitionFile::RANGES,
    ]
    .concat()
}

/// [`parse_profile`], with the parameters whose centre lies outside its plausible range as
/// warnings.
pub fn parse_profile_with_warnings(
    text: &str,
    path: &Path,
) -> Result<(OperatorProfile, Vec<Problem>), ProfileError> {
    let invalid = |problems| FileError::Invalid {
        path: path.to_path_buf(),
        problems,
    };
    let file: ProfileFile =
        toml::from_str(text).map_err(|e| invalid(vec![toml_problem(text, &e)]))?;
    let mut v = Validator::default();
    if file.name.trim().is_empty() {
        v.fail("name", "a non-empty name");
    }
    let mut found = Found {
        problems: v.problems,
        warnings: Vec::new(),
    };
    let motor = file.motor.validate(text, &mut found);
    let tracking = file.tracking.validate(text, &mut found);
    let timing = file.timing.validate(text, &mut found);
    let awareness = file.awareness.validate(text, &mut found);
    let cognition = file.cognition.map(|c| c.validate(text, &mut found));
    match (motor, tracking, timing, awareness, cognition) {
        (Some(motor), Some(tracking), Some(timing), Some(awareness), cognition)
            if found.problems.is_empty() && cognition.is_none_or(|c| c.is_some()) =>
        {
            let profile = OperatorProfile {
                name: file.name,
                description: file.description,
                motor,
                tracking,
                timing,
                awareness,
                cognition: cognition.flatten(),
            };
            Ok((profile, found.warnings))
        }
        _ => Err(invalid(found.problems)),
    }
}
