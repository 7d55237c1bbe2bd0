#!/usr/bin/env bash
# Installs every Debian 12 package vsgrasp needs, then configures and builds it.
# Non-interactive and idempotent: run it as often as you like.
#   scripts/setup.sh            install + build (Release) into ./build
#   VSGRASP_SKIP_APT=1 ...      build only
#   VSGRASP_BUILD_DIR=DIR ...   build elsewhere
#   VSGRASP_SANITIZE=ON ...     AddressSanitizer + UBSan build
#   VSGRASP_WITH_SIM=OFF ...    without the MuJoCo simulation (find_package(mujoco) disabled too)
#   VSGRASP_CCACHE=0 ...        compile without ccache (default: through ccache, cache in ./.ccache)
#   VSGRASP_UNITY_ALL=ON ...    unity builds of the libraries too (a one-off build: scripts/test.sh stage 3)
#   ROS 1 bags (VSGRASP_WITH_ROSBAG): on when librosbag-storage-dev and libsensor-msgs-dev are found
#   ROS 1 bridge (VSGRASP_WITH_ROS): on when libroscpp-dev, libtf2-ros-dev and the message packages are found
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${VSGRASP_BUILD_DIR:-$here/build}"

packages=(
  build-essential cmake pkg-config git
  ccache  # the no-simulation build (scripts/test.sh stage 2) reuses the normal build's objects
  libpcl-dev libvtk9-dev
  libopencv-dev
  libeigen3-dev libflann-dev
  libboost-dev libboost-filesystem-dev libboost-program-options-dev libboost-system-dev  # libboost-dev: Asio (drivers/dynamixel)
  libmujoco-dev libqhull-dev
  libegl-dev libegl-mesa0 libgl1-mesa-dri libgl-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev
  libopenni2-dev
  liborocos-kdl-dev liburdfdom-dev
  librosbag-storage-dev libsensor-msgs-dev
  libzstd-dev liblz4-dev libsqlite3-dev  # drivers/rosbag2: MCAP chunks, rosbag2's SQLite storage
  libroscpp-dev libtf2-ros-dev libvisualization-msgs-dev libdiagnostic-msgs-dev libactionlib-msgs-dev  # drivers/ros
  libgeometry-msgs-dev libstd-msgs-dev python3-rosmaster  # rosmaster: the bridge's tests
  xvfb xauth gnuplot-nox python3 python3-yaml  # python3-yaml: scripts/ablation.py
  clang-14 libclang-rt-14-dev  # scripts/fuzz.sh: libFuzzer, ASan and UBSan runtimes
  clang-format  # ctest style.format: the tree follows .clang-format
  slurm-wlm munge
)

if [ "${VSGRASP_SKIP_APT:-0}" != 1 ]; then
  sudo_cmd=()
  if [ "$(id -u)" != 0 ]; then sudo_cmd=(sudo); fi
  missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    "${sudo_cmd[@]}" apt-get update -q
    "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
  else
    echo "setup: all Debian packages present"
  fi
fi

with_sim="${VSGRASP_WITH_SIM:-ON}"
extra=()
# OFF: make MuJoCo unfindable as well, so that nothing can reach it by accident.
if [ "$with_sim" = OFF ]; then extra+=(-DCMAKE_DISABLE_FIND_PACKAGE_mujoco=TRUE); fi
# ccache, its cache inside the tree and paths hashed relative to it: the build
# folders of scripts/test.sh share whatever compiles the same (most of stage 2).
# Set on the launcher itself, so a later `cmake --build` finds the same cache.
if [ "${VSGRASP_CCACHE:-1}" != 0 ] && command -v ccache > /dev/null; then
  extra+=("-DCMAKE_CXX_COMPILER_LAUNCHER=env;CCACHE_DIR=$here/.ccache;CCACHE_BASEDIR=$here;CCACHE_NOHASHDIR=1;CCACHE_DEPEND=1;ccache")
else
  extra+=(-UCMAKE_CXX_COMPILER_LAUNCHER)
fi
cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE="${CMAKE_BUILD_TYPE:-Release}" \
      -DVSGRASP_SANITIZE="${VSGRASP_SANITIZE:-OFF}" -DVSGRASP_WITH_SIM="$with_sim" \
      -DVSGRASP_UNITY_ALL="${VSGRASP_UNITY_ALL:-OFF}" "${extra[@]}"
cmake --build "$build_dir" -j "$(nproc)"
echo "setup: built into $build_dir"
