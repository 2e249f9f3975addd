#!/usr/bin/env bash
# Runs each fuzz target (built by `cmake --preset fuzz && cmake --build
# --preset fuzz`) for SECONDS (default 10) and fails if any finds a crash.
# Usage: tests/fuzz/run.sh [SECONDS] [TARGET...]   (targets: lammps_data campaign checkpoint)
#
# Seeds: tests/data/*.data for the data reader, campaigns/*.yaml and
# tests/bad_campaigns/*.yaml for the campaign loader, a small checkpoint the
# checkpoint target writes itself. Every input in tests/fuzz/regressions/TARGET/
# (the crashes found so far) runs first. What the fuzzer learns is kept in
# build/fuzz/corpus/TARGET, so later runs start from it. A crash leaves its
# input in build/fuzz/crashes/; once fixed, copy it into
# tests/fuzz/regressions/TARGET/ (the unit tests replay those too).
#
# The mutations follow a fixed random seed (GP_FUZZ_SEED, default 1), and the
# seed inputs are the same bytes on every machine (the checkpoint seed stores
# no times, user or path), so a run from the same corpus tries the same inputs
# in the same order: a short run in CI tries a prefix of what a longer run
# from a fresh corpus tried here, and fails the same way again, not by chance. GP_FUZZ_SEED=0 draws a
# new seed each run (libFuzzer's default), which a long run wants.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-10}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(lammps_data campaign checkpoint)
bin=build/fuzz/tests/fuzz
mkdir -p build/fuzz/crashes

status=0
for t in "${targets[@]}"; do
  corpus=build/fuzz/corpus/$t
  mkdir -p "$corpus"
  case $t in
    lammps_data) cp -n tests/data/*.data "$corpus"/ ;;
    campaign) cp -n campaigns/*.yaml tests/bad_campaigns/*.yaml "$corpus"/ ;;
    checkpoint) [ -e "$corpus/seed.h5" ] || GP_FUZZ_WRITE_SEED="$corpus/seed.h5" "$bin/fuzz_checkpoint" ;;
    *) echo "run.sh: unknown target $t" >&2; exit 2 ;;
  esac
  leaks=1
  [ "$t" = checkpoint ] && leaks=0  # HDF5 leaks on damaged files (tests/fuzz/fuzz_checkpoint.cpp)
  echo "fuzz_$t: ${seconds} s"
  # -timeout 10: an input that takes 10 s is a hang; -rss_limit_mb 2048: one
  # that takes 2 GB is a memory blow-up (the readers need a few MB).
  if ! ASAN_OPTIONS="detect_leaks=$leaks${ASAN_OPTIONS:+:$ASAN_OPTIONS}" "$bin/fuzz_$t" -seed="${GP_FUZZ_SEED:-1}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -detect_leaks=$leaks -print_final_stats=1 \
      -artifact_prefix="build/fuzz/crashes/$t-" "$corpus" "tests/fuzz/regressions/$t" \
      >"build/fuzz/$t.log" 2>&1; then
    echo "fuzz_$t FAILED (log: build/fuzz/$t.log; input in build/fuzz/crashes/):" >&2
    grep -E "ERROR|SUMMARY|threw|Test unit written" "build/fuzz/$t.log" | head -20 >&2 || true
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "build/fuzz/$t.log" | tail -2
  fi
done
exit $status
