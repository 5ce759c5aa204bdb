//! The assistance stack (paper §II-F, §III; DESIGN §5.3–5.5): for now the ProMP-to-template
//! blending; affordance templates and the assistance state machine follow.

pub mod blend;

pub use blend::{
    BlendError, BlendProfile, Normalization, PaperCondition, Sigmoid, blend_pose, find_b,
};
