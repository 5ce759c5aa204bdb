//! The models: what the lower layers read and compute, without a plant. The robot model
//! (rigid-body laws on random robots and on nadia.urdf, Pinocchio's numbers, the frame
//! acceleration drift, no allocation per call, malformed URDFs), nadia.urdf against its README,
//! the ProMP engine (its laws, movement_primitives' numbers, bad input), and the scenario files
//! (every committed one validates and round-trips; each broken one gets its own problem).

#[path = "../support/mod.rs"]
mod support;

mod nadia_model;
mod promp_bad_input;
mod promp_crosscheck;
mod promp_properties;
mod robot_bad_input;
mod robot_frame_acceleration;
mod robot_no_alloc;
mod robot_pinocchio;
mod robot_properties;
mod scenario_bad_input;
mod scenario_files;
