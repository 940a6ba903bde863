#!/usr/bin/env bash
# Installs the Debian bookworm packages this project builds and runs with.
# Idempotent: when everything is present it only checks and exits. Works as root or via sudo.
set -euo pipefail

# One line per package, grouped by what needs it (README "Dependencies" says why each is here).
packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # DDS: Fast DDS 2.9 runtime + headers, the IDL code generator (Java) and the CLI tools
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  # optimization core: Ipopt, Eigen, SuiteSparse's AMD order for the KKT solver
  coinor-libipopt-dev libeigen3-dev libsuitesparse-dev
  # trajectory tracker: URDF parsing, rigid-body dynamics
  liburdfdom-dev liborocos-kdl-dev
  # language module: HTTPS client (libcurl); the fake LLM server of the tests (cpp-httplib)
  libcurl4-openssl-dev libcpp-httplib-dev
  # infrastructure: logging, JSON
  libspdlog-dev nlohmann-json3-dev
  # launcher: launch files and docker/compose.yaml are YAML (yaml-cpp keeps line numbers)
  libyaml-cpp-dev
  # recorder: MCAP bags compressed with zstd, rosbag2 and older bags in SQLite
  libzstd-dev libsqlite3-dev
  # live view: the Foxglove WebSocket server (websocketpp over standalone asio)
  libwebsocketpp-dev libasio-dev
  # tests and benchmarks; ip (iproute2) brings up the loopback of a test's own network
  # namespace, a host without multicast
  libgtest-dev libgmock-dev libbenchmark-dev iproute2
  # simulator: Bullet (double precision), tinyxml2 (URDF line numbers), OpenCV + contrib aruco
  # (markers, PNG), ffmpeg (mp4)
  libbullet-dev libbullet-extras-dev libtinyxml2-dev libopencv-dev libopencv-contrib-dev ffmpeg
  # perception: PCL (voxel grid, RANSAC plane, Euclidean clusters). Debian ships PCL's headers
  # only in libpcl-dev, which pulls every PCL module, VTK and Boost (~0.85 GB installed)
  libpcl-dev
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [ "$status" = "installed" ] || missing+=("$p")
done

# tests: the independent readers of bags and of the live view are npm packages. A machine that
# has Node.js and npm already (NodeSource's nodejs bundles npm, and conflicts with Debian's npm)
# keeps them; otherwise Debian's.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  missing+=(nodejs npm)
fi

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "bootstrap: installing ${#missing[@]} Debian package(s): ${missing[*]}"
if [ "$(id -u)" -eq 0 ]; then
  sudo_cmd=()
elif command -v sudo >/dev/null 2>&1; then
  sudo_cmd=(sudo)
else
  echo "bootstrap: need root or sudo to install: ${missing[*]}" >&2
  exit 1
fi

export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
