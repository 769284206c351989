#!/usr/bin/env bash
# End-to-end checks of the wavelod command line: exit codes, --json output, round trips through
# every format on real meshes, and bad input refused without partial output.
# usage: cli_test.sh WAVELOD BUNNY FANDISK ASSIMP_MODELS_DIR
set -u
wavelod=$1 bunny=$2 fandisk=$3 assimp=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0 checks=0

check() { # check DESCRIPTION EXPECTED_RC COMMAND...
  local what=$1 want=$2; shift 2
  checks=$((checks + 1))
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL: $what: exit $rc, expected $want"; sed 's/^/  | /' "$tmp/err" | head -5
    failures=$((failures + 1))
    return 1
  fi
}
contains() { # contains DESCRIPTION FILE TEXT
  checks=$((checks + 1))
  if ! grep -qF -- "$3" "$2"; then
    echo "FAIL: $1: '$3' not in output"; head -c 600 "$2" | sed 's/^/  | /'
    failures=$((failures + 1))
  fi
}
json_number() { grep -o "\"$1\":[-0-9.e+]*" "$tmp/out" | head -1 | cut -d: -f2; }
below() { # below DESCRIPTION VALUE LIMIT
  checks=$((checks + 1))
  if ! awk -v v="$2" -v l="$3" 'BEGIN { exit !(v != "" && v + 0 < l + 0) }'; then
    echo "FAIL: $1: $2 is not below $3"; failures=$((failures + 1))
  fi
}

# Command line handling
check "--help" 0 "$wavelod" --help && contains "--help lists commands" "$tmp/out" "compare"
check "no arguments" 2 "$wavelod"
check "unknown command" 2 "$wavelod" frobnicate
check "info --help" 0 "$wavelod" info --help && contains "info usage" "$tmp/out" "usage: wavelod info"
check "info without a file" 2 "$wavelod" info
check "unknown option" 2 "$wavelod" info "$bunny" --jsn
check "bad --samples" 2 "$wavelod" compare "$bunny" "$bunny" --samples many
check "--version" 0 "$wavelod" --version

# The bunny: info, convert to each format, compare back
check "info bunny" 0 "$wavelod" info "$bunny" --json
contains "bunny triangles" "$tmp/out" '"triangles":69666'
contains "bunny genus" "$tmp/out" '"genus":0'
contains "bunny closed" "$tmp/out" '"closed":true'
for ext in gltf glb obj ply off; do
  check "convert bunny to $ext" 0 "$wavelod" convert "$bunny" "$tmp/bunny.$ext"
  check "compare bunny with its $ext copy" 0 "$wavelod" compare "$bunny" "$tmp/bunny.$ext" --samples 20000 --json
  below "bunny $ext round trip distance" "$(json_number hausdorff_relative)" 1e-6
done
check "text compare" 0 "$wavelod" compare "$bunny" "$tmp/bunny.ply" --samples 1000
contains "compare prints psnr" "$tmp/out" "psnr"

# fandisk (CGAL's OFF) through glTF and back
check "info fandisk" 0 "$wavelod" info "$fandisk"
contains "fandisk genus" "$tmp/out" "euler / genus   2 / 0"
check "convert fandisk" 0 "$wavelod" convert "$fandisk" "$tmp/fandisk.glb" --json
contains "fandisk convert json" "$tmp/out" '"triangles":12946'
check "compare fandisk" 0 "$wavelod" compare "$fandisk" "$tmp/fandisk.glb" --samples 20000 --json
below "fandisk round trip distance" "$(json_number hausdorff_relative)" 1e-6

# glTF 2.0 sample models from assimp-testmodels
for model in glTF2/BoxTextured-glTF/BoxTextured.gltf glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf \
             glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb glTF2/simple_skin/simple_skin.gltf \
             glTF2/cameras/Cameras.gltf; do
  check "info $model" 0 "$wavelod" info "$assimp/$model" --json
  check "convert $model" 0 "$wavelod" convert "$assimp/$model" "$tmp/model.obj"
done

