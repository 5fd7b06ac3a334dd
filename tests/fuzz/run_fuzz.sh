#!/bin/bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a bounded time: the link decoder
# and every reader of files users give (config, the five calibration formats, the ASL index, frame
# directories, PNG). One line per target; fails when any target finds a crash, a sanitizer report, a leak,
# an uncaught exception or a hang.
# usage: tests/fuzz/run_fuzz.sh BUILD_DIR SECONDS [TARGET...]
#   BUILD_DIR: a configured and built tree (its app/link/roomsense.pb.{c,h} are used, its tools make seeds).
#   SECONDS: how long each target runs. TARGET: only these (link_decoder, config, calib_opencv_stereo, ...).
# Seeds: the shared data (the tree's ROOMSENSE_TEST_DATA_DIR) when it is there, config/default.yaml, a small
# synthetic capture. What a target finds new is kept in BUILD_DIR/fuzz/corpus/TARGET for the next run.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
build=$(cd "$1" && pwd)
seconds=${2:-30}
# libFuzzer takes -max_total_time=0 for no limit at all.
[[ "$seconds" =~ ^[1-9][0-9]*$ ]] || { echo "run_fuzz.sh: SECONDS must be a whole number > 0, got '$seconds'" >&2; exit 2; }
shift $(($# < 2 ? $# : 2))
out="$build/fuzz"
all_targets=(link_decoder config calib_opencv_stereo calib_opencv_pair calib_asl calib_orbslam calib_ros
  asl_index frame_dirs png_reader)
if [ $# -gt 0 ]; then targets=("$@"); else targets=("${all_targets[@]}"); fi
for t in "${targets[@]}"; do
  [ -f "$here/fuzz_$t.cpp" ] || { echo "run_fuzz.sh: no target '$t' (${all_targets[*]})" >&2; exit 2; }
done
mkdir -p "$out/obj" "$out/corpus" "$out/seeds" "$out/logs" "$out/artifacts"

# ---- build: project sources once each (coverage-instrumented), then one binary per target
warnings=(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Werror)
sanitize=(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
system_includes=()
for inc in $(pkg-config --cflags-only-I opencv4 libpng yaml-cpp 2>/dev/null || echo -I/usr/include/opencv4); do
  system_includes+=(-isystem "${inc#-I}")
done
cxxflags=(-std=c++20 -g -O1 "${sanitize[@]}" "${warnings[@]}" -I "$build/app/link" -I "$src" "${system_includes[@]}")
# An object is rebuilt when it is missing, when the flags changed, or when a file it includes is newer.
flags_id=$(printf '%s\n' "${cxxflags[@]}" | md5sum | cut -c1-12)
if [ "$(cat "$out/obj/flags" 2>/dev/null)" != "$flags_id" ]; then
  rm -f "$out"/obj/*.o "$out"/obj/*.d
  echo "$flags_id" > "$out/obj/flags"
fi
stale() {
  local obj=$1 dep=${1%.o}.d f
  [ -f "$obj" ] && [ -f "$dep" ] || return 0
  for f in $(sed -e 's/^[^:]*://' -e 's/\\$//' "$dep"); do
    [ "$f" -nt "$obj" ] && return 0
  done
  return 1
}
compile() {  # SOURCE OBJECT EXTRA_FLAGS...
  local source=$1 obj=$2
  shift 2
  if stale "$obj"; then
    case "$source" in
      *.c) clang -g -O1 "${sanitize[@]}" -I "$build/app/link" "$@" -MMD -MF "${obj%.o}.d" -c "$source" -o "$obj" ;;
      *) clang++ "${cxxflags[@]}" "$@" -MMD -MF "${obj%.o}.d" -c "$source" -o "$obj" ;;
    esac
  fi
}
# Objects are named by the source's file name alone, so that a move between folders changes only this list.
# The calibration readers and checks are every .cpp of hal/calibration/, as CMake builds them.
calibration_sources=()
for s in "$src"/hal/calibration/*.cpp; do calibration_sources+=("hal/calibration/$(basename "$s")"); done
project_sources=(app/link/protocol.cpp app/config.cpp "${calibration_sources[@]}" hal/io/png_reader.cpp
  hal/source/replay/replay_source.cpp)
pids=()
jobs_max=$(nproc)
run_bg() {
  "$@" &
  pids+=($!)
  if [ "${#pids[@]}" -ge "$jobs_max" ]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
}
run_bg compile "$build/app/link/roomsense.pb.c" "$out/obj/roomsense.pb.o"
for s in "${project_sources[@]}"; do
  run_bg compile "$src/$s" "$out/obj/$(basename "${s%.cpp}").o" -fsanitize=fuzzer-no-link
done
for t in "${targets[@]}"; do
  run_bg compile "$here/fuzz_$t.cpp" "$out/obj/fuzz_$t.o" -fsanitize=fuzzer-no-link
done
for p in "${pids[@]}"; do wait "$p"; done

objects_of() {  # the project objects and libraries each target links
  local o="$out/obj" calibration="" s
  for s in "${calibration_sources[@]}"; do calibration+="$o/$(basename "${s%.cpp}").o "; done
  case "$1" in
    link_decoder) echo "$o/protocol.o $o/roomsense.pb.o -lprotobuf-nanopb -lz" ;;
    config) echo "$o/config.o -lyaml-cpp" ;;
    calib_*) echo "$calibration-lopencv_core -lyaml-cpp" ;;
    asl_index | frame_dirs)
      echo "$o/replay_source.o $calibration$o/png_reader.o -lopencv_imgcodecs -lopencv_core -lyaml-cpp -lpng16 -lz" ;;
    png_reader) echo "$o/png_reader.o -lopencv_core -lpng16 -lz" ;;
  esac
}
for t in "${targets[@]}"; do
  # shellcheck disable=SC2046
  clang++ -fsanitize=fuzzer "${sanitize[@]}" "$out/obj/fuzz_$t.o" $(objects_of "$t") -o "$out/fuzz_$t"
done

# ---- seeds: real files where the shared data is there; each target's directory is made afresh
data=$(sed -n 's/^ROOMSENSE_TEST_DATA_DIR:PATH=//p' "$build/CMakeCache.txt" 2>/dev/null || true)
data=${data:-$src/../shared/data}
[ -d "$data" ] || echo "run_fuzz.sh: no shared data at $data: seeding from the tree and a synthetic capture only"
sep=$'\n#--next-file--\n'  # fuzz_files.hpp: kFileSeparator
n=0
seed() {  # TARGET FILE...: one seed, the files joined by the separator (skipped when one is missing)
  local t=$1 f first=1
  shift
  for f in "$@"; do [ -f "$f" ] || return 0; done
  n=$((n + 1))
  for f in "$@"; do
    [ $first = 1 ] || printf '%s' "$sep"
    cat "$f"
    first=0
  done > "$out/seeds/$t/$n"
}
seed_text() { n=$((n + 1)); printf '%s' "$2" > "$out/seeds/$1/$n"; }
for t in "${targets[@]}"; do rm -rf "$out/seeds/$t"; mkdir -p "$out/seeds/$t" "$out/corpus/$t"; done
want() { local t; for t in "${targets[@]}"; do [ "$t" = "$1" ] && return 0; done; return 1; }
cal=$data/calib
single_calibrations=("$data"/dev/d00[01]/calib.yaml "$data"/middlebury/*/calib.yaml "$cal"/*/*.yml "$cal"/*/*.yaml
  "$cal"/*/*.xml "$data"/euroc_v1_01_easy/cam0/sensor.yaml)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
capture=""
if [ -x "$build/roomsense_make_capture" ] &&
  "$build/roomsense_make_capture" "$tmp/cap" --frames 3 --size 64x48 > /dev/null 2>&1; then
  capture=$tmp/cap
fi
# The link decoder: real frames, from a short replay of the synthetic capture.
if want link_decoder && [ -n "$capture" ] && [ -x "$build/roomsense" ]; then
  "$build/roomsense" replay "$capture" --link "$out/seeds/link_decoder/replay.bin" > /dev/null 2>&1 || true
fi
if want config; then
  seed config "$src/config/default.yaml"
  seed_text config $'source: replay\nstereo:\n  algorithm: sgbm\n  num_disparities: 32\n'"$sep"$'budget_ms=50\nreplay.path="cap"\n'
fi
for t in calib_opencv_stereo calib_orbslam; do
  if want $t; then for f in "${single_calibrations[@]}"; do seed $t "$f"; done; fi
done
if want calib_opencv_pair; then
  thaytan=$cal/opencv_stereo_yml_thaytan
  seed calib_opencv_pair "$thaytan/intrinsics.yml" "$thaytan/extrinsics.yml"
  seed calib_opencv_pair "$thaytan/intrinsics.yml" "$thaytan/extrinsics-without-zero-disparity.yml"
  seed calib_opencv_pair "$cal/opencv_stereo_chessboard/intrinsics.yml" "$thaytan/extrinsics-without-zero-disparity.yml"
fi
if want calib_asl; then
  seed calib_asl "$data/euroc_v1_01_easy/cam0/sensor.yaml" "$data/euroc_v1_01_easy/cam1/sensor.yaml"
  seed calib_asl "$data/euroc_v1_01_easy/cam1/sensor.yaml" "$data/euroc_v1_01_easy/cam0/sensor.yaml"
fi
if want calib_ros; then
  seed calib_ros "$cal/ros_camera_info_640x480/left.yaml" "$cal/ros_camera_info_640x480/right.yaml"
  seed calib_ros "$cal/ros_camera_info_640x480/right.yaml" "$cal/ros_camera_info_640x480/left.yaml"
fi
if want asl_index; then
  seed asl_index "$data/euroc_v1_01_easy/cam0/data.csv" "$data/euroc_v1_01_easy/cam1/data.csv"
  # The fuzz capture's own images (fuzz_capture.hpp: 0.png .. 6.png), in step and out of step.
  head='#timestamp [ns],filename'
  seed_text asl_index "$head"$'\n1000,0.png\n2000,0.png\n3000,1.png\n4000,2.png\n'"$sep$head"$'\n1000,0.png\n2500,0.png\n3000,6.png\n'
  seed_text asl_index "$head"$'\n5,3.png\n6,0.png\n'"$sep$head"$'\n6,0.png\n7,4.png\n'
fi
if want frame_dirs; then
  seed_text frame_dirs $'calib.yaml\n000000/left.png\n000000/right.png\n000001/left.png\n000001/right.png:1\n000003/left.png\n000003/right.png\n'
  seed_text frame_dirs $'000000/intrinsics.yml\n000000/extrinsics.yml\n000000/left.png\n000000/right.png:6\n000002/left.png:2\n'
  seed_text frame_dirs $'calib.yaml\nleft.png\nright.png:5\n'
  # The listings of real captures (frame directories), as the scanner sees them.
  for c in "$data/dev/d000" "$capture"; do
    if [ -d "$c" ]; then seed_text frame_dirs "$(cd "$c" && find . -mindepth 1 | sed 's|^\./||' | sort)"; fi
  done
fi
if want png_reader; then
  small_pngs=()
  if [ -d "$data" ]; then
    mapfile -t small_pngs < <(find "$data/dev/d000" "$data/dev/d001" "$data/middlebury" -name '*.png' -size -64k \
      2> /dev/null | sort)
  fi
  if [ -n "$capture" ]; then mapfile -t -O "${#small_pngs[@]}" small_pngs < <(find "$capture" -name '*.png' | sort); fi
  for f in "${small_pngs[@]}"; do seed png_reader "$f"; done
  # A palette image with transparency (tRNS), which the captures have none of (test_png_reader.cpp).
  n=$((n + 1))
  printf '%b' \
    '\x89\x50\x4e\x47\x0d\x0a\x1a\x0a\x00\x00\x00\x0d\x49\x48\x44\x52\x00\x00\x00\x02\x00\x00\x00\x02\x08' \
    '\x03\x00\x00\x00\x45\x68\xfd\x16\x00\x00\x00\x06\x50\x4c\x54\x45\xff\x00\x00\x00\xff\x00\xd2\x87\xef' \
    '\x71\x00\x00\x00\x01\x74\x52\x4e\x53\x80\xad\x5e\x5b\x46\x00\x00\x00\x0c\x49\x44\x41\x54\x78\x9c\x63' \
    '\x60\x60\x04\x42\x00\x00\x0c\x00\x03\x2b\x63\xcb\x50\x00\x00\x00\x00\x49\x45\x4e\x44\xae\x42\x60\x82' > "$out/seeds/png_reader/$n"
fi

# ---- runs
max_len() {
  case "$1" in
    link_decoder) echo 4096 ;;
    config) echo 24576 ;;
    frame_dirs) echo 2048 ;;
    png_reader) echo 65536 ;;
    *) echo 8192 ;;
  esac
}
failed=0
for t in "${targets[@]}"; do
  log="$out/logs/$t.log"
  start=$(date +%s.%N)
  status=0
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$out/fuzz_$t" -max_total_time="$seconds" -max_len="$(max_len "$t")" -timeout=20 -print_final_stats=1 \
    -artifact_prefix="$out/artifacts/$t-" "$out/corpus/$t" "$out/seeds/$t" > "$log" 2>&1 || status=$?
  elapsed=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.0f", b - a }')
  executions=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  if [ "$status" = 0 ]; then
    printf 'fuzz: %s: %s executions in %s s, 0 crashes\n' "$t" "${executions:-?}" "$elapsed"
  else
    failed=1
    artifact=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
    printf 'fuzz: %s: %s executions in %s s, 1 crash (exit %s; input %s; log %s)\n' "$t" "${executions:-?}" \
      "$elapsed" "$status" "${artifact:-none}" "$log"
    grep -E 'ERROR: |runtime error|==[0-9]+==|#[0-9]+ 0x|SUMMARY|terminate|what\(\)' "$log" | head -30 >&2 || tail -30 "$log" >&2
  fi
done
exit $failed
