#!/usr/bin/env bash
# Nightly-style build benchmark of `graspdb build` (issue #6), with the release binary:
#
#   1. full build: the 12 meshes of ../shared/data/meshes x the 4 SAH preshapes,
#      --longest-side 0.3: wall time, peak RSS (/usr/bin/time -v), store size (du -sh),
#      per-stage times (from the build metadata, `graspdb list --json` .build.stages);
#   2. the no-change rebuild of that store (target < 1 s);
#   3. a fresh store built with 3 preshapes, then the 4th added (versus the full build).
#
# Usage (from the repository root):
#   cargo build --release --bin graspdb
#   bench/nightly_build.sh [OUT_DIR] 2>&1 | tee /tmp/nightly.log
# Environment: BIN (default $CARGO_TARGET_DIR/release/graspdb or target/release/graspdb),
# MESHES (default ../shared/data/meshes), SAMPLES (default: the build's default, 1000),
# JOBS (default: all cores).
set -euo pipefail

here="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${BIN:-${CARGO_TARGET_DIR:-$here/target}/release/graspdb}"
MESHES="${MESHES:-$here/../shared/data/meshes}"
HAND="$here/data/hands/sah.toml"
OUT="${1:-/tmp/graspdb-nightly}"
extra=()
[[ -n "${SAMPLES:-}" ]] && extra+=(--samples "$SAMPLES")
[[ -n "${JOBS:-}" ]] && extra+=(--jobs "$JOBS")

[[ -x "$BIN" ]] || { echo "no release binary at $BIN (cargo build --release --bin graspdb)" >&2; exit 1; }
[[ -d "$MESHES" ]] || { echo "no meshes at $MESHES" >&2; exit 1; }
[[ -x /usr/bin/time ]] || { echo "/usr/bin/time missing (apt-get install time)" >&2; exit 1; }
nmesh=$(find "$MESHES" -maxdepth 1 -type f \( -iname '*.obj' -o -iname '*.off' -o -iname '*.ply' -o -iname '*.stl' \) | wc -l)

rm -rf "$OUT"
mkdir -p "$OUT"
echo "# graspdb nightly build benchmark, $(date -u '+%Y-%m-%d %H:%M UTC')"
echo "# binary $BIN ($("$BIN" --version)), $nmesh meshes in $MESHES, nproc $(nproc)"
echo "# load before: $(uptime)"

# run LABEL TIMEFILE -- ARGS...: runs the binary under /usr/bin/time -v, prints its summary.
run() {
    local label="$1" tf="$2"
    shift 2
    echo
    echo "## $label: graspdb $*"
    echo "# load: $(uptime | sed 's/.*load average: //')"
    local rc=0
    /usr/bin/time -v -o "$tf" "$BIN" "$@" || rc=$?
    echo "# exit status $rc"
    grep -E 'Elapsed \(wall clock\)|Maximum resident set size|User time|System time|Percent of CPU' "$tf" | sed 's/^\s*/#   /'
}

stages() {
    "$BIN" list --store "$1" --json | jq -r '
        "# build metadata: wall \(.build.wall_seconds | . * 100 | round / 100) s, units built \(.build.units_built), skipped \(.build.units_skipped)",
        "# objects \(.objects | length), grasps \([.objects[].grasps] | add), stable \([.objects[].stable] | add), failed \(.failed | length)",
        (.build.stages[] | "#   stage \(.stage): \(.seconds | . * 1000 | round / 1000) s thread time, \(.items) items"),
        (.failed[] | "#   FAILED \(.file): \(.reason)")'
}

full="$OUT/full"
run "full build, $nmesh meshes x 4 preshapes" "$OUT/time-full.txt" \
    build --store "$full" --objects "$MESHES" --hand "$HAND" --longest-side 0.3 "${extra[@]}"
stages "$full"
echo "# store size: $(du -sh "$full" | cut -f1) ($(du -sk "$full" | cut -f1) KiB)"
g=$("$BIN" list --store "$full" --json | jq -r .generation)
echo "# current generation only (gen-$g): $(du -sh "$full/gen-$g" | cut -f1)"

run "no-change rebuild" "$OUT/time-nochange.txt" \
    build --store "$full" --objects "$MESHES" --longest-side 0.3 "${extra[@]}"
stages "$full"

three="$OUT/three"
run "3 preshapes (paper_closed, paper_open, cylindrical)" "$OUT/time-three.txt" \
    build --store "$three" --objects "$MESHES" --hand "$HAND" --longest-side 0.3 \
    --preshape paper_closed --preshape paper_open --preshape cylindrical "${extra[@]}"
stages "$three"
run "add the 4th preshape (wide_open) to the 3-preshape store" "$OUT/time-add.txt" \
    build --store "$three" --objects "$MESHES" --hand "$HAND" --longest-side 0.3 "${extra[@]}"
stages "$three"

echo
echo "# load after: $(uptime)"