# A simplified bunny is measurably different; the figures are deterministic for a seed
check "compare bunny with a cube" 0 "$wavelod" compare "$bunny" "$tmp/fandisk.glb" --samples 5000 --json --threads 4
cp "$tmp/out" "$tmp/first.json"
check "repeat compare" 0 "$wavelod" compare "$bunny" "$tmp/fandisk.glb" --samples 5000 --json --threads 1
checks=$((checks + 1))
first_rms=$(grep -o '"rms":[^,]*' "$tmp/first.json")
if [ -z "$first_rms" ] || [ "$first_rms" != "$(grep -o '"rms":[^,]*' "$tmp/out")" ]; then
  echo "FAIL: compare is not deterministic across thread counts ('$first_rms')"; failures=$((failures + 1))
fi

# Base mesh: 1% by default, the topology kept, a JSON report, bad stop criteria refused
check "base fandisk" 0 "$wavelod" base "$fandisk" -o "$tmp/fandisk-base.ply" --json
contains "base json stop" "$tmp/out" '"stop":"target_triangles"'
contains "base json triangles" "$tmp/out" '"base_triangles":130'
check "info base" 0 "$wavelod" info "$tmp/fandisk-base.ply"
contains "base keeps genus" "$tmp/out" "euler / genus   2 / 0"
check "base compare" 0 "$wavelod" compare "$fandisk" "$tmp/fandisk-base.ply" --samples 50000 --json
below "base within 2% of the diagonal" "$(json_number hausdorff_relative)" 0.02
check "base text" 0 "$wavelod" base "$bunny" -o "$tmp/bunny-base.glb" --triangles 2000
contains "base text report" "$tmp/out" "69666 -> 2000 triangles"
check "base max error" 0 "$wavelod" base "$bunny" --output "$tmp/bunny-err.obj" --max-error 0.005 --json
contains "base max error stop" "$tmp/out" '"stop":"max_error"'
check "base without output" 2 "$wavelod" base "$bunny"
check "base bad ratio" 2 "$wavelod" base "$bunny" -o "$tmp/x.obj" --ratio 2
check "base of a broken file" 1 "$wavelod" base "$assimp/invalid/empty.ply" -o "$tmp/broken.obj"
checks=$((checks + 1))
if [ -e "$tmp/broken.obj" ]; then echo "FAIL: base left an output for a broken input"; failures=$((failures + 1)); fi

# Regular mesh
check "remesh fandisk" 0 "$wavelod" remesh "$fandisk" -o "$tmp/fandisk-regular.ply" --measure --json
contains "remesh json levels" "$tmp/out" '"levels":4'
contains "remesh json per level" "$tmp/out" '"per_level":[{"level":0'
check "remesh text" 0 "$wavelod" remesh "$bunny" -o "$tmp/bunny-regular.obj" --levels 2
contains "remesh text table" "$tmp/out" "2 levels"
check "remesh without output" 2 "$wavelod" remesh "$bunny"

# Virtual scanner: the paper's three views by default, a ring, refusals
check "scan bunny" 0 "$wavelod" scan "$bunny" -o "$tmp/scans" --resolution 64x48 --json
contains "scan json" "$tmp/out" '"file":"bunny_left90.ply"'
checks=$((checks + 1))
if [ "$(grep -c '^bmesh' "$tmp/scans/bunny.conf")" -ne 3 ]; then echo "FAIL: scan .conf does not list 3 scans"; failures=$((failures + 1)); fi
check "scan ring" 0 "$wavelod" scan "$fandisk" -o "$tmp/ring" --ring 8 --resolution 32x32 --noise 0.001 --dropout 0.1
contains "scan ring text" "$tmp/out" "8 range images"
check "info scans" 0 "$wavelod" info "$tmp/ring/fandisk.conf" --json
contains "info scans json" "$tmp/out" '"file":"fandisk_ring7.ply","cols":32,"rows":32'
check "mesh-from-scans" 0 "$wavelod" mesh-from-scans "$tmp/ring/fandisk.conf" -o "$tmp/fandisk-scan.ply" --json
contains "mesh-from-scans json" "$tmp/out" '"scans":8'
check "mesh-from-scans compare" 0 "$wavelod" compare "$fandisk" "$tmp/fandisk-scan.ply" --samples 20000 --json
check "cook scans" 0 "$wavelod" cook "$tmp/ring/fandisk.conf" -o "$tmp/fandisk-scans.wlod" --json
contains "cook scans json" "$tmp/out" '"per_level":[{"level":0'
check "mesh-from-scans missing conf" 1 "$wavelod" mesh-from-scans "$tmp/none.conf" -o "$tmp/none.ply"
check "mesh-from-scans no output" 2 "$wavelod" mesh-from-scans "$tmp/ring/fandisk.conf"
check "scan bad view" 2 "$wavelod" scan "$bunny" -o "$tmp/x" --views sideways
check "scan bad resolution" 2 "$wavelod" scan "$bunny" -o "$tmp/x" --resolution 0x10
check "scan broken mesh" 1 "$wavelod" scan "$assimp/invalid/empty.ply" -o "$tmp/broken-scan"

