#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 600), one after another, growing fuzz/corpus/<target> from the
# committed fuzz/seeds/<target>. Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
# A crash leaves its input in fuzz/artifacts/<target>/ and stops that target; the script exits non-zero.
set -u
cd "$(dirname "$0")/.."
seconds="${1:-600}"
status=0
for target in episode_file sweep_toml robot_toml segment_header mcap_recover; do
  mkdir -p "fuzz/corpus/$target"
  echo "== $target: ${seconds} s"
  cargo +nightly fuzz run -O "$target" "fuzz/corpus/$target" "fuzz/seeds/$target" -- \
    -max_total_time="$seconds" -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 || status=1
done
exit "$status"
