#!/usr/bin/env bash
# wavelod-view end to end on lavapipe: frames written, --json per frame, validation clean, bad
# input refused with one line. usage: view_test.sh WAVELOD_VIEW ASSET
set -u
view=$1 asset=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$view" "$asset" --out "$tmp/orbit" --orbit 3 --size 160x120 --validation --json >"$tmp/out" 2>"$tmp/err" \
  || fail "orbit exited $?: $(head -3 "$tmp/err")"
grep -q '"validation":true,"validation_messages":0' "$tmp/out" \
  || fail "validation on and silent: $(head -c 300 "$tmp/out")"
[ "$(grep -o '"triangles":' "$tmp/out" | wc -l)" -eq 3 ] || fail "three frames expected in --json"
[ -f "$tmp/orbit/frame_0002.png" ] || fail "frame_0002.png missing"
# Measured bounds: fewer triangles for the same camera and tolerance.
"$view" "$asset" --out "$tmp/summed_frames" --camera "eye=0,0,3 fov=40" --size 320x240 --json >"$tmp/summed" 2>/dev/null \
  || fail "camera, summed bounds"
"$view" "$asset" --out "$tmp/exact" --camera "eye=0,0,3 fov=40" --size 320x240 --exact-bounds --json >"$tmp/measured" \
  2>/dev/null || fail "camera, --exact-bounds"
summed=$(grep -o '"triangles":[0-9]*' "$tmp/summed" | head -1 | cut -d: -f2)
measured=$(grep -o '"triangles":[0-9]*' "$tmp/measured" | head -1 | cut -d: -f2)
[ -n "$summed" ] && [ -n "$measured" ] && [ "$measured" -lt "$summed" ] \
  || fail "--exact-bounds: $measured triangles, not fewer than $summed"
# Streaming: from the base section on, a tenth of the file a frame with partial levels, the vertex
# data uploaded again whenever the asset's revision moves; the last frame, the asset whole, is the
# same image as the asset loaded whole (no hysteresis, so no frame remembers another).
step=$(( ($(stat -c %s "$asset") + 9) / 10 ))
"$view" "$asset" --out "$tmp/streamed" --camera "eye=0,0,3 fov=40" --size 320x240 --stream "$step" --hysteresis 1 \
  --validation --json >"$tmp/stream" 2>"$tmp/err" || fail "--stream exited $?: $(head -3 "$tmp/err")"
"$view" "$asset" --out "$tmp/whole" --camera "eye=0,0,3 fov=40" --size 320x240 --hysteresis 1 >/dev/null 2>&1 \
  || fail "--hysteresis 1"
grep -q '"validation_messages":0' "$tmp/stream" || fail "--stream: validation messages"
last=$(ls "$tmp/streamed" | tail -1)
[ "$(grep -o '"received_bytes":[0-9]*' "$tmp/stream" | tail -1 | cut -d: -f2)" -eq "$(stat -c %s "$asset")" ] \
  || fail "--stream: the last frame has not received the whole asset"
[ "$(grep -o '"received_bytes":' "$tmp/stream" | wc -l)" -gt 3 ] || fail "--stream: more than three frames expected"
cmp -s "$tmp/streamed/$last" "$tmp/whole/frame_0000.png" || fail "--stream: the last frame differs from the whole asset's"
cmp -s "$tmp/streamed/frame_0000.png" "$tmp/whole/frame_0000.png" && fail "--stream: the first frame is already the whole asset's"
"$view" "$asset" --out "$tmp/x" --stream 0 >/dev/null 2>&1; [ $? -eq 2 ] || fail "--stream 0: exit 2"
"$view" "$asset" --out "$tmp/x" --hysteresis 1.5 >/dev/null 2>&1; [ $? -eq 2 ] || fail "--hysteresis 1.5: exit 2"
"$view" "$asset" --out "$tmp/fig" --figure7 --size 64x64 >/dev/null 2>&1 || fail "figure7"
[ -f "$tmp/fig/figure7.png" ] || fail "figure7.png missing"
"$view" "$asset" --out "$tmp/cam" --camera "eye=0,0,3 fov=40" --wireframe >/dev/null 2>&1 || fail "camera"
"$view" "$asset" --out "$tmp/x" --camera "fov=40" >/dev/null 2>&1; [ $? -eq 2 ] || fail "camera without eye: exit 2"
"$view" "$asset" --out "$tmp/x" --orbit 2 --figure7 >/dev/null 2>&1; [ $? -eq 2 ] || fail "two modes: exit 2"
"$view" "$tmp/none.wlod" --out "$tmp/x" >/dev/null 2>"$tmp/err"; [ $? -eq 1 ] || fail "missing asset: exit 1"
grep -q "none.wlod" "$tmp/err" || fail "missing asset: message names the file"
head -c 200 "$asset" >"$tmp/short.wlod"
"$view" "$tmp/short.wlod" --out "$tmp/x" >/dev/null 2>"$tmp/err"; [ $? -eq 1 ] || fail "truncated asset: exit 1"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "truncated asset: one line"
"$view" --help >/dev/null || fail "--help"
# The window, on a virtual display when xvfb-run is there (scripts/setup installs it).
if command -v xvfb-run >/dev/null; then
  timeout 120 xvfb-run -a "$view" "$asset" --window --frames 12 --size 320x200 --wireframe --validation --json >"$tmp/out" \
    2>"$tmp/err" || fail "window exited $?: $(head -3 "$tmp/err")"
  grep -q '"frames":12' "$tmp/out" || fail "window: 12 frames expected: $(head -c 300 "$tmp/out")"
  grep -q '"validation_messages":0' "$tmp/out" || fail "window: validation messages"
else
  echo "view: xvfb-run not installed, the window is not tried"
fi
"$view" "$asset" --window --out "$tmp/x" >/dev/null 2>&1; [ $? -eq 2 ] || fail "--window with --out: exit 2"
"$view" "$asset" --out "$tmp/x" --orbit abc >/dev/null 2>&1; [ $? -eq 2 ] || fail "--orbit abc: exit 2"
"$view" "$asset" --out "$tmp/x" --tolerance inf >/dev/null 2>&1; [ $? -eq 2 ] || fail "--tolerance inf: exit 2"
touch "$tmp/file"
"$view" "$asset" --out "$tmp/file" >/dev/null 2>"$tmp/err"; [ $? -eq 1 ] || fail "--out on a file: exit 1"
[ "$failures" -eq 0 ] && echo "view: all checks passed"
[ "$failures" -eq 0 ]
