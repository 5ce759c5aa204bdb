//! The world: the rapier plant against the robot model, standing under the joint hold, the
//! doors (latch, hinge, handle), grasps and punch targets, the door geometry's laws, fiducial
//! perception, and no allocation per tick in the plant's read-outs and the camera.

#[path = "../support/mod.rs"]
mod support;

mod perception;
mod perception_alloc;
mod sim_alloc;
mod sim_door;
mod sim_door_alloc;
mod sim_door_properties;
mod sim_grasp;
mod sim_plant;
mod sim_punch;
mod sim_stand;
