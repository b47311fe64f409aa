#!/usr/bin/env bash
# Installs, with apt-get and only when missing, every Debian 12 package that loopbench's build, tests,
# experiments and figures need. Idempotent: prints nothing when everything is already there.
# Usage: scripts/setup.sh            (as root, or with sudo available)
set -euo pipefail

packages=(
  cmake g++ make pkg-config git
  libeigen3-dev libceres-dev libsuitesparse-dev
  libbenchmark-dev libbenchmark-tools python3-scipy
  libgtest-dev libgmock-dev
  nlohmann-json3-dev libcli11-dev
  libosmesa6-dev libpng-dev libssl-dev libfreetype-dev fonts-dejavu-core
  python3-matplotlib
  ffmpeg ccache
  clang-14 libclang-rt-14-dev hyperfine  # scripts/fuzz.sh (-DLOOPBENCH_FUZZ=ON); start-up timing
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "setup: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq >&2
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