# The asset: cook, info, extract; deterministic; damaged assets refused with one line
check "cook" 0 "$wavelod" cook "$fandisk" -o "$tmp/fandisk.wlod" --json
contains "cook json levels" "$tmp/out" '"levels":4'
contains "cook json per level" "$tmp/out" '"per_level":[{"level":0'
contains "cook json seconds" "$tmp/out" '"seconds":{"base_mesh":'
contains "cook json manifold" "$tmp/out" '"never_selected":0'
contains "cook json level check" "$tmp/out" '"dropped_level":0}'
# A base too coarse for the remesh: the level that moves away from the input is left out, said
check "cook coarse base" 0 "$wavelod" cook "$fandisk" -o "$tmp/fandisk64.wlod" --base-triangles 64 --json
contains "cook coarse base levels" "$tmp/out" '"levels":3'
contains "cook coarse base json" "$tmp/out" '"dropped_level":4}'
contains "cook coarse base note" "$tmp/err" "note: level 4 left out: it was farther from the input than level 3"
check "cook coarse base asked" 0 "$wavelod" cook "$fandisk" -o "$tmp/fandisk64.wlod" --base-triangles 64 --levels 4
contains "cook coarse base warning" "$tmp/err" "warning: level 4 is farther from the input than level 3"
check "cook text" 0 "$wavelod" cook "$fandisk" -o "$tmp/fandisk2.wlod"
contains "cook summary" "$tmp/out" "bits per input vertex"
# A non-manifold edge: what the runtime never selects is counted and said
fin="$(dirname "$0")/data/fin_octahedron.obj"
check "cook fin" 0 "$wavelod" cook "$fin" -o "$tmp/fin.wlod" --levels 3
contains "cook fin note" "$tmp/out" "165 vertices lie on or need an edge that three or more base triangles share"
check "info fin" 0 "$wavelod" info "$tmp/fin.wlod" --json
contains "info fin count" "$tmp/out" '"never_selected":165'
checks=$((checks + 1))
if ! cmp -s "$tmp/fandisk.wlod" "$tmp/fandisk2.wlod"; then echo "FAIL: two cooks differ"; failures=$((failures + 1)); fi
check "info asset" 0 "$wavelod" info "$tmp/fandisk.wlod" --json
contains "info asset prefix bytes" "$tmp/out" '"prefix_bytes":'
check "info asset text" 0 "$wavelod" info "$tmp/fandisk.wlod"
contains "info asset table" "$tmp/out" "prefix bytes"
# Levels in chunks: fandisk's level 3 (about 530 bytes) in two by default, one with --chunks 1
check "info asset chunks" 0 "$wavelod" info "$tmp/fandisk.wlod" --json
contains "info asset chunk prefixes" "$tmp/out" '"chunks":2,"chunk_prefix_bytes":['
check "cook one chunk" 0 "$wavelod" cook "$fandisk" -o "$tmp/fandisk1.wlod" --chunks 1 --json
contains "cook one chunk json" "$tmp/out" '"never_selected":0,"chunks":1,"chunk_prefix_bytes":['
checks=$((checks + 1))
if [ "$(stat -c %s "$tmp/fandisk1.wlod")" -ge "$(stat -c %s "$tmp/fandisk.wlod")" ]; then
  echo "FAIL: one chunk a level is not smaller"; failures=$((failures + 1))
