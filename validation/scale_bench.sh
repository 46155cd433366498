#!/usr/bin/env bash
# Scale benchmark (benchmarks): wall time and peak memory of the fiducial CDM ensemble
# (8 Gyr, hybrid sampler, the default) at 1e4, 1e5, 5e5 and 1e6 stars on 2 cores (a size the
# scenario's work limit refuses is printed as refused and the script goes on; the hybrid is counted
# by its own strong encounters and weak draws, so 1e6 fiducial stars are allowed), and the peak memory
# of the 1e4-star run at two durations (8 and 32 Gyr), to show that memory is flat in stars and in
# duration (the streaming reduction of src/montecarlo/accumulate.rs). The default output interval
# (250 Myr) gives 32 output times at 8 Gyr and 128 at 32 Gyr, and the accumulators grow with the
# output times (~2.2 KiB per time and mass bin, one per live rayon fold), so the 32-Gyr run is
# also made with 1000-Myr outputs (32 times): that one shows the duration alone. Each run is
#   erasure run --stars N --threads 2 [--set ensemble.duration_gyr=D ...] --json --out DIR/run.h5
# timed by /usr/bin/time (wall clock, "Maximum resident set size"). Wall time is also given per
# star relative to the 1e4-star run of the same invocation (1.00 = linear in stars), because the
# machine may be shared: the load average before and after is printed.
# Usage: bash validation/scale_bench.sh [MAX_STARS]   (from the repository; builds --release;
# default MAX_STARS 1000000; the 5e5-star run takes ~5 min on an idle 2-core machine)
set -euo pipefail
max_stars=${1:-1000000}
cargo build --release --quiet
erasure=$PWD/target/release/erasure
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

# one run: prints "wall_s peak_kib escaped_fraction_at_end"
run() {
    local stars=$1 duration=$2 interval=$3
    local name="$dir/run_${stars}_${duration}_${interval}"
    if ! /usr/bin/time -f "%e %M" -o "$name.time" \
        "$erasure" run --stars "$stars" --threads 2 --set "ensemble.duration_gyr=$duration" \
        --set "ensemble.output_interval_myr=$interval" --json --out "$name.h5" \
        > "$name.json" 2> "$name.err"; then
        echo "refused $(grep -o 'allowed: .*' "$name.err" | head -1)"
        return
    fi
    local escaped
    escaped=$(python3 -c 'import json,sys; v=json.load(open(sys.argv[1])); print(v["escaped_fraction"][-1])' "$name.json")
    echo "$(cat "$name.time") $escaped"
}

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "fiducial CDM, hybrid sampler (weak_kick_limit 0.02), --threads 2"
printf "%10s %9s %10s %10s %16s %14s %18s\n" "stars" "duration" "outputs" "wall [s]" "wall/star [ms]" "per star / 1e4" "peak RSS [MiB]"
reference=""
for spec in "10000 8 250" "10000 32 250" "10000 32 1000" "100000 8 250" "500000 8 250" \
    "1000000 8 250"; do
    set -- $spec
    stars=$1 duration=$2 interval=$3
    if [ "$stars" -gt "$max_stars" ]; then
        continue
    fi
    line=$(run "$stars" "$duration" "$interval")
    if [ "${line%% *}" = refused ]; then
        printf "%10d %5s Gyr   refused by erasure's work limit: %s\n" "$stars" "$duration" "${line#refused }"
        continue
    fi
    read -r wall kib escaped <<< "$line"
    per_star=$(echo "$wall / $stars * 1000" | bc -l)
    if [ "$stars" = 10000 ] && [ "$duration" = 8 ]; then
        reference=$per_star
    fi
    # the 32-Gyr run does 4x the work per star: compare it per star-8-Gyr
    relative=$(echo "$per_star / ($duration / 8) / $reference" | bc -l)
    outputs=$(echo "$duration * 1000 / $interval" | bc)
    printf "%10d %5s Gyr %10d %10.1f %16.3f %14.2f %18.1f   (escaped fraction at the end %s)\n" \
        "$stars" "$duration" "$outputs" "$wall" "$per_star" "$relative" "$(echo "$kib / 1024" | bc -l)" "$escaped"
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "(per star / 1e4: wall time per star and per 8 Gyr of duration over that of the 1e4-star 8-Gyr run)"
