#!/usr/bin/env bash
# Runs every fuzz target for RUNS executions (default 10^6) from the committed seeds, one after another,
# and prints libFuzzer's final line for each. Needs cargo-fuzz and a nightly toolchain:
#   cargo install cargo-fuzz; bash tests/fuzz/run.sh [RUNS] [TARGET...]
# Crashes land in tests/fuzz/artifacts/TARGET/; the growing corpus in tests/fuzz/corpus/ (not committed).
set -euo pipefail
cd "$(dirname "$0")/../.."
runs="${1:-1000000}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(config spectrum scene aperture input_image gltf)
for t in "${targets[@]}"; do
    mkdir -p "tests/fuzz/corpus/$t"
    cp -n tests/fuzz/seeds/"$t"/* "tests/fuzz/corpus/$t/" 2>/dev/null || true
    echo "== $t: $runs runs"
    cargo +nightly fuzz run --fuzz-dir tests/fuzz -O "$t" "tests/fuzz/corpus/$t" -- \
        -runs="$runs" -max_len=16384 -rss_limit_mb=4096 -timeout=20 -print_final_stats=1 2>&1 |
        grep -E "^(Done|stat::number_of_executed_units|stat::peak_rss_mb|==[0-9]+== ERROR|SUMMARY|artifact_prefix|Test unit written)" || true
done
