#!/usr/bin/env bash
# Installs the Debian packages ibl needs, only those missing. Idempotent and
# quiet when everything is present. Run as root (or with sudo available).
# `setup.sh fuzz` adds clang (libFuzzer) for `make fuzz`; `setup.sh bench`
# adds Filament's cmgen (libfilament-tools), the baseline of `make bench`.
set -euo pipefail
pkgs=(cmake g++ make pkg-config
      libopenimageio-dev openimageio-tools libopenexr-dev openexr libimath-dev
      libopencolorio-dev libglm-dev libosmesa6-dev libgtest-dev libbenchmark-dev
      libtbb-dev libcli11-dev nlohmann-json3-dev
      libtinygltf-dev libtinyobjloader-dev libembree-dev
      blender-data gnuplot-nox fonts-dejavu-core)
[ "${1:-}" = fuzz ] && pkgs+=(clang)
[ "${1:-}" = bench ] && pkgs+=(libfilament-tools)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "setup: installing ${#missing[@]} missing Debian packages: ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/ibl-setup.log 2>&1; then
  $SUDO apt-get update -qq >>/tmp/ibl-setup.log 2>&1
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >>/tmp/ibl-setup.log 2>&1 \
    || { echo "setup: apt-get install failed; see /tmp/ibl-setup.log" >&2; tail -n 20 /tmp/ibl-setup.log >&2; exit 1; }
fi
echo "setup: done" >&2
