//! Probabilistic movement primitives (paper §II-A–D, DESIGN §5.1).
//!
//! - [`basis`]: normalized Gaussian RBFs, presets `ihmc` and `dfki`, `Φ` and `dΦ/dz`.
//! - [`model`]: the weight distribution [`ProMP`] and its learning (paper eqs. 1–3).
//! - [`condition`]: Bayes update on via-points and the goal (paper eqs. 5–8).
//! - [`recognize`]: paper eq. 4, log-likelihood and posterior over tasks.
//! - [`phase`]: motion start, `n_obs`, observed prefixes, phases and time modulation.
//! - [`speed`]: the user's speed factor estimated from an observed prefix.
//! - [`outlier`]: Mahalanobis outlier check and mapping onto the k-σ ellipsoid.
//! - [`pose`]: pose/orientation ProMPs through the SO(3) log map; body-part sets.
//! - [`io`]: demonstration CSV, model JSON, trajectory CSV.
//! - [`ihmc`]: ProMP JSON files of IHMC's `promp` library.
//! - [`spread`]: per-sample angular spread of orientation ProMPs.
//! - [`evaluation`]: leave-one-out evaluation of conditioning (the two report jobs).
//! - [`synthetic`]: seeded synthetic door-handle reach demonstrations.
//! - [`error`]: error enums.
//!
//! Weight vectors are dimension-major, `w[d * m + i]`.

pub mod basis;
pub mod condition;
pub mod error;
pub mod evaluation;
pub mod ihmc;
pub mod io;
pub mod model;
pub mod outlier;
pub mod phase;
pub mod pose;
pub mod recognize;
pub mod speed;
pub mod spread;
pub mod synthetic;

pub use basis::{Basis, BasisPreset};
pub use condition::{ObservationNoise, ViaPoint};
pub use error::{DataError, PrompError};
pub use model::{LearnOptions, Learned, PhaseAlignment, ProMP};
pub use outlier::OutlierReport;
pub use phase::{MotionStartDetector, ObservedPrefix};
pub use pose::{BodyPartSet, LearnedPose, PoseProMP, ValueLayout};
pub use recognize::{Decision, Recognition, RecognitionOptions, TaskScore};
pub use speed::{SpeedEstimate, SpeedSearch};
