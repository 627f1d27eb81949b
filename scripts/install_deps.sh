#!/usr/bin/env bash
# Installs every build, test and benchmark dependency of pathfollow from
# Debian packages. Safe to run repeatedly; skips apt entirely when all
# packages are already present.
#
#   libeigen3-dev          neural networks and MPC linear algebra
#   libtomlplusplus-dev    config files (TOML)
#   nlohmann-json3-dev     results.json, policy-file headers
#   zlib1g-dev             CRC-32 checksums of the training checkpoints
#   libcli11-dev           command-line parsing of the pathfollow binary (subcommands, checked options)
#   libnlopt-dev           derivative-free optimisers of `pathfollow falsify` (study/falsify.h)
#   libtinyxml2-dev        XML parsing of OpenDRIVE maps (`pathfollow path import`, track/opendrive.h)
#   googletest libgtest-dev libbenchmark-dev   tests and benchmarks
#   pybind11-dev python3-dev                   Python bindings
#   python3-pytest                             the Python package's tests (run by ctest)
#   python3-pandas python3-matplotlib          the Python examples (examples/) and their tests
#   python3-venv python3-setuptools python3-pip  offline `pip install` of the package into a venv (docs/python.md)
#   python3-torch python3-numpy                PyTorch reference test and peer benchmark
#   libopenblas0-pthread   fast BLAS for the PyTorch peer (Debian's default
#                          reference BLAS is ~5x slower and would make the
#                          comparison unfair); pathfollow itself does not link BLAS
#   chromium               headless rendering test of report.html
#   slurm-wlm munge        the sweep test's one-node Slurm cluster (scripts/local_slurm.sh,
#                          docs/sweeps.md); `pathfollow sweep --launcher slurm` on a real
#                          cluster needs only the cluster's own sbatch/squeue
#   librsvg2-bin           rsvg-convert: PNG copies of the report's SVG figures (scripts/figures_png.sh)
#                          and the frames of `pathfollow render` to .gif/.mp4
#   ffmpeg                 encodes `pathfollow render`'s frames as .gif/.mp4 (.svg needs nothing)
#   clang libclang-rt-14-dev   libFuzzer sessions of the loaders' fuzz harnesses in ctest
#                          (tests/fuzz; without them ctest only replays the corpora)
set -euo pipefail
PKGS=(build-essential cmake pkg-config libeigen3-dev libtomlplusplus-dev nlohmann-json3-dev zlib1g-dev libcli11-dev libnlopt-dev libtinyxml2-dev
      googletest libgtest-dev libbenchmark-dev pybind11-dev python3-dev
      python3-pytest python3-pandas python3-matplotlib python3-venv python3-setuptools python3-pip
      python3-torch python3-numpy libopenblas0-pthread chromium slurm-wlm munge librsvg2-bin ffmpeg
      clang libclang-rt-14-dev)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "install_deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
