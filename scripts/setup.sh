#!/usr/bin/env bash
# Bootstraps everything tactex needs on a fresh Debian machine, idempotently:
# Debian libraries (as root), the Python 3.11 venv with pinned wheels, the CMake path fix for the ROS wheels,
# the rosidl interface build (plain CMake installed into the venv prefix) and editable installs of the
# ament_python packages. Each stage is skipped when a stamp of its inputs is unchanged.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
venv="$root/.venv"
python_bin="${PYTHON:-python3.11}"
command -v "$python_bin" >/dev/null || python_bin=python3
stamps="$venv/.tactex-stamps"

# One bootstrap at a time per checkout (parallel `make` invocations share the venv).
mkdir -p build
exec 9>build/.setup.lock
flock 9

stamp_ok() {  # stamp_ok NAME HASH: true when stage NAME last ran with inputs hashing to HASH
  [ -f "$stamps/$1" ] && [ "$(cat "$stamps/$1")" = "$2" ]
}
stamp_set() { mkdir -p "$stamps"; echo "$2" > "$stamps/$1"; }
hash_of() { cat "$@" | sha256sum | cut -d' ' -f1; }

# 1. Debian libraries open3d needs (libOpen3D links libEGL, libGL, libgomp and libusb), as root or by sudo
# without a password; else stop, naming them: nothing works without them.
missing=()
for lib in libusb-1.0-0 libgl1 libegl1 libgomp1; do
  dpkg-query -W -f='${Status}' "$lib" 2>/dev/null | grep -q "install ok installed" || missing+=("$lib")
done
if [ ${#missing[@]} -gt 0 ]; then
  apt=(apt-get)
  [ "$(id -u)" = 0 ] || { sudo -n true 2>/dev/null && apt=(sudo -n apt-get); } || {
    echo "setup: missing Debian packages ${missing[*]}: run 'sudo apt-get install ${missing[*]}'" >&2; exit 1; }
  echo "setup: installing Debian packages ${missing[*]}"
  "${apt[@]}" install -y -q "${missing[@]}" >/dev/null 2>&1 \
    || { "${apt[@]}" update -q >/dev/null && "${apt[@]}" install -y -q "${missing[@]}" >/dev/null; }
fi

# 2. venv with the pinned wheels, on Python 3.11 (the ROS wheels are cp311 only); constraints.txt pins their
# dependencies too (scripts/freeze_constraints.py).
is_python311() { "$1" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; }
if [ -x "$venv/bin/python" ] && ! is_python311 "$venv/bin/python"; then
  echo "setup: $venv is not Python 3.11; recreating it"
  rm -rf "$venv"
fi
if [ ! -x "$venv/bin/python" ]; then
  is_python311 "$python_bin" || { echo "setup: Python 3.11 is needed ('$python_bin' is another; set PYTHON)" >&2; exit 1; }
  echo "setup: creating $venv"
  "$python_bin" -m venv "$venv"
fi
req_hash=$(hash_of requirements.txt constraints.txt)
if ! stamp_ok requirements "$req_hash"; then
  echo "setup: installing pinned requirements"
  "$venv/bin/python" -m pip install -q --upgrade pip -c constraints.txt
  "$venv/bin/python" -m pip install -q -r requirements.txt -c constraints.txt
  stamp_set requirements "$req_hash"
  rm -f "$stamps/cmake-fix"
fi

# 3. The ROS wheels' CMake exports name the wheel builder's Python paths; point them at this interpreter.
if ! stamp_ok cmake-fix "$req_hash"; then
  py_include=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
  np_include=$("$venv/bin/python" -c 'import numpy; print(numpy.get_include())')
  { grep -rl --include='*.cmake' -e /opt/python/cp311-cp311 "$venv/share" 2>/dev/null || true; } | while read -r f; do
    sed -i -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$np_include#g" \
           -e "s#/opt/python/cp311-cp311/include/python3.11#$py_include#g" "$f"
  done
  stamp_set cmake-fix "$req_hash"
fi

# 4. Interfaces: plain CMake build installed into the venv prefix (colcon works too, see README).
# The stamp covers the files' names too: a renamed message must be built (and its old name's files removed).
iface_files=$(find src/tactex_interfaces -type f | sort)
iface_hash=$(hash_of $iface_files <(echo "$iface_files" "$req_hash"))
if ! stamp_ok interfaces "$iface_hash"; then
  echo "setup: building tactex_interfaces"
  export CMAKE_PREFIX_PATH="$venv" AMENT_PREFIX_PATH="$venv"
  # What the last build installed goes first: cmake --install adds files, it never removes any.
  if [ -f build/tactex_interfaces/install_manifest.txt ]; then
    tr '\n' '\0' < build/tactex_interfaces/install_manifest.txt | xargs -0 rm -f
  fi
  rm -rf build/tactex_interfaces; mkdir -p build
  cmake -S src/tactex_interfaces -B build/tactex_interfaces -DCMAKE_INSTALL_PREFIX="$venv" \
    -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release >build/cmake.log 2>&1 \
    || { cat build/cmake.log; exit 1; }
  cmake --build build/tactex_interfaces -j 2 >>build/cmake.log 2>&1 || { tail -50 build/cmake.log; exit 1; }
  cmake --install build/tactex_interfaces >>build/cmake.log 2>&1 || { tail -50 build/cmake.log; exit 1; }
  stamp_set interfaces "$iface_hash"
fi

# 5. ament_python packages as editable installs (entry points such as .venv/bin/tactex).
py_pkgs=(tactex_common tactex_sim tactex_field tactex_vmc tactex_grasp tactex_recog tactex_bringup)
py_hash=$(hash_of $(for p in "${py_pkgs[@]}"; do echo "src/$p/setup.py" "src/$p/setup.cfg" "src/$p/package.xml"; done) <(echo "$req_hash"))
if ! stamp_ok python-packages "$py_hash"; then
  echo "setup: installing the tactex Python packages (editable)"
  args=()
  for p in "${py_pkgs[@]}"; do args+=(-e "src/$p"); done
  "$venv/bin/python" -m pip install -q --no-deps --no-build-isolation "${args[@]}" >build/pip-editable.log 2>&1 \
    || { cat build/pip-editable.log; exit 1; }
  stamp_set python-packages "$py_hash"
fi
