#!/usr/bin/env bash
# The hostile-user probes (docs/reliability.md), each run against the release binary in a
# scratch directory, printed as a Markdown table: the probe, the exit status, the first lines of
# what erasure said (stderr, else stdout), and whether the directory was left as it was (name,
# size, mode and checksum of every file; "n/a" where the probe's point is to write a file).
# Each probe is also a regression test in cli/tests/cli/faults.rs or tests/physics/scenario_errors.rs; this script
# is the table of the closing note, reproducible. The full-disk probe mounts a 1 MiB tmpfs and
# needs root (skipped with a word otherwise). Usage: bash validation/fault_probes.sh
# (from the repository; builds --release; about a minute).
set -uo pipefail
cargo build --release --locked --quiet
erasure=${CARGO_TARGET_DIR:-$PWD/target}/release/erasure
root=$(mktemp -d)
log=$(mktemp -d)
trap 'umount "$root/full" "$root/small" "$root/rofs" 2>/dev/null; rm -rf "$root" "$log"' EXIT
cd "$root" || exit 1
cp "$OLDPWD/scenarios/fiducial.toml" s.toml

state() { find . -path ./full -prune -o -path ./small -prune -o -path ./rofs -prune -o -type f -printf '%p %s %m\n' -o -type l -printf '%p -> %l\n' -o -type p -printf '%p fifo\n' | sort; find . -path ./full -prune -o -path ./small -prune -o -path ./rofs -prune -o -type f -print0 | sort -z | xargs -0 -r md5sum; }
# probe "description" "expect_unchanged(yes/no)" command...
probe() {
    local what=$1 keep=$2; shift 2
    local before after out rc
    before=$(state)
    out=$(timeout 120 "$@" 2>"$log/err" >"$log/out"; echo "rc=$?")
    rc=${out##*rc=}
    after=$(state)
    local said
    said=$(head -c 4000 "$log/err" | head -3 | sed 's/^ *//' | paste -sd' ')
    if [ -z "$said" ]; then said=$(head -c 2000 "$log/out" | head -1); fi
    said=$(printf '%s' "$said" | cut -c1-260 | sed 's/|/\\|/g')
    local same="yes"
    if [ "$before" != "$after" ]; then same="no"; fi
    if [ "$keep" = "n/a" ]; then same="n/a"; fi
    if [ "$rc" = 124 ]; then said="(still running after 120 s: killed) $said"; fi
    printf '| %s | %s | %s | %s |\n' "$what" "$rc" "$said" "$same"
}
E=$erasure
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| probe | exit | what erasure said (first lines, cut at 260 characters) | directory unchanged |"
echo "|---|---|---|---|"
probe '`run s.toml --out s.toml` (input as output)' yes $E run s.toml --out s.toml
probe '`flyby-grid s.toml --out s.toml`' yes $E flyby-grid s.toml --out s.toml
probe '`run --out /dev/null`' yes $E run --stars 10 --out /dev/null
mkfifo fifo
probe '`run --out fifo` (a FIFO)' yes $E run --stars 10 --out fifo
mkdir adir
probe '`run --out adir` (a directory)' yes $E run --stars 10 --out adir
ln -s missing/x.h5 dangling
probe '`run --out dangling` (dangling symlink)' yes $E run --stars 10 --out dangling
printf 'old' > target.h5; chmod 600 target.h5; ln -s target.h5 link.h5
probe '`run --out link.h5 --force` (symlink to a mode-600 file): written through' n/a $E run --stars 10 --out link.h5 --force
echo "|  | | afterwards: \`$(ls -l target.h5 | cut -c1-10) target.h5\`, \`link.h5\` $( [ -L link.h5 ] && echo 'still a symlink' || echo 'REPLACED') | |"
rm -f target.h5 link.h5
probe '`flyby-grid --json` without `--out` (no file asked for)' yes $E flyby-grid "$OLDPWD/validation/flyby_grid_reduced.toml" --json
if [ "$(id -u)" = 0 ] && mkdir full && mount -t tmpfs -o size=1m tmpfs full 2>/dev/null; then
    dd if=/dev/zero of=full/fill bs=64k 2>/dev/null
    probe '`run --out full/r.h5` on a 100% full tmpfs' yes $E run --stars 10 --out full/r.h5
    ls full | grep -v '^fill$' | sed 's/^/|  | | left on the full disk: /; s/$/ | |/'
    umount full; rmdir full
else
    echo "| full disk | - | skipped: mounting a tmpfs needs root | - |"
fi
probe '`--set subhaloes.einasto_alpha=0.01` (analytic --json)' yes $E analytic --set subhaloes.einasto_alpha=0.01 --json
probe '`--set subhaloes.mass_max_msun=1e300`' yes $E run --stars 10 --set subhaloes.mass_max_msun=1e300
probe '`--set subhaloes.mass_function_slope=1e6`' yes $E run --stars 10 --set subhaloes.mass_function_slope=1e6
probe '`--set subhaloes.scale_radius_factor=1e-300`' yes $E run --stars 10 --set subhaloes.scale_radius_factor=1e-300
probe '`run --stars 1000000000000000`' yes $E run --stars 1000000000000000
probe '`--set ensemble.duration_gyr=1e9`' yes $E run --set ensemble.duration_gyr=1e9
probe '`--set ensemble.output_interval_myr=1e-9`' yes $E run --set ensemble.output_interval_myr=1e-9
probe '`--set ensemble.steps_per_libration=18446744073709551615`' yes $E run --set ensemble.steps_per_libration=18446744073709551615
probe 'flyby-grid of 1e20 orbits (`grid_masses = grid_impact_parameters = grid_speeds = 1e5`, 1e5 slow angles)' yes $E flyby-grid --set flyby.grid_masses=100000 --set flyby.grid_impact_parameters=100000 --set flyby.grid_speeds=100000 --set flyby.grid_slow_angles=100000
probe '`--set subhaloes.velocity_dispersion_km_s=1e-300`' yes $E run --stars 10 --set subhaloes.velocity_dispersion_km_s=1e-300
probe '`--set subhaloes.mass_min_msun=5e-324`' yes $E run --stars 10 --set subhaloes.mass_min_msun=5e-324
probe '`analytic /dev/zero`' yes $E analytic /dev/zero
probe '`run --threads 10000`' yes $E run --stars 10 --threads 10000
probe '`analytic > /dev/full`' yes sh -c "$E analytic > /dev/full"
probe '`analytic >&-` (stdout closed)' yes sh -c "$E analytic >&-"
probe '`analytic \| head -1` (closed pipe: quiet)' yes sh -c "$E analytic | head -1 >/dev/null"
printf 'x' > .r.h5.erasure-tmp-999999
probe 'a stale `.r.h5.erasure-tmp-999999` (dead PID) beside `--out r.h5`' n/a $E run --stars 10 --out r.h5
echo "|  | | afterwards: stale file $( [ -e .r.h5.erasure-tmp-999999 ] && echo 'kept (reported, not deleted)' || echo 'gone') | |"
rm -f r.h5 .r.h5.erasure-tmp-999999
python3 -c "print('[ensemble]\nstars = \"' + 'x'*50_000_000 + '\"')" > big.toml
probe 'a 50 MB scenario file (`stars = "xxx..."`)' yes $E run big.toml
python3 -c "print('[ensemble]\nstars = \"' + 'x'*3_000_000 + '\"')" > big.toml
probe 'a 3 MB bad value (`stars = "xxx..."`): echo cut' yes $E run big.toml
rm -f big.toml
printf '[ensemble]\nstars = 2.5\n' > f.toml
probe '`stars = 2.5`' yes $E run f.toml
printf '[flyby]\nslow_angles = -3\n' > f.toml
probe '`slow_angles = -3` (flyby)' yes $E flyby f.toml
printf '[resonance]\nn_phi = 9223372036854775807\n' > f.toml
probe '`n_phi = 9223372036854775807`' yes $E analytic f.toml
printf '[[galaxy]]\ncircular_velocity_km_s = 230\n' > f.toml
probe '`[[galaxy]]`' yes $E analytic f.toml
rm -f f.toml
# ---- outputs: one overwrite policy, checked before the computation ----
$E run --stars 10 --out r.h5 >/dev/null 2>&1
$E run --stars 10 --star-range 0..10 --partial p.h5 >/dev/null 2>&1
probe '`run --out r.h5` (r.h5 exists, no `--force`)' yes $E run --stars 10 --out r.h5
probe '`merge p.h5 --out r.h5` (r.h5 exists)' yes $E merge p.h5 --out r.h5
probe '`scan --out r.h5` (r.h5 exists)' yes $E scan --set ensemble.stars=5 --vary seed=1,2 --out r.h5
probe '`flyby-grid --out r.h5` (r.h5 exists)' yes $E flyby-grid "$OLDPWD/validation/flyby_grid_reduced.toml" --out r.h5
probe '`kick-response --out r.h5` (r.h5 exists)' yes $E kick-response --out r.h5
probe '`run --checkpoint r.h5` (r.h5 exists, not a checkpoint)' yes $E run --stars 10 --checkpoint r.h5 --checkpoint-every-gyr 1
probe '`run --out p.h5 --force` (p.h5 is a part)' yes $E run --stars 10 --out p.h5 --force
probe '`flyby-grid --out s.toml --force` (a scenario, not the one read)' yes $E flyby-grid "$OLDPWD/validation/flyby_grid_reduced.toml" --out s.toml --force
probe '`run --out r.h5 --force` (asked: replaced)' n/a $E run --stars 10 --out r.h5 --force
mkdir figs; printf 'mine' > figs/fig_orbits.png
probe '`figures --quick --out figs` (holds fig_orbits.png)' yes $E figures --quick --out figs
ln -s missing/figs dangling_dir
probe '`figures --quick --out dangling_dir` (dangling symlink)' yes $E figures --quick --out dangling_dir
if [ "$(id -u)" = 0 ] && mkdir rofs && mount -t tmpfs -o ro,size=1m tmpfs rofs 2>/dev/null; then
    probe '`figures --quick --out rofs/figs` (read-only mount)' yes $E figures --quick --out rofs/figs
    umount rofs
else
    echo "| figures on a read-only mount | - | skipped: mounting a tmpfs needs root | - |"
fi
rmdir rofs 2>/dev/null
ln -s loop_b loop_a; ln -s loop_a loop_b; ln -s fifo to_fifo
probe '`run --out loop_a` (symlink loop)' yes $E run --stars 10 --out loop_a
probe '`run --out to_fifo` (symlink to a FIFO)' yes $E run --stars 10 --out to_fifo
probe '`run --out /dev/stdout \| cat` (a pipe through /proc)' yes bash -o pipefail -c "$E run --stars 10 --out /dev/stdout | cat >/dev/null"
probe '`run --out /sys/kernel/foo` (sysfs)' yes $E run --stars 10 --out /sys/kernel/foo
rm -f loop_a loop_b to_fifo
# ---- resource limits ----
printf 'old' > old.h5
probe '`ulimit -f 10; run --out old.h5 --force`' yes sh -c "ulimit -f 10; exec $E run --stars 10 --out old.h5 --force"
probe '`ulimit -v 120000; run --stars 300000 ... --checkpoint c.h5`' yes sh -c "ulimit -v 120000; exec $E run --stars 300000 --set ensemble.duration_gyr=0.1 --threads 1 --checkpoint c.h5 --checkpoint-every-gyr 1"
probe '`ulimit -v 40000;` the same' yes sh -c "ulimit -v 40000; exec $E run --stars 300000 --set ensemble.duration_gyr=0.1 --threads 1 --checkpoint c.h5 --checkpoint-every-gyr 1"
# ---- resume and merge ----
probe '`resume missing.h5`' yes $E resume missing.h5
probe '`resume s.toml` (not HDF5)' yes $E resume s.toml
probe '`merge s.toml --out m.h5` (not HDF5)' yes $E merge s.toml --out m.h5
probe '`resume r.h5` (a run file)' yes $E resume r.h5
ck="--stars 20000 --set ensemble.duration_gyr=2 --checkpoint ck.h5 --checkpoint-every-gyr 0.25"
$E run $ck >/dev/null 2>&1 & run_pid=$!
for _ in $(seq 600); do [ -f ck.h5 ] && break; sleep 0.05; done
kill -KILL $run_pid 2>/dev/null; wait $run_pid 2>/dev/null
$E resume ck.h5 --json >"$log/resumed.json" 2>"$log/first" & first=$!
for _ in $(seq 600); do grep -q 'checkpointed run' "$log/first" 2>/dev/null && break; sleep 0.05; done
kill -STOP $first
probe '`resume ck.h5` while another resume of it runs' yes $E resume ck.h5
kill -CONT $first; wait $first
echo "|  | | afterwards: the first resume exited $? and printed $(grep -c '"provenance"' "$log/resumed.json") JSON object (\`resume --json\`) | |"
if [ "$(id -u)" = 0 ] && mkdir small && mount -t tmpfs -o size=6m tmpfs small 2>/dev/null; then
    (cd small && $E run $ck >/dev/null 2>&1)
    probe "\`resume small/ck.h5\` on the disk its run filled ($(du -k small/ck.h5 | cut -f1) kB checkpoint)" yes $E resume small/ck.h5
    echo "|  | | the refusal: $(grep -o 'error: .*' "$log/err" | head -1 | cut -c1-240 | sed 's/|/\\|/g') | |"
    umount small
else
    echo "| resume on a full disk | - | skipped: mounting a tmpfs needs root | - |"
fi
rmdir small 2>/dev/null
rm -f r.h5 p.h5 old.h5 ck.h5
# ---- scenario values (fixed on other branches) ----
probe '`analytic --set subhaloes.einasto_alpha=4000`' yes $E analytic --set subhaloes.einasto_alpha=4000
probe '`ferrers-fit --set bar.ferrers_semi_major_axis_kpc=1e-300`' yes $E ferrers-fit --set bar.ferrers_semi_major_axis_kpc=1e-300
probe '`run --set bar.strength=1e-320`' yes $E run --set bar.strength=1e-320
probe '`run --set ensemble.duration_gyr=1e-320`' yes $E run --set ensemble.duration_gyr=1e-320
printf '[bar]\nscale_length_kpc = 2.0\n' > bar.toml
probe "\`analytic bar.toml --set 'bar={strength=0.03}'\` (file sets [bar] scale_length_kpc)" yes $E analytic bar.toml --set 'bar={strength=0.03}'
rm -f bar.toml
probe '`run --seed 5 --set subhaloes.density_scale=-1`' yes $E run --seed 5 --set subhaloes.density_scale=-1
probe '`run --stars 1`' yes $E run --stars 1
probe '`run --set nosuch.key=1`' yes $E run --set nosuch.key=1
probe '`run --set bar.strength=1979-05-27`' yes $E run --set bar.strength=1979-05-27
long=$(printf 'a%.0s' $(seq 1 250)).h5
probe "a creatable 253-character \`--out\`" n/a $E run --stars 10 --out "$long"
echo "|  | | afterwards: $( [ -f "$long" ] && echo 'the 253-character file exists' || echo 'NO FILE') | |"
echo
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
