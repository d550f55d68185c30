#!/usr/bin/env bash
# Installs every Debian 12 package hood_cloth needs to build, run and test.
# Idempotent: apt skips what is already there. Run as root on Debian 12 (bookworm).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive

packages=(
  # toolchain
  build-essential cmake pkgconf git clang-format
  # the libFuzzer harnesses of fuzz/ (scripts/build_fuzz.sh): clang and its libFuzzer runtime
  clang libclang-rt-dev
  # ROS 1 from Debian's own packages
  catkin ros-message-generation ros-message-runtime
  libroscpp-dev libroslib-dev rosout python3-roslaunch python3-rosmaster python3-rostopic
  rosbash rospack-tools python3-catkin-pkg
  libstd-msgs-dev libgeometry-msgs-dev libsensor-msgs-dev libvisualization-msgs-dev
  ros-std-msgs ros-geometry-msgs
  python3-std-msgs python3-geometry-msgs python3-sensor-msgs
  libtf2-dev libtf2-ros-dev libtf2-eigen-dev libtf2-msgs-dev
  librosbag-dev librosbag-storage-dev python3-rosbag
  liburdfdom-dev ros-robot-state-publisher
  python3-rostest librostest-dev libgtest-dev
  # cloth_node: nodelet, diagnostics, dynamic_reconfigure; rviz for the demo, xvfb for screenshots
  libnodeletlib-dev libnodeletlib-tools pluginlib-dev
  libdiagnostic-updater-dev libdiagnostic-msgs-dev
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  rviz xvfb x11-apps netpbm
  # geometry, config, command line
  libassimp-dev libeigen3-dev libpng-dev libyaml-cpp-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  # learning: libtorch (CPU) with a fast BLAS; gloo's headers for c10d's ProcessGroupGloo
  libtorch-dev libopenblas0-pthread libgloo-dev
  # the Newton reference's sparse Cholesky (CHOLMOD), benchmarks
  libsuitesparse-dev libbenchmark-dev
  # the peers of issue 7 (hood_peers): Bullet's soft bodies and MuJoCo (its CMake config needs
  # qhull and the GL headers)
  libbullet-dev libmujoco-dev libqhull-dev libgl-dev
)

# HOOD_LIST_PACKAGES=1 prints the list and installs nothing (scripts/audit_deps.py reads it).
if [ "${HOOD_LIST_PACKAGES:-0}" = 1 ]; then
  printf '%s\n' "${packages[@]}"
  exit 0
fi
if [ "${HOOD_SKIP_APT:-0}" = 1 ]; then exit 0; fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install_deps: all ${#packages[@]} packages present"
else
  echo "install_deps: installing ${#missing[@]} packages: ${missing[*]}"
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Select OpenBLAS for libblas/liblapack: libtorch's default reference BLAS is ~28x slower.
arch=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)
for lib in libblas.so.3 liblapack.so.3; do
  alt="/usr/lib/${arch}/openblas-pthread/${lib}"
  if [ -e "$alt" ]; then update-alternatives --set "${lib}-${arch}" "$alt" >/dev/null; fi
done
