#!/usr/bin/env bash
# Scale benchmark (issue 9, benchmarks): wall time and peak memory of the fiducial CDM ensemble
# (8 Gyr, hybrid sampler, the default) at 1e4, 1e5 and 1e6 stars on 2 cores, and the peak memory
# of the 1e4-star run at two durations (8 and 32 Gyr), to show that memory is flat in stars and in
# duration (the streaming reduction of src/montecarlo/accumulate.rs). Each run is
#   erasure run --stars N --threads 2 --out DIR/run_N.h5
# timed by /usr/bin/time (wall clock, "Maximum resident set size"). Wall time is also given per
# star relative to the 1e4-star run of the same invocation (1.00 = linear in stars), because the
# machine may be shared: the load average before and after is printed.
# Usage: bash validation/scale_bench.sh [MAX_STARS]   (from the repository; builds --release;
# default MAX_STARS 1000000, which takes ~10 min on an idle 2-core machine)
set -euo pipefail
max_stars=${1:-1000000}
cargo build --release --quiet
erasure=$PWD/target/release/erasure
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

# one run: prints "wall_s peak_kib escaped_fraction_at_end"
run() {
    local stars=$1 duration=$2
    local name="$dir/run_${stars}_${duration}"
    /usr/bin/time -f "%e %M" -o "$name.time" \
        "$erasure" run --stars "$stars" --threads 2 --set "ensemble.duration_gyr=$duration" \
        --json --out "$name.h5" > "$name.json"
    local escaped
    escaped=$(python3 -c 'import json,sys; v=json.load(open(sys.argv[1])); print(v["escaped_fraction"][-1])' "$name.json")
    echo "$(cat "$name.time") $escaped"
}

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "fiducial CDM, hybrid sampler (weak_kick_limit 0.02), --threads 2"
printf "%10s %9s %10s %16s %14s %18s\n" "stars" "duration" "wall [s]" "wall/star [ms]" "per star / 1e4" "peak RSS [MiB]"
reference=""
for spec in "10000 8" "10000 32" "100000 8" "1000000 8"; do
    set -- $spec
    stars=$1 duration=$2
    if [ "$stars" -gt "$max_stars" ]; then
        continue
    fi
    read -r wall kib escaped < <(run "$stars" "$duration")
    per_star=$(echo "$wall / $stars * 1000" | bc -l)
    if [ "$stars" = 10000 ] && [ "$duration" = 8 ]; then
        reference=$per_star
    fi
    # the 32-Gyr run does 4x the work per star: compare it per star-8-Gyr
    relative=$(echo "$per_star / ($duration / 8) / $reference" | bc -l)
    printf "%10d %7s Gyr %10.1f %16.3f %14.2f %18.1f   (escaped fraction at the end %s)\n" \
        "$stars" "$duration" "$wall" "$per_star" "$relative" "$(echo "$kib / 1024" | bc -l)" "$escaped"
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "(per star / 1e4: wall time per star and per 8 Gyr of duration over that of the 1e4-star 8-Gyr run)"
