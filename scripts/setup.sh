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
      blender-data gnuplot-nox fonts-dejavu-core nodejs)
[ "${1:-}" = fuzz ] && pkgs+=(clang)
[ "${1:-}" = bench ] && pkgs+=(libfilament-tools)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# ktx-parse (npm), the tests' independent KTX 2 reader (tests/ktx2_dump.mjs),
# in its own prefix; installed once, after the Debian packages (npm).
ktx_parse() {
  local dir=/usr/local/lib/ibl-node
  [ -f "$dir/node_modules/ktx-parse/package.json" ] && return 0
  echo "setup: installing the npm package ktx-parse in $dir" >&2
  # Debian's nodejs has npm as a package of its own; NodeSource's bundles it
  command -v npm >/dev/null || $SUDO apt-get install -y -qq --no-install-recommends npm >>/tmp/ibl-setup.log 2>&1
  $SUDO mkdir -p "$dir"
  $SUDO npm install --prefix "$dir" --no-audit --no-fund --silent ktx-parse@2 >>/tmp/ibl-setup.log 2>&1 \
    || { echo "setup: npm install ktx-parse failed; see /tmp/ibl-setup.log" >&2; exit 1; }
}
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
if [ ${#missing[@]} -eq 0 ]; then ktx_parse; exit 0; fi
echo "setup: installing ${#missing[@]} missing Debian packages: ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/ibl-setup.log 2>&1; then
  $SUDO apt-get update -qq >>/tmp/ibl-setup.log 2>&1
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >>/tmp/ibl-setup.log 2>&1 \
    || { echo "setup: apt-get install failed; see /tmp/ibl-setup.log" >&2; tail -n 20 /tmp/ibl-setup.log >&2; exit 1; }
fi
ktx_parse
echo "setup: done" >&2
