#!/usr/bin/env bash
# Installs every Debian 12 package pong needs (apt-get only, nothing else is downloaded), then
# configures and builds the release preset. Idempotent: packages already present are skipped and
# the build is incremental. Run as root, or as a user with sudo.
#
#   tools/setup.sh            install + build (release)
#   tools/setup.sh --no-build install only
#   PONG_PRESET=asan tools/setup.sh   build another preset (release, debug, asan)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
preset="${PONG_PRESET:-release}"
build=1
[[ "${1:-}" == "--no-build" ]] && build=0

packages=(
  # toolchain
  g++ cmake ninja-build pkg-config git
  # foundation, capture
  libeigen3-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libtbb-dev
  libopencv-dev libembree-dev libassimp-dev
  # geometry: meshing, distances, hulls, decompositions
  libcgal-dev libvtk9-dev mpi-default-dev libqhull-dev libbullet-dev libbullet-extras-dev
  # solvers: reconstruct (Ceres), synthesis (NLopt), LP reference (GLPK)
  libceres-dev libnlopt-cxx-dev libglpk-dev
  # robot model, kinematics, collisions, planning, simulation (grasp synthesis, execute)
  liburdfdom-dev liborocos-kdl-dev libkdl-parser-dev libfcl-dev libompl-dev libmujoco-dev libosmesa6-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # real meshes for the import tests (CGAL's bear, elephant, ...; assimp's test models)
  libcgal-demo assimp-testmodels
  # plots and evaluation glue (run by /usr/bin/python3); the evaluation workflow engine; a headless
  # browser for the report's screenshot test
  python3-numpy python3-matplotlib snakemake chromium
  # the evaluation's Slurm path and its test (a one-node Slurm on localhost: tools/eval/slurm/localhost.sh)
  slurm-wlm munge
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
  as_root=()
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "setup: error: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
    as_root=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${as_root[@]}" apt-get update -q
  "${as_root[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#packages[@]} Debian packages present"
fi

if ((build)); then
  cd "$here"
  echo "setup: configuring and building preset '$preset' (2 jobs)"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset"
  echo "setup: built $here/build/$preset/pong"
fi
