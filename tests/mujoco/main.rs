//! The MuJoCo plant, built only with the `mujoco` feature (`required-features` in Cargo.toml):
//! `cargo test --features mujoco --test mujoco`, after scripts/fetch-mujoco.sh.

#[path = "../support/mod.rs"]
mod support;

mod mujoco_plant;
