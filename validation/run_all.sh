#!/usr/bin/env bash
# Runs every validation of the program (minutes, not part of `cargo test`) and keeps each
# report under validation/out/ (not committed). Run from the repository root:
#     bash validation/run_all.sh [STARS]
# STARS is the Monte Carlo ensemble size per scenario (default 48; 24 takes ~5 min on 2 cores).
# About 15-25 minutes in all on an idle 2-core machine at the default size.
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/install-deps
stars="${1:-48}"
mkdir -p validation/out
cargo build --release --locked --examples --bins
run() {
    local name="$1"; shift
    echo "== $name: $*"
    local start=$SECONDS
    "$@" | tee "validation/out/$name.txt"
    echo "== $name: $((SECONDS - start)) s"
}
run paper_analytic cargo run -q --release --locked --example paper_analytic
run montecarlo cargo run -q --release --locked --example montecarlo_validation -- "$stars"
run flyby_grid cargo run -q --release --locked --example flyby_grid
run report cargo run -q --release --locked --example report -- --quick
echo "reports in validation/out/"
