#!/usr/bin/env bash
# Installs ibl into a scratch prefix and builds + runs examples/ against the
# installed package (find_package(ibl CONFIG) + ibl::ibl).
set -euo pipefail
build=$1; src=$2; scratch=$3
rm -rf "$scratch"; mkdir -p "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" >/dev/null
cmake -S "$src/examples" -B "$scratch/ex" -DCMAKE_PREFIX_PATH="$scratch/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$scratch/ex" -j 2 >/dev/null
"$scratch/ex/sun_energy"
"$scratch/ex/probe_to_cube" /usr/share/blender/datafiles/studiolights/world/forest.exr "$scratch/forest_cube.exr" 64
test -s "$scratch/forest_cube.exr"
test -x "$scratch/prefix/bin/ibl"
echo "install + examples: ok"
