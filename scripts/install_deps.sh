#!/usr/bin/env bash
# Installs pathfollow's dependencies from Debian packages, by group. Safe to
# run repeatedly; skips apt entirely when every package is already present.
#
#   scripts/install_deps.sh [GROUP...]     install the groups (default: all)
#   scripts/install_deps.sh --list GROUP   print a group's packages, one per line
#
# Groups:
#   main    the `pathfollow` command: what scripts/run_main.sh needs to build,
#           train, evaluate, compare and write the report
#   python  the Python module and its examples
#   render  `pathfollow render` to .gif/.mp4 and PNG copies of the figures
#   test    the test suite and the benchmarks (everything `scripts/test.sh` runs)
#   all     every group (what scripts/test.sh and CI install)
#
# main:
#   build-essential cmake pkg-config   the compiler and the build
#   libeigen3-dev          neural networks and MPC linear algebra
#   libtomlplusplus-dev    config files (TOML)
#   nlohmann-json3-dev     results.json, policy-file headers
#   zlib1g-dev             CRC-32 checksums of the training checkpoints
#   libcli11-dev           command-line parsing of the pathfollow binary (subcommands, checked options)
#   libnlopt-dev           derivative-free optimisers of `pathfollow falsify` (study/falsify.h)
#   libtinyxml2-dev        XML parsing of OpenDRIVE maps (`pathfollow path import`, track/opendrive.h)
# python:
#   pybind11-dev python3-dev python3-numpy     the Python bindings
#   python3-pandas python3-matplotlib          the Python examples (examples/)
#   python3-venv python3-setuptools python3-pip  offline `pip install` of the package into a venv (docs/python.md)
# render:
#   librsvg2-bin           rsvg-convert: PNG copies of the report's SVG figures (scripts/figures_png.sh)
#                          and the frames of `pathfollow render` to .gif/.mp4
#   ffmpeg                 encodes `pathfollow render`'s frames as .gif/.mp4 (.svg needs nothing)
# test (and every package of python and render, whose features the suite tests):
#   googletest libgtest-dev libbenchmark-dev   tests and benchmarks
#   python3-pytest                             the Python package's tests (run by ctest)
#   python3-torch          PyTorch reference test and peer benchmark
#   libopenblas0-pthread   fast BLAS for the PyTorch peer (Debian's default
#                          reference BLAS is ~5x slower and would make the
#                          comparison unfair); pathfollow itself does not link BLAS
#   python3-protobuf       reads TensorBoard event files back in their test
#   chromium               headless rendering test of report.html
#   slurm-wlm munge        the sweep test's one-node Slurm cluster (scripts/local_slurm.sh,
#                          docs/sweeps.md); `pathfollow sweep --launcher slurm` on a real
#                          cluster needs only the cluster's own sbatch/squeue
#   clang libclang-rt-14-dev   libFuzzer sessions of the loaders' fuzz harnesses in ctest
#                          (tests/fuzz; without them ctest only replays the corpora)
set -euo pipefail

MAIN=(build-essential cmake pkg-config libeigen3-dev libtomlplusplus-dev nlohmann-json3-dev zlib1g-dev
      libcli11-dev libnlopt-dev libtinyxml2-dev)
PYTHON=(pybind11-dev python3-dev python3-numpy python3-pandas python3-matplotlib
        python3-venv python3-setuptools python3-pip)
RENDER=(librsvg2-bin ffmpeg)
TEST=(googletest libgtest-dev libbenchmark-dev python3-pytest python3-torch libopenblas0-pthread
      python3-protobuf chromium slurm-wlm munge clang libclang-rt-14-dev)

usage() { echo "usage: install_deps.sh [main|python|render|test|all]... | --list GROUP" >&2; exit 2; }

# The packages of one group, appended to PKGS.
add_group() {
  case "$1" in
    main)   PKGS+=("${MAIN[@]}") ;;
    python) PKGS+=("${PYTHON[@]}") ;;
    render) PKGS+=("${RENDER[@]}") ;;
    test)   PKGS+=("${MAIN[@]}" "${PYTHON[@]}" "${RENDER[@]}" "${TEST[@]}") ;;
    all)    PKGS+=("${MAIN[@]}" "${PYTHON[@]}" "${RENDER[@]}" "${TEST[@]}") ;;
    *) echo "install_deps.sh: unknown group \"$1\" (main, python, render, test, all)" >&2; exit 2 ;;
  esac
}

PKGS=()
if [ "${1:-}" = "--list" ]; then
  [ $# -eq 2 ] || usage
  add_group "$2"
  printf '%s\n' "${PKGS[@]}" | awk '!seen[$0]++'
  exit 0
fi
groups=("$@")
[ ${#groups[@]} -gt 0 ] || groups=(all)
for g in "${groups[@]}"; do add_group "$g"; done
mapfile -t PKGS < <(printf '%s\n' "${PKGS[@]}" | awk '!seen[$0]++')

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PKGS[@]} packages of ${groups[*]} present"
  exit 0
fi
echo "install_deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
