//! Build set-up of the optional `mujoco` feature (DESIGN §6.3): checks that the MuJoCo 3.17.0
//! library that `.cargo/config.toml` points mujoco-rs at is there and is that version, and
//! gives every binary and test an rpath to it. Without the feature it does nothing.

use std::path::{Path, PathBuf};

const VERSION: &str = "3.17.0";
/// `mjVERSION_HEADER` of that version's `mujoco.h`.
const HEADER_VERSION: &str = "3017000";
const FIX: &str = "run scripts/fetch-mujoco.sh, which fetches MuJoCo 3.17.0 into third_party/";

fn fail(message: String) -> ! {
    eprintln!("error: {message}; {FIX}");
    std::process::exit(1);
}

fn header_version(header: &Path) -> Option<String> {
    let text = std::fs::read_to_string(header).ok()?;
    text.lines().find_map(|line| {
        let rest = line.strip_prefix("#define mjVERSION_HEADER")?;
        Some(rest.split_whitespace().next()?.to_string())
    })
}

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") else {
        fail(
            "the `mujoco` feature needs MUJOCO_DYNAMIC_LINK_DIR (.cargo/config.toml sets it)"
                .into(),
        )
    };
    let lib_dir = PathBuf::from(dir);
    let lib = lib_dir.join(format!("libmujoco.so.{VERSION}"));
    if !lib.is_file() {
        fail(format!(
            "the `mujoco` feature needs MuJoCo {VERSION}, and {} does not exist",
            lib.display()
        ));
    }
    let header = lib_dir.join("../include/mujoco/mujoco.h");
    match header_version(&header) {
        Some(v) if v == HEADER_VERSION => {}
        Some(v) => fail(format!(
            "{} is MuJoCo version {v}, expected {HEADER_VERSION} ({VERSION})",
            header.display()
        )),
        None => fail(format!(
            "{} is missing or has no mjVERSION_HEADER",
            header.display()
        )),
    }
    println!("cargo::rerun-if-changed={}", lib.display());
    println!("cargo::rerun-if-changed={}", header.display());
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", lib_dir.display());
}
