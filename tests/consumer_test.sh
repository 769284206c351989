#!/usr/bin/env bash
# Installs this build into a temporary prefix and builds tests/consumer against it, the way an
# engine would: find_package(wavelod), wavelod::runtime, wavelod_cook() with the installed cooker.
# usage: consumer_test.sh BUILD_DIR SOURCE_DIR MESH
set -euo pipefail
build=$1 source=$2 mesh=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
test -f "$tmp/prefix/include/wavelod/wavelod.h"
test -f "$tmp/prefix/include/wavelod/format.h"
test -x "$tmp/prefix/bin/wavelod"
cmake -S "$source/tests/consumer" -B "$tmp/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$tmp/prefix" -DMESH="$mesh" > "$tmp/configure.log"
cmake --build "$tmp/consumer" > "$tmp/build.log"
"$tmp/consumer/consumer" "$tmp/consumer/mesh.wlod"
