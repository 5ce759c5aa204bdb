//! The assistance stack (paper §II-F, §III; DESIGN §5.3–5.5): affordance templates, the
//! ProMP-to-template blending, the interface's state machine and the prediction (recognition
//! and conditioning in the object frame), and the autonomy loop that drives them.

pub mod affordance;
pub mod autonomy;
pub mod blend;
pub mod interface;
pub mod predict;

pub use affordance::{
    AffordanceTemplate, BindError, DoorKinematics, GripperAction, TemplateError, Waypoint,
    WaypointFrame, WorldWaypoint, fingers_down_grip, load_template, load_template_with_warnings,
    load_templates_in, parse_template, parse_template_with_warnings,
};
pub use autonomy::{
    Autonomy, AutonomyCommand, AutonomyError, AutonomySettings, CommandSource, LinkedTask,
    LogEntry, OperatorInput, Preview, Recognized, RobotView,
};
pub use blend::{
    BlendError, BlendProfile, Normalization, PaperCondition, Sigmoid, blend_pose, find_b,
};
pub use interface::{
    AssistState, AssistanceInterface, AssistanceSpec, Cause, Event, Ignored, Joystick,
    ReferenceLength, Signal, is_allowed_transition,
};
