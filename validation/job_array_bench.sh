#!/usr/bin/env bash
# Job arrays (issue 12 item 2): wall time of one fiducial run of STARS stars (default 1e5) as one
# process against the same run as a 2-part array (the two parts at once, 1 thread each, as two
# array tasks on one 2-core machine) plus `erasure merge`, and checks that the merged JSON equals
# the one run's (provenance's command line and the threads shown aside; the HDF5 datasets are
# compared bit for bit in tests/job_arrays.rs).
# Usage: bash validation/job_array_bench.sh [STARS]   (from the repository; builds --release)
set -euo pipefail
stars=${1:-100000}
half=$((stars / 2))
cargo build --release --quiet
erasure=$PWD/target/release/erasure
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
now() { date +%s.%N; }
cd "$dir"

t0=$(now)
"$erasure" run --stars "$stars" --threads 2 --json --out one.h5 > one.json
t1=$(now)
"$erasure" run --stars "$stars" --threads 1 --star-range 0..$half --partial p0.h5 > /dev/null &
a=$!
"$erasure" run --stars "$stars" --threads 1 --star-range $half..$stars --partial p1.h5 > /dev/null &
b=$!
wait $a
t2a=$(now)
wait $b
t2=$(now)
"$erasure" merge p0.h5 p1.h5 --out merged.h5 --json > merged.json
t3=$(now)

strip() { python3 -c 'import json,sys; v=json.load(open(sys.argv[1])); del v["provenance"]["command"]; v.pop("threads"); print(json.dumps(v, sort_keys=True))' "$1"; }
if [ "$(strip one.json)" = "$(strip merged.json)" ]; then same="identical"; else same="DIFFERENT"; fi

awk -v s="$stars" -v one="$(echo "$t1 - $t0" | bc)" -v parts="$(echo "$t2 - $t1" | bc)" \
    -v first="$(echo "$t2a - $t1" | bc)" -v merge="$(echo "$t3 - $t2" | bc)" -v same="$same" 'BEGIN {
  printf "fiducial run, %d stars, hybrid sampler, 2 cores\n", s
  printf "one process (--threads 2):               %8.2f s\n", one
  printf "2-part array (2 x --threads 1 at once):  %8.2f s (first part done after %.2f s)\n", parts, first
  printf "merge:                                   %8.3f s\n", merge
  printf "array + merge / one process:             %8.3f\n", (parts + merge) / one
  printf "merged JSON vs one run (command, threads aside): %s\n", same
}'