fi
# The base's positions coarse first (two chunks) by default, in one chunk when asked
check "info asset base" 0 "$wavelod" info "$tmp/fandisk.wlod" --json
checks=$((checks + 1))
if ! grep -qE '"level":0,[^}]*"chunks":2,' "$tmp/out"; then
  echo "FAIL: the default base is not in two chunks"; failures=$((failures + 1))
fi
check "cook base in one chunk" 0 "$wavelod" cook "$fandisk" -o "$tmp/fandisk0.wlod" --base-refinement 0 --json
contains "cook base in one chunk json" "$tmp/out" '"chunks":1,"chunk_prefix_bytes":['
contains "cook base in one chunk bits" "$tmp/out" '"base_refinement_bits":0'
check "cook bad base refinement" 2 "$wavelod" cook "$fandisk" -o "$tmp/x.wlod" --base-refinement 9
check "cook bad chunks" 2 "$wavelod" cook "$fandisk" -o "$tmp/x.wlod" --chunks 0
# Chunks of equal bytes, the same surfaces: the same size to a few bytes (only the cuts move)
check "cook equal chunks" 0 "$wavelod" cook "$fandisk" -o "$tmp/fandisk_eq.wlod" --chunk-growth 1
checks=$((checks + 1))
size_difference=$(( $(stat -c %s "$tmp/fandisk_eq.wlod") - $(stat -c %s "$tmp/fandisk.wlod") ))
if ! cmp -s "$tmp/fandisk_eq.wlod" "$tmp/fandisk.wlod" && [ "${size_difference#-}" -le 16 ]; then :; else
  echo "FAIL: --chunk-growth 1 did not cut otherwise at the same size"; failures=$((failures + 1))
fi
check "cook bad chunk growth" 2 "$wavelod" cook "$fandisk" -o "$tmp/x.wlod" --chunk-growth 0
check "cook too many chunks" 2 "$wavelod" cook "$fandisk" -o "$tmp/x.wlod" --chunks 65
# Coarse levels on coarser steps where they pay: the bunny's four levels at 2, 1.375, 1 and 1 times
# the asset's step; fandisk's finer levels would pay more than its coarse ones save, so it has one
# step (the cook with them is reported). --coarse-step-growth 1 gives every level the same one.
check "cook bunny" 0 "$wavelod" cook "$bunny" -o "$tmp/bunny.wlod" --json
contains "cook bunny coarse steps" "$tmp/out" '"coarse_steps":true,"one_step_bytes":'
steps=$(grep -o '"coefficient_step":[0-9.e+-]*' "$tmp/out" | cut -d: -f2 | tr '\n' ' ')
checks=$((checks + 1))
if ! awk -v s="$steps" 'BEGIN { n = split(s, v, " "); d = v[2] - 2 * v[1]; e = v[3] - 1.375 * v[1]; exit !(n == 5 && d * d < 1e-14 * v[1] * v[1] && e * e < 1e-14 * v[1] * v[1] && v[4] == v[1] && v[5] == v[1]) }'; then
  echo "FAIL: the bunny's level steps are not 2, 1.375, 1, 1 times the asset's: $steps"; failures=$((failures + 1))
fi
check "info fandisk steps" 0 "$wavelod" cook "$fandisk" -o "$tmp/fandisk_steps.wlod" --json
contains "cook fandisk one step" "$tmp/out" '"coarse_steps":false,"coarse_step_bytes":'
steps=$(grep -o '"coefficient_step":[0-9.e+-]*' "$tmp/out" | cut -d: -f2 | sort -u | wc -l)
checks=$((checks + 1))
if [ "$steps" -ne 1 ]; then
  echo "FAIL: fandisk's levels are on other steps"; failures=$((failures + 1))
