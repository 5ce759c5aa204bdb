#!/usr/bin/env bash
# Fetches the MuJoCo 3.17.0 shared library and C headers for the `mujoco` cargo feature (on by
# default: MuJoCo is the default plant).
#
# MuJoCo's PyPI wheel carries the same `libmujoco.so.3.17.0` and headers as the release
# archive; pip is on every machine this project runs on, so the wheel is the one download.
# The library and headers go to third_party/mujoco-3.17.0/{lib,include} (ignored by git);
# build.rs checks them, adds them to the link path and an rpath (mujoco-rs is pointed at a
# linker script in .cargo/mujoco-link that names the library), so after this script
#   cargo test
# builds and runs with nothing else set. build.rs also runs this script itself when the
# library is missing, so a build needs no set-up step at all.
set -euo pipefail

version=3.17.0
root=$(cd "$(dirname "$0")/.." && pwd)
dest="$root/third_party/mujoco-$version"
lib="$dest/lib/libmujoco.so.$version"

# One fetch at a time: two builds may run this at once through build.rs.
mkdir -p "$root/third_party"
if command -v flock > /dev/null; then
    exec 9> "$root/third_party/.fetch-mujoco.lock"
    flock 9
fi

if [ ! -f "$lib" ] || [ ! -f "$dest/include/mujoco/mujoco.h" ]; then
    tmp=$(mktemp -d)
    trap 'rm -rf "$tmp"' EXIT
    echo "fetching the PyPI wheel mujoco==$version"
    python3 -m pip download --quiet --no-deps --only-binary=:all: \
        --platform manylinux_2_28_x86_64 --python-version 3.11 \
        "mujoco==$version" -d "$tmp"
    wheel=$(ls "$tmp"/mujoco-"$version"-*.whl)
    rm -rf "$dest.partial"
    python3 - "$wheel" "$dest.partial" "$version" <<'PY'
import pathlib, sys, zipfile
wheel, dest, version = sys.argv[1], pathlib.Path(sys.argv[2]), sys.argv[3]
with zipfile.ZipFile(wheel) as z:
    names = z.namelist()
    so = f"mujoco/libmujoco.so.{version}"
    if so not in names:
        sys.exit(f"{wheel} has no {so}")
    (dest / "lib").mkdir(parents=True)
    (dest / "lib" / f"libmujoco.so.{version}").write_bytes(z.read(so))
    headers = [n for n in names if n.startswith("mujoco/include/mujoco/") and n.endswith(".h")]
    for name in headers:
        out = dest / "include" / name[len("mujoco/include/"):]
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(z.read(name))
print(f"extracted {so} and {len(headers)} headers")
PY
    ln -s "libmujoco.so.$version" "$dest.partial/lib/libmujoco.so"
    echo "$version" > "$dest.partial/VERSION"
    rm -rf "$dest"
    mv "$dest.partial" "$dest"
fi

header_version=$(sed -n 's/^#define mjVERSION_HEADER \([0-9]*\).*/\1/p' "$dest/include/mujoco/mujoco.h")
if [ "$header_version" != "3017000" ]; then
    echo "error: $dest/include/mujoco/mujoco.h is version $header_version, expected 3017000" >&2
    exit 1
fi

echo "MuJoCo $version is in $dest"
echo "cargo finds it there (.cargo/config.toml, build.rs); another location can be named with"
echo "  export TELEASSIST_MUJOCO_DIR=/path/with/lib/and/include"
echo "next: cargo test"
