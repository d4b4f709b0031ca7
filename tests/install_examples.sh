#!/usr/bin/env bash
# Installs ibl into a scratch prefix and builds + runs examples/ against the
# installed package (find_package(ibl CONFIG) + ibl::ibl, ibl::core).
set -euo pipefail
build=$1; src=$2; scratch=$3
rm -rf "$scratch"; mkdir -p "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" >/dev/null
cmake -S "$src/examples" -B "$scratch/ex" -DCMAKE_PREFIX_PATH="$scratch/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$scratch/ex" -j 2 >/dev/null
"$scratch/ex/sun_energy"
# ibl::core alone: none of ibl::io's libraries in the program.
if ldd "$scratch/ex/sun_energy" | grep -E "OpenEXR|OpenColorIO|OpenImageIO|Imath"; then
    echo "sun_energy (ibl::core) links an I/O library"; exit 1
fi
"$scratch/ex/probe_to_cube" /usr/share/blender/datafiles/studiolights/world/forest.exr "$scratch/forest_cube.exr" 64
test -s "$scratch/forest_cube.exr"
test -x "$scratch/prefix/bin/ibl"
# The installed ibl: EXR with no OpenImageIO; PNG through the installed plugin.
test -s "$scratch/prefix/lib/ibl/libibl_oiio.so" || test -n "$(find "$scratch/prefix" -name libibl_oiio.so)"
if ldd "$scratch/prefix/bin/ibl" | grep OpenImageIO; then echo "the installed ibl links OpenImageIO"; exit 1; fi
"$scratch/prefix/bin/ibl" convert "$scratch/forest_cube.exr" "$scratch/forest_cube.png" --to vstrip --quiet
test -s "$scratch/forest_cube.png"
echo "install + examples: ok"