fi
check "cook one step" 0 "$wavelod" cook "$bunny" -o "$tmp/bunny_one.wlod" --coarse-step-growth 1 --json
contains "cook one step json" "$tmp/out" '"coarse_steps":false,'
steps=$(grep -o '"coefficient_step":[0-9.e+-]*' "$tmp/out" | cut -d: -f2 | sort -u | wc -l)
checks=$((checks + 1))
if [ "$steps" -ne 1 ]; then
  echo "FAIL: --coarse-step-growth 1 left levels on other steps"; failures=$((failures + 1))
fi
check "cook bad coarse step growth" 2 "$wavelod" cook "$fandisk" -o "$tmp/x.wlod" --coarse-step-growth 0.5
# A prefix as a stream draws it: the first chunk of level 4 in place, the rest predicted
prefix=$("$wavelod" info "$tmp/fandisk.wlod" --json | grep -o '"chunk_prefix_bytes":\[[0-9]*' | tail -1 | grep -o '[0-9]*$')
check "extract prefix" 0 "$wavelod" extract "$tmp/fandisk.wlod" --bytes "$prefix" -o "$tmp/fandisk-prefix.ply" --json
contains "extract prefix partial level" "$tmp/out" '"levels_loaded":4,"levels_complete":3,"decoded_vertices":'
check "extract prefix compare" 0 "$wavelod" compare "$fandisk" "$tmp/fandisk-prefix.ply" --samples 50000 --json
check "extract prefix too short" 1 "$wavelod" extract "$tmp/fandisk.wlod" --bytes 100 -o "$tmp/fandisk-short.ply"
contains "extract prefix too short message" "$tmp/err" "truncated"
checks=$((checks + 1))
if [ -e "$tmp/fandisk-short.ply" ]; then echo "FAIL: a refused prefix left an output file"; failures=$((failures + 1)); fi
check "extract finest" 0 "$wavelod" extract "$tmp/fandisk.wlod" -o "$tmp/fandisk-max.ply" --json
contains "extract finest triangles" "$tmp/out" '"level":4,"vertices":'
check "extract compare" 0 "$wavelod" compare "$fandisk" "$tmp/fandisk-max.ply" --samples 50000 --json
below "fandisk asset Hausdorff" "$(grep -o '"hausdorff_relative":[-0-9.e+]*' "$tmp/out" | cut -d: -f2)" 0.005
# --smooth: one level more, at its predictions
check "extract smooth" 0 "$wavelod" extract "$tmp/fandisk.wlod" --smooth -o "$tmp/fandisk-smooth.ply" --json
contains "extract smooth level" "$tmp/out" '"level":5,"vertices":'
# --smooth of a prefix: one level past the partial one
check "extract prefix smooth" 0 "$wavelod" extract "$tmp/fandisk.wlod" --bytes "$prefix" --smooth -o "$tmp/fandisk-prefix-smooth.ply" --json
contains "extract prefix smooth levels" "$tmp/out" '"levels_loaded":5,"levels_complete":3,"decoded_vertices":'
check "extract base" 0 "$wavelod" extract "$tmp/fandisk.wlod" --level 0 -o "$tmp/fandisk-0.obj"
check "extract ratio" 0 "$wavelod" extract "$tmp/fandisk.wlod" --ratio 0.3 -o "$tmp/fandisk-30.ply" --json
contains "extract ratio mode" "$tmp/out" '"mode":"ratio"'
check "extract ratio closed" 0 "$wavelod" info "$tmp/fandisk-30.ply" --json
contains "extract ratio is closed" "$tmp/out" '"boundary_edges":0'
check "extract camera" 0 "$wavelod" extract "$tmp/fandisk.wlod" --camera "eye=0,0,3 fov=50 size=640x480" \
  --tolerance 0.5 -o "$tmp/fandisk-view.obj" --json
