#!/usr/bin/env bash
# Runs every fuzz target in turn for SECONDS each (default 600), one at a time, at the lowest
# priority. Logs go to fuzz/logs/<target>.log, crashes to fuzz/artifacts/<target>/.
# Usage (from the repository root or fuzz/): fuzz/run_all.sh [SECONDS] [TARGET...]
# NO_BUILD=1 skips the build (the binaries in fuzz/target are used as they are). One process
# per target (libFuzzer's default; `-jobs`/`-fork` would spread over more cores).
set -u
cd "$(dirname "$0")"
secs=${1:-600}
shift || true
targets=${*:-obj off stl ply sniff state}
# A nightly toolchain if rustup has one, else stable with RUSTC_BOOTSTRAP (cargo-fuzz needs
# nightly-only flags). `-s none -a`: no sanitizer (the crate has no unsafe code; faster), but
# debug assertions, so integer overflow is a finding.
if rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
  toolchain=+nightly
else
  toolchain=
  export RUSTC_BOOTSTRAP=1
fi
[ "${NO_BUILD:-0}" = 1 ] || nice -n 19 cargo $toolchain fuzz build -s none -a || exit 1
bin=target/x86_64-unknown-linux-gnu/release
mkdir -p logs
for t in $targets; do
  mkdir -p "corpus/$t" "artifacts/$t"
  echo "== $t: $(date -u +%FT%TZ) for ${secs}s"
  nice -n 19 "$bin/$t" "corpus/$t" "seeds/$t" \
    -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="artifacts/$t/" > "logs/$t.log" 2>&1
  echo "== $t exit $?: $(date -u +%FT%TZ)"
  tail -n 12 "logs/$t.log"
done
