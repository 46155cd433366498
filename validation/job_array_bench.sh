#!/usr/bin/env bash
# Job arrays: wall time of one fiducial run of STARS stars (default 1e5) as one
# process against the same run as a 2-part array (the two parts at once, 1 thread each, as two
# array tasks on one 2-core machine) plus `erasure merge`, and checks that the merged JSON equals
# the one run's (provenance's command line and the threads shown aside; the HDF5 datasets are
# compared bit for bit in cli/tests/cli/job_arrays.rs).
# With --mpi (Open MPI's mpirun on the PATH; builds with --features mpi, whose binary runs as the
# default build's without mpirun) it also times the run under `mpirun -n 1` (--threads 2, not
# bound to one core) and `mpirun -n 2` (--threads 1 a rank), the overhead of MPI sharding, and
# compares their JSON with the one run's in the same way.
# Usage: bash validation/job_array_bench.sh [STARS] [--mpi]   (from the repository; builds --release)
set -euo pipefail
stars=${1:-100000}
mpi=${2:-}
half=$((stars / 2))
if [ "$mpi" = "--mpi" ]; then
    bash .ci/install-deps --mpi
    cargo build --release --quiet --features erasure-cli/mpi
    mpirun=(mpirun)
    if [ "$(id -u)" = 0 ]; then mpirun+=(--allow-run-as-root); fi
elif [ -n "$mpi" ]; then
    echo "usage: bash validation/job_array_bench.sh [STARS] [--mpi]" >&2
    exit 2
else
    cargo build --release --quiet
fi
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
if [ -n "$mpi" ]; then
    "${mpirun[@]}" -n 1 --bind-to none "$erasure" run --stars "$stars" --threads 2 --json > k1.json
    t4=$(now)
    "${mpirun[@]}" -n 2 "$erasure" run --stars "$stars" --threads 1 --json > k2.json
    t5=$(now)
fi

strip() { python3 -c 'import json,sys; v=json.load(open(sys.argv[1])); del v["provenance"]["command"]; v.pop("threads"); print(json.dumps(v, sort_keys=True))' "$1"; }
same_as_one() { if [ "$(strip one.json)" = "$(strip "$1")" ]; then echo identical; else echo DIFFERENT; fi; }
same=$(same_as_one merged.json)

awk -v s="$stars" -v one="$(echo "$t1 - $t0" | bc)" -v parts="$(echo "$t2 - $t1" | bc)" \
    -v first="$(echo "$t2a - $t1" | bc)" -v merge="$(echo "$t3 - $t2" | bc)" -v same="$same" 'BEGIN {
  printf "fiducial run, %d stars, hybrid sampler, 2 cores\n", s
  printf "one process (--threads 2):               %8.2f s\n", one
  printf "2-part array (2 x --threads 1 at once):  %8.2f s (first part done after %.2f s)\n", parts, first
  printf "merge:                                   %8.3f s\n", merge
  printf "array + merge / one process:             %8.3f\n", (parts + merge) / one
  printf "merged JSON vs one run (command, threads aside): %s\n", same
}'
if [ -n "$mpi" ]; then
    awk -v one="$(echo "$t1 - $t0" | bc)" -v k1="$(echo "$t4 - $t3" | bc)" \
        -v k2="$(echo "$t5 - $t4" | bc)" -v same1="$(same_as_one k1.json)" \
        -v same2="$(same_as_one k2.json)" 'BEGIN {
  printf "mpirun -n 1 (--threads 2):               %8.2f s\n", k1
  printf "mpirun -n 2 (--threads 1 a rank):        %8.2f s\n", k2
  printf "1 rank / one process:                    %8.3f\n", k1 / one
  printf "2 ranks / one process:                   %8.3f\n", k2 / one
  printf "JSON of 1 rank, 2 ranks vs one run (command, threads aside): %s, %s\n", same1, same2
}'
fi