contains "extract camera mode" "$tmp/out" '"mode":"camera"'
summed_triangles=$(json_number triangles)
check "extract camera closed" 0 "$wavelod" info "$tmp/fandisk-view.obj" --json
contains "extract camera is closed" "$tmp/out" '"boundary_edges":0'
check "extract camera exact bounds" 0 "$wavelod" extract "$tmp/fandisk.wlod" --camera "eye=0,0,3 fov=50 size=640x480" \
  --tolerance 0.5 --exact-bounds -o "$tmp/fandisk-exact.obj" --json
contains "extract exact bounds mode" "$tmp/out" '"mode":"camera"'
below "extract --exact-bounds: fewer triangles" "$(json_number triangles)" "$summed_triangles"
check "extract exact bounds closed" 0 "$wavelod" info "$tmp/fandisk-exact.obj" --json
contains "extract exact bounds is closed" "$tmp/out" '"boundary_edges":0'
check "extract exact bounds alone" 2 "$wavelod" extract "$tmp/fandisk.wlod" --exact-bounds -o "$tmp/x.obj"
check "extract camera without eye" 2 "$wavelod" extract "$tmp/fandisk.wlod" --camera "fov=50" -o "$tmp/x.obj"
check "extract camera bad key" 2 "$wavelod" extract "$tmp/fandisk.wlod" --camera "eye=0,0,3 zoom=2" -o "$tmp/x.obj"
check "extract camera key twice" 2 "$wavelod" extract "$tmp/fandisk.wlod" --camera "eye=0,0,3 eye=1,1,1" -o "$tmp/x.obj"
contains "extract camera key twice message" "$tmp/err" "'eye' is given twice"
check "extract camera bad vector" 2 "$wavelod" extract "$tmp/fandisk.wlod" --camera "eye=0,0" -o "$tmp/x.obj"
check "extract two modes" 2 "$wavelod" extract "$tmp/fandisk.wlod" --ratio 0.5 --level 1 -o "$tmp/x.obj"
check "extract tolerance alone" 2 "$wavelod" extract "$tmp/fandisk.wlod" --tolerance 2 -o "$tmp/x.obj"
check "extract level out of range" 2 "$wavelod" extract "$tmp/fandisk.wlod" --level 9 -o "$tmp/x.obj"
check "cook to a non-asset name" 2 "$wavelod" cook "$fandisk" -o "$tmp/fandisk.obj"
check "cook bad precision" 2 "$wavelod" cook "$fandisk" -o "$tmp/x.wlod" --precision 2
contains "a range reads as people write numbers" "$tmp/err" "from 1e-07 to 0.5, not '2'"
check "cook bad prediction" 2 "$wavelod" cook "$fandisk" -o "$tmp/x.wlod" --prediction best
contains "cook bad prediction message" "$tmp/err" "butterfly, midpoint or smallest"
check "cook smallest" 0 "$wavelod" cook "$fandisk" -o "$tmp/smallest.wlod" --base-ratio 0.03 --prediction smallest --json
contains "cook smallest json" "$tmp/out" '"prediction":"midpoint","other_prediction_bytes":'
check "cook broken mesh" 1 "$wavelod" cook "$assimp/invalid/empty.ply" -o "$tmp/broken.wlod"
checks=$((checks + 1))
if [ -e "$tmp/broken.wlod" ]; then echo "FAIL: failed cook left an output file"; failures=$((failures + 1)); fi
head -c 300 "$tmp/fandisk.wlod" > "$tmp/truncated.wlod"
check "extract truncated asset" 1 "$wavelod" extract "$tmp/truncated.wlod" -o "$tmp/t.obj"
contains "truncated message" "$tmp/err" "truncated.wlod: truncated"
cp "$tmp/fandisk.wlod" "$tmp/flipped.wlod"
printf '\x55' | dd of="$tmp/flipped.wlod" bs=1 seek=400 conv=notrunc 2>/dev/null
check "info damaged asset" 1 "$wavelod" info "$tmp/flipped.wlod"
contains "damaged message" "$tmp/err" "checksum mismatch"
checks=$((checks + 1))
if [ "$(wc -l <"$tmp/err")" -ne 1 ]; then echo "FAIL: damaged asset: message is not one line"; failures=$((failures + 1)); fi
cp "$tmp/fandisk-0.obj" "$tmp/not-an-asset.wlod"
check "info not an asset" 1 "$wavelod" info "$tmp/not-an-asset.wlod"
contains "not an asset message" "$tmp/err" "not a .wlod asset"

