//! The one support module of the test binaries, included by each `tests/<group>/main.rs` as
//! `#[path = "../support/mod.rs"] mod support;`: the repository's files, the counting
//! allocator (the binary's `#[global_allocator]`), the acceptance checks that the rapier and
//! the MuJoCo plant are both held to, and the set-ups several tests share. A binary uses only
//! part of it, hence `dead_code` is allowed here.

#![allow(dead_code)]

pub mod box_qp;
pub mod counting_alloc;
pub mod door_checks;
pub mod feasibility_setup;
pub mod qp_cases;
pub mod stand_checks;
pub mod wbc_checks;
pub mod world;

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::{Command, Output};

use teleassist::robot::{Model, nadia_urdf_path};

/// The repository root, which the tests read their files from.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// nadia.urdf as a model.
pub fn nadia() -> Model {
    Model::from_urdf_file(nadia_urdf_path()).expect("nadia.urdf loads")
}

/// nadia.urdf as (model, text): the plants build from the text.
pub fn nadia_urdf() -> (Model, String) {
    let text =
        std::fs::read_to_string(nadia_urdf_path()).expect("robots/nadia/nadia.urdf is readable");
    let model = Model::from_urdf_str(&text).expect("nadia.urdf is a valid model");
    (model, text)
}

/// Runs the `teleassist` binary with `args` from the repository root and waits for it.
pub fn teleassist(args: &[impl AsRef<OsStr>]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_teleassist"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the teleassist binary runs")
}
