#!/usr/bin/env bash
# Measures the shipped response tables and the direct estimates they are tested against
# (tests/physics/table_agreement.rs), into validation/out/kick_tables/; with --ship, copies
# them over data/ afterwards. Run from the repository root:
#     bash validation/kick_tables.sh [--ship]
# Each table is `erasure kick-response SCENARIO --set kick_response.samples=S --json` (its cells
# refined by share and looseness, its fold into D_II printed in the JSON's `fold`), each direct
# estimate `erasure kick-response SCENARIO --set kick_response.samples=S --direct N --json` (the
# same scenario, so the test can check that the two share it): S = 128, N = 200000 for the
# analytic bar; S = 32, N = 60000 for the Ferrers bar (a Ferrers flyby costs ~4.5 times an
# analytic one); S = 32 and no direct estimate for the printed bar. The analytic bar's pair took
# 36 minutes on 2 shared cores (table 1855 s, direct 293 s); the Ferrers table should take about
# as long as the analytic one.
set -euo pipefail
cd "$(dirname "$0")/.."
ship=false
for arg in "$@"; do
    case "$arg" in
        --ship) ship=true ;;
        *) echo "kick_tables.sh: unknown option $arg (only --ship)" >&2; exit 2 ;;
    esac
done
bash .ci/install-deps
cargo build --release --locked
out=validation/out/kick_tables
mkdir -p "$out"
measure() {
    local name="$1"; shift
    echo "== $name: erasure $*"
    local start=$SECONDS
    ./target/release/erasure "$@" > "$out/$name.json"
    echo "== $name: $((SECONDS - start)) s"
}
for host in analytic ferrers as_printed; do
    case "$host" in
        analytic) scenario=(); samples=128; direct=200000 ;;
        ferrers) scenario=(scenarios/ferrers_bar.toml); samples=32; direct=60000 ;;
        as_printed) scenario=(scenarios/as_printed_bar.toml); samples=32; direct=0 ;;
    esac
    set_samples=(--set "kick_response.samples=$samples")
    measure "kick_response_$host" kick-response "${scenario[@]}" "${set_samples[@]}" --json
    if [ "$direct" -gt 0 ]; then
        measure "direct_calibration_$host" kick-response "${scenario[@]}" "${set_samples[@]}" \
            --direct "$direct" --json
    fi
done
python3 - "$out" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
for host in ["analytic", "ferrers", "as_printed"]:
    t = json.loads((out / f"kick_response_{host}.json").read_text())
    d = out / f"direct_calibration_{host}.json"
    d = json.loads(d.read_text()) if d.exists() else None
    for frame in ["inertial", "galactic_centre"]:
        f = t["fold"][frame]
        line = (f"{host:10s} {frame:15s} table {f['d_calibrated_kpc2_km2_s2_per_gyr']:.3f} +- "
                f"{f['d_calibrated_error_kpc2_km2_s2_per_gyr']:.3f}")
        if d:
            x = d[frame]["d_calibrated_kpc2_km2_s2_per_gyr"]
            s = (x["error"] ** 2 + f["d_calibrated_error_kpc2_km2_s2_per_gyr"] ** 2) ** 0.5
            line += (f"  direct {x['value']:.3f} +- {x['error']:.3f}  "
                     f"({(f['d_calibrated_kpc2_km2_s2_per_gyr'] - x['value']) / s:+.2f} sigma)")
        print(line + " kpc^2 km^2 s^-2 Gyr^-1")
PY
if $ship; then
    cp "$out"/kick_response_*.json "$out"/direct_calibration_*.json data/
    echo "copied to data/"
fi
