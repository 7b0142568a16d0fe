#!/usr/bin/env bash
# Install fgscaffold's build and test dependencies from Debian 12's archive (idempotent).
set -euo pipefail
packages=(cmake g++ make pkg-config libceres-dev libnlopt-cxx-dev libeigen3-dev libsuitesparse-dev
          libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libpng-dev libgtest-dev
          libbenchmark-dev libopenblas0-pthread libopenblas-pthread-dev time
          libcairo2-dev fonts-dejavu-core            # figures (src/plot)
          libopenmpi-dev openmpi-bin                 # MPI farm of study evaluations (optional at build time)
          clang libclang-rt-14-dev libomp-dev        # libFuzzer targets of the readers (scripts/fuzz.sh)
          chromium                                   # headless screenshots of report.html in the tests
          libpagmo-dev)                              # NSGA-II, a peer in bench/search only
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO=sudo
echo "install_deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
