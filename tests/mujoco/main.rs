//! The MuJoCo plant, built only with the `mujoco` feature (`required-features` in Cargo.toml; on
//! by default, so `cargo test` runs it).

#[path = "../support/mod.rs"]
mod support;

mod mujoco_plant;
