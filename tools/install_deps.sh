#!/usr/bin/env bash
# Installs preflight's build and test dependencies on Debian 12 (bookworm), as root.
# Idempotent: packages already present are skipped, and apt is not touched when all are there.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git
  libeigen3-dev
  libopencv-dev libopencv-contrib-dev
  libpcl-dev
  libassimp-dev
  libembree-dev
  libosmesa6-dev libmeshoptimizer-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev
  libpng-dev libtiff-dev libjpeg62-turbo-dev
  slurm-wlm munge  # tests/slurm/: a single-node Slurm the test starts (issue 20)
  libssl-dev python3-numpy python3-opencv python3-open3d
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install_deps: missing packages (${missing[*]}); run as root or install them with apt-get" >&2
  exit 1
fi

echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done"
