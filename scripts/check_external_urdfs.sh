#!/usr/bin/env bash
# The loader is not tuned to our own file: two public humanoid URDFs shipped in the PyPI package
# example-robot-data 6.0.0 (romeo.urdf, g1_29dof_rev_1_0.urdf) must load through our loader and
# agree with Pinocchio like nadia.urdf does. Installs the wheels (scripts/pin_venv.sh), writes
# Pinocchio fixtures into a temporary directory (nothing of these robots is committed) and runs
# tests/models/robot_pinocchio.rs on them through TELEASSIST_PIN_PAIRS.
#
# Usage: bash scripts/check_external_urdfs.sh   (from anywhere; exit status = the test's)
set -euo pipefail
start=$(date +%s)
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
# shellcheck source=scripts/pin_venv.sh
source scripts/pin_venv.sh
pin_venv_setup

robots="$("$PIN_PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix/share/example-robot-data/robots"
romeo="$robots/romeo_description/urdf/romeo.urdf"
g1="$robots/g1_description/urdf/g1_29dof_rev_1_0.urdf"
for f in "$romeo" "$g1"; do
  [ -f "$f" ] || { echo "check_external_urdfs: $f not found in example-robot-data" >&2; exit 1; }
done

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# Frames: grippers/hands (end links), soles/ankles, a head or torso frame, and one frame on a
# deep moving link, so both fixed-joint frames and moving bodies are compared.
"$PIN_PY" scripts/pin_fixture.py --urdf "$romeo" --out "$tmp/romeo.json" --configs 20 --seed 11 \
  --frames l_gripper,r_gripper,l_sole,r_sole,gaze,LWristYawLink,RThumb3Link
"$PIN_PY" scripts/pin_fixture.py --urdf "$g1" --out "$tmp/g1.json" --configs 20 --seed 13 \
  --frames left_rubber_hand,right_rubber_hand,left_ankle_roll_link,right_ankle_roll_link,torso_link,d435_link,imu_in_pelvis

status=0
TELEASSIST_PIN_PAIRS="$romeo=$tmp/romeo.json;$g1=$tmp/g1.json" \
  cargo test --test models robot_pinocchio::env_selected_urdfs_agree_with_pinocchio -- --nocapture || status=$?
echo "check_external_urdfs: $(( $(date +%s) - start )) s, exit $status"
exit $status
