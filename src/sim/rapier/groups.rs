//! The rapier plant's collision groups: the robot collides with the environment only (never
//! with itself), the environment with everything, and door leaves with the robot only (not the
//! floor or the frame they would rub on).

use rapier3d_f64::geometry::{Group, InteractionGroups, InteractionTestMode};

/// Robot colliders: members of group 1, colliding with group 2 (the environment) only.
pub(super) const ROBOT_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
/// Environment colliders: members of group 2, colliding with everything.
pub(super) const ENVIRONMENT_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::ALL, InteractionTestMode::And);
/// Moving parts of the world (door leaves): environment for the robot, but touching only the
/// robot (not the floor or the door frame they would rub on).
pub(super) const DOOR_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
