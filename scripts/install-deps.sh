#!/usr/bin/env bash
# Installs the Debian 12 packages smactl builds and tests with; a no-op when all are present.
# Run as root (or with sudo available). Prints what it installs.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libceres-dev coinor-libipopt-dev libnlopt-cxx-dev libsuitesparse-dev
  libcomedi-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox clang-format
  libpng-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
# The downloaded .deb files (1.4 GB for a fresh machine) are not needed once installed; the
# builds that follow want the disk.
"${sudo_cmd[@]}" apt-get clean
echo "install-deps: done"
