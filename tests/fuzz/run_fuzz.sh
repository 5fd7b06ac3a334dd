#!/bin/bash
# Builds the link decoder's libFuzzer target with clang (ASan + UBSan) and runs it for a bounded time.
# usage: tests/fuzz/run_fuzz.sh BUILD_DIR SECONDS
#   BUILD_DIR: a configured and built tree (its app/link/roomsense.pb.{c,h} are used).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
build=$(cd "$1" && pwd)
seconds=${2:-30}
out="$build/fuzz"
mkdir -p "$out/corpus"
flags=(-g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I "$build/app/link" -I "$src")
clang -g -O1 -fsanitize=address,undefined -c "$build/app/link/roomsense.pb.c" -I "$build/app/link" -o "$out/roomsense.pb.o"
clang++ -std=c++20 "${flags[@]}" "$here/fuzz_link_decoder.cpp" "$src/app/link/protocol.cpp" "$out/roomsense.pb.o" \
  -lprotobuf-nanopb -lz -o "$out/fuzz_link_decoder"
# Seed corpus: real frames, from the unit tests' encoder (a short replay of a synthetic capture).
if [ -x "$build/roomsense_make_capture" ] && [ ! -s "$out/corpus/replay.bin" ]; then
  tmp=$(mktemp -d)
  "$build/roomsense_make_capture" "$tmp/cap" --frames 3 --size 160x120 > /dev/null
  "$build/roomsense" replay "$tmp/cap" --link "$out/corpus/replay.bin" > /dev/null 2>&1 || true
  rm -rf "$tmp"
fi
"$out/fuzz_link_decoder" -max_total_time="$seconds" -max_len=4096 -print_final_stats=1 "$out/corpus" 2>&1 | tail -12
