//! The world objects of a scenario, engine-neutral: what a door, a grasp and a punch target
//! are, laid out, tested and read out the same way by every plant (DESIGN §6.3). Only parry
//! (shapes and contact queries) and nalgebra enter here; the engines build their own bodies
//! from these descriptions.
//!
//! - [`door`]: door geometry in the door frame, the lever's mass properties, the latch rule,
//!   the door state a plant reports.
//! - [`grasp`]: the palm-to-lever tolerance test and the nearest lever.
//! - [`target`]: punch targets as sensor boxes tested with parry after each step, touches with
//!   their impact speed.
//! - `collision`: the robot's collision primitives from its URDF, as parry shapes.
//! - `convert`: nalgebra ↔ parry/glam values.
//! - [`DoorId`], [`TargetId`], [`WorldBox`]: handles of the objects and their plain boxes.

pub(crate) mod collision;
pub(crate) mod convert;
pub mod door;
pub mod grasp;
mod handles;
pub mod target;

pub use handles::{DoorId, TargetId, WorldBox, WorldBoxKind};
