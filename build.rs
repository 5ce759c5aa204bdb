//! Build set-up of the `mujoco` feature, on by default (DESIGN §6.3): checks that MuJoCo 3.17.0 is
//! where scripts/fetch-mujoco.sh puts it (`third_party/mujoco-3.17.0`, or the directory named
//! by `TELEASSIST_MUJOCO_DIR`, with `lib/` and `include/`), adds its `lib/` to the link search
//! path and gives every binary and test an rpath to it. Without the feature it does nothing.
//!
//! When the default directory has no library, the build runs scripts/fetch-mujoco.sh itself
//! (pip downloads the PyPI wheel), so that `cargo build` is the whole set-up.
//! It does not fetch when told not to (`CARGO_NET_OFFLINE=true`, or
//! `TELEASSIST_MUJOCO_FETCH=never`) or when `TELEASSIST_MUJOCO_DIR` names the directory: then,
//! and when the fetch fails (offline), the build stops saying so and naming the script.
//!
//! mujoco-rs itself links `-lmujoco` from `.cargo/mujoco-link`, a linker script naming the
//! versioned library, so that its own build script never fails first: a build without the
//! library stops here, with the script to run.

use std::path::{Path, PathBuf};

const VERSION: &str = "3.17.0";
/// `mjVERSION_HEADER` of that version's `mujoco.h`.
const HEADER_VERSION: &str = "3017000";
const FIX: &str = "run scripts/fetch-mujoco.sh, which fetches MuJoCo 3.17.0 into third_party/, \
                   or build with `--no-default-features` for the rapier plant alone";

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

/// Runs scripts/fetch-mujoco.sh for a library missing from the default directory; stops the
/// build when it may not or when it fails.
fn fetch(manifest: &Path, lib: &Path) {
    let offline = std::env::var("CARGO_NET_OFFLINE").is_ok_and(|v| v == "true");
    let never = std::env::var("TELEASSIST_MUJOCO_FETCH").is_ok_and(|v| v == "never");
    if offline || never {
        let why = if offline {
            "CARGO_NET_OFFLINE=true"
        } else {
            "TELEASSIST_MUJOCO_FETCH=never"
        };
        fail(format!(
            "the `mujoco` feature needs MuJoCo {VERSION}, {} does not exist, and {why} keeps \
             the build from fetching it",
            lib.display()
        ));
    }
    let script = manifest.join("scripts/fetch-mujoco.sh");
    let output = std::process::Command::new("bash").arg(&script).output();
    let tail = |bytes: &[u8]| {
        let text = String::from_utf8_lossy(bytes);
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(5)..].join(" | ")
    };
    match output {
        Ok(out) if out.status.success() && lib.is_file() => {}
        Ok(out) => fail(format!(
            "{} does not exist and fetching MuJoCo {VERSION} failed (no network, or pip cannot \
             reach PyPI?): {}",
            lib.display(),
            tail(&out.stderr)
        )),
        Err(error) => fail(format!(
            "{} does not exist and {} could not be run: {error}",
            lib.display(),
            script.display()
        )),
    }
}

fn main() {
    println!("cargo::rerun-if-env-changed=TELEASSIST_MUJOCO_DIR");
    println!("cargo::rerun-if-env-changed=TELEASSIST_MUJOCO_FETCH");
    println!("cargo::rerun-if-env-changed=CARGO_NET_OFFLINE");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let named = std::env::var_os("TELEASSIST_MUJOCO_DIR").map(PathBuf::from);
    let dir = named
        .clone()
        .unwrap_or_else(|| manifest.join(format!("third_party/mujoco-{VERSION}")));
    let lib_dir = dir.join("lib");
    let lib = lib_dir.join(format!("libmujoco.so.{VERSION}"));
    if !lib.is_file() && named.is_none() {
        fetch(&manifest, &lib);
    }
    if !lib.is_file() {
        fail(format!(
            "the `mujoco` feature needs MuJoCo {VERSION}, and {} does not exist",
            lib.display()
        ));
    }
    let header = dir.join("include/mujoco/mujoco.h");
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
    println!("cargo::rustc-link-search=native={}", lib_dir.display());
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", lib_dir.display());
}
