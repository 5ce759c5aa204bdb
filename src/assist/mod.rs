//! The assistance stack (paper §II-F, §III; DESIGN §5.3–5.5): for now the ProMP-to-template
//! blending and the interface's state machine; affordance templates and the autonomy that
//! drives the machine follow.

pub mod blend;
pub mod interface;

pub use blend::{
    BlendError, BlendProfile, Normalization, PaperCondition, Sigmoid, blend_pose, find_b,
};
pub use interface::{
    AssistState, AssistanceInterface, Cause, Event, Ignored, ReferenceLength, Signal,
    is_allowed_transition,
};