# Bad input: exit 1, one line naming the file, no output file
for bad in invalid/empty.ply invalid/OutOfMemory.off glTF2/IndexOutOfRange/IndexOutOfRange.gltf \
           glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb; do
  check "refuse $bad" 1 "$wavelod" convert "$assimp/$bad" "$tmp/bad.glb"
  contains "message names $bad" "$tmp/err" "$assimp/$bad"
  checks=$((checks + 1))
  if [ "$(wc -l <"$tmp/err")" -ne 1 ]; then echo "FAIL: $bad: message is not one line"; failures=$((failures + 1)); fi
  checks=$((checks + 1))
  if ls "$tmp" | grep -q '^bad\.glb'; then echo "FAIL: $bad left an output file"; failures=$((failures + 1)); fi
done
check "missing file" 1 "$wavelod" info "$tmp/nothing.obj"
check "unwritable output" 1 "$wavelod" convert "$bunny" "$tmp/no/such/dir/out.ply"
check "unknown output format" 2 "$wavelod" convert "$bunny" "$tmp/out.xyz"

# Results with nothing in them are failures, not empty files; a limit of 0 is not "no limit"
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n' >"$tmp/flat.obj"
printf '# nothing\n' >"$tmp/nothing.obj"
check "convert a file without triangles" 1 "$wavelod" convert "$tmp/nothing.obj" "$tmp/nothing.ply"
contains "convert says why" "$tmp/err" "no triangles"
checks=$((checks + 1))
if [ -e "$tmp/nothing.ply" ]; then echo "FAIL: convert wrote an empty mesh"; failures=$((failures + 1)); fi
# The commands that need a surface say so in one line, not a warning and then an error.
for command in cook base remesh scan; do
  out="$tmp/nothing.$command"
  [ "$command" = cook ] && out="$tmp/nothing.wlod"
  [ "$command" = base ] || [ "$command" = remesh ] && out="$tmp/nothing.$command.obj"
  check "$command of a file without triangles" 1 "$wavelod" "$command" "$tmp/nothing.obj" -o "$out"
  contains "$command says why" "$tmp/err" "nothing.obj: the file holds no triangles"
  checks=$((checks + 1))
  if [ "$(wc -l <"$tmp/err")" -ne 1 ]; then echo "FAIL: $command of nothing: message is not one line"; failures=$((failures + 1)); fi
  checks=$((checks + 1))
  if [ -e "$out" ]; then echo "FAIL: $command of nothing wrote $out"; failures=$((failures + 1)); fi
done
check "compare against a mesh without area" 1 "$wavelod" compare "$tmp/flat.obj" "$bunny"
contains "compare says why" "$tmp/err" "no area"
check "mesh-from-scans that keeps nothing" 1 "$wavelod" mesh-from-scans "$tmp/ring/fandisk.conf" -o "$tmp/none.ply" --min-weight 1e9
contains "mesh-from-scans says why" "$tmp/err" "no triangles"
checks=$((checks + 1))
if [ -e "$tmp/none.ply" ]; then echo "FAIL: mesh-from-scans wrote an empty mesh"; failures=$((failures + 1)); fi
check "base --max-error 0" 2 "$wavelod" base "$fandisk" -o "$tmp/zero.obj" --max-error 0
contains "base --max-error 0 message" "$tmp/err" "above 0"
check "cook --base-ratio 0" 2 "$wavelod" cook "$fandisk" -o "$tmp/zero.wlod" --base-ratio 0
check "an option given twice" 2 "$wavelod" base "$fandisk" -o "$tmp/a.obj" --output "$tmp/b.obj"
contains "an option given twice says so" "$tmp/err" "given twice"

echo "$((checks - failures)) passed, $failures failed"
[ "$failures" -eq 0 ]
