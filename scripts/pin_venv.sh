# Sourced by the Pinocchio scripts: makes a virtualenv with the pinned Pinocchio and
# example-robot-data wheels (so the system Python's packages are left alone) and sets $PIN_PY.
# The venv lives in ${TELEASSIST_PIN_VENV:-target/pin-venv}; re-running is a quick no-op.
#
# Pins: pin 3.9.0's wheel links urdfdom 4 and tinyxml2 10, but its metadata allows newer
# cmeel-urdfdom/cmeel-tinyxml2 wheels that pip would pick and that fail at import
# (liburdfdom_sensor.so.4.0 / libtinyxml2.so.10 not found), hence the explicit pins.
PIN_REQUIREMENTS=(
  "pin==3.9.0"
  "cmeel-urdfdom==4.0.1"
  "cmeel-tinyxml2==10.0.0"
  "example-robot-data==6.0.0"
)
pin_venv_setup() {
  local repo venv
  repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  venv="${TELEASSIST_PIN_VENV:-$repo/target/pin-venv}"
  if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
  fi
  if ! "$venv/bin/python" - "${PIN_REQUIREMENTS[@]}" <<'PY' >/dev/null 2>&1
import sys
from importlib.metadata import version
for req in sys.argv[1:]:
    name, want = req.split("==")
    assert version(name) == want, req
import pinocchio  # noqa: F401  (import fails if a shared library is missing)
PY
  then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "${PIN_REQUIREMENTS[@]}"
  fi
  PIN_PY="$venv/bin/python"
  export PIN_PY
}
