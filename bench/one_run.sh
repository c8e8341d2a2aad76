#!/usr/bin/env bash
# Issue #17's table, measured in one run on one machine: per-candidate time of the final
# configuration (criterion), the IPC matrix (graspdb bench query: 1/4/8 clients x iceoryx2
# spin/block/hybrid + UDS busy-poll/blocking) and the nightly build (bench/nightly_build.sh).
# Prints a Markdown table (with the load average at each step) that goes into BENCHMARKS.md.
#
# Usage (from the repository root, on an otherwise idle machine):
#   bench/one_run.sh [OUT_DIR] | tee /tmp/one_run.md
# Needs: ../shared/data/meshes, jq, /usr/bin/time (scripts/setup.sh installs them).
set -euo pipefail

here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
OUT="${1:-/tmp/graspdb-one-run}"
SECONDS_PER_RUN="${SECONDS_PER_RUN:-3}"
target="${CARGO_TARGET_DIR:-$here/target}"
BIN="$target/release/graspdb"
mkdir -p "$OUT"
load() { sed 's/.*load average: //' /proc/loadavg 2>/dev/null || uptime | sed 's/.*load average: //'; }
log() { echo "$*" >&2; }

log "building the release binary and benches"
cargo build --release --locked --bin graspdb >&2
cargo bench --locked -p graspdb-builder --bench final_configuration --no-run >&2

started="$(date -u '+%Y-%m-%d %H:%M UTC')"
load_start="$(cat /proc/loadavg | cut -d' ' -f1-3)"

# 1. Per candidate: criterion medians divided by the candidates per iteration.
log "per candidate ($(load))"
load_cand="$(cat /proc/loadavg | cut -d' ' -f1-3)"
cargo bench --locked -p graspdb-builder --bench final_configuration -- \
    --warm-up-time 1 --measurement-time 5 'per_candidate/|epsilon_of_grasps/' >"$OUT/criterion.txt" 2>&1
crit="$target/criterion"
median_ns() { jq -r '.median.point_estimate' "$crit/$1/new/estimates.json"; }
elements() { jq -r '.throughput.Elements // 1' "$crit/$1/new/benchmark.json"; }

# 2. IPC matrix on a store of the demo objects.
log "IPC matrix ($(load))"
rm -rf "$OUT/qs"
"$BIN" build --store "$OUT/qs" --objects data/objects --samples 1500 >"$OUT/qs-build.txt" 2>&1
load_ipc="$(cat /proc/loadavg | cut -d' ' -f1-3)"
# One run per client count and mode, so that one failing cell (a reply slower than the
# client's 1 s timeout) is reported as such instead of ending the matrix.
rm -f "$OUT"/ipc-*.json
for c in 1 4 8; do
    for m in spin block hybrid; do
        f="$OUT/ipc-$c-$m"
        if ! "$BIN" bench query --store "$OUT/qs" --seconds "$SECONDS_PER_RUN" --clients "$c" \
            --modes "$m" --json >"$f.json" 2>"$f.err"; then
            jq -n --argjson c "$c" --arg m "$m" --arg e "$(grep -v -i config "$f.err" | tail -1)" \
                '{clients: $c, failed_mode: $m, error: $e}' >"$f.json"
        fi
    done
done
jq -s . "$OUT"/ipc-*.json >"$OUT/ipc.json"

# 3. The nightly build.
log "nightly build ($(load))"
load_nightly="$(cat /proc/loadavg | cut -d' ' -f1-3)"
MESHES="${MESHES:-$here/../shared/data/meshes}" BIN="$BIN" bench/nightly_build.sh "$OUT/nightly" >"$OUT/nightly.txt" 2>&1
load_end="$(cat /proc/loadavg | cut -d' ' -f1-3)"

echo "Measured in one run by \`bench/one_run.sh\`, $started, on $(nproc) cores; load average"
echo "(1/5/15 min) $load_start at the start, $load_end at the end. Release profile."
echo
echo "| row | target | measured | load at start of step | command |"
echo "|---|---|---|---|---|"
for obj in cylinder demo_mug paper_mug; do
    id="per_candidate/$obj"
    [[ -f "$crit/$id/new/estimates.json" ]] || continue
    n=$(elements "$id")
    after=$(median_ns "$id")
    # Before = the same candidates with the whole 6-D hull for ε instead of the subset hull:
    # after - (subset ε) + (whole-hull ε), both measured on this object's grasps in this run.
    sub="epsilon_of_grasps/subset_hull/$obj"
    whole="epsilon_of_grasps/whole_hull/$obj"
    if [[ -f "$crit/$sub/new/estimates.json" && -f "$crit/$whole/new/estimates.json" ]]; then
        before=$(jq -n "($after - $(median_ns "$sub") + $(median_ns "$whole")) / $n")
        before_ms=$(jq -n "$before / 1e6 * 100 | round / 100")
    else
        before_ms="—"
    fi
    after_ms=$(jq -n "$after / $n / 1e6 * 100 | round / 100")
    met=$(jq -rn "if $after / $n / 1e6 <= 10 then \"met\" else \"**not met**\" end")
    echo "| per candidate, $obj ($n candidates) | ≤ 10 ms median | before (whole hull) $before_ms ms, after **$after_ms ms** — $met | $load_cand | \`cargo bench -p graspdb-builder --bench final_configuration -- per_candidate/$obj\` |"
done
jq -r --arg load "$load_ipc" '
  (.[] | select(.failed_mode) | "| IPC, \(.clients) client(s), iceoryx2 \(.failed_mode) | faster at p50 and p99 | **failed**: \(.error) — **not met** | \($load) | `graspdb bench query --store DIR --clients \(.clients) --modes \(.failed_mode)` |"),
  (.[] | select(.failed_mode | not)) as $r
  | ($r | to_entries | map(select(.key | startswith("iceoryx2_"))) | .[].value) as $m
  | "| IPC, \($r.clients) client(s), iceoryx2 \($m.mode) vs \($m.compared_with) | faster at p50 and p99 | iceoryx2 p50 \($m.p50_us * 100 | round / 100) / p99 \($m.p99_us * 100 | round / 100) / p99.9 \($m.p999_us * 100 | round / 100) µs; \($m.compared_with) p50 \((if $m.compared_with == "uds busy-poll" then $r.uds_busy_poll else $r.uds_blocking end) as $u | "\($u.p50_us * 100 | round / 100) / p99 \($u.p99_us * 100 | round / 100) / p99.9 \($u.p999_us * 100 | round / 100)") µs — \(if $m.ratio_p50 > 1 and $m.ratio_p99 > 1 then "met" else "**not met**" end) | \($load) | `graspdb bench query --store DIR --seconds '"$SECONDS_PER_RUN"' --clients 1,4,8 --json` |"
' "$OUT/ipc.json"
wall=$(grep -m1 'Elapsed (wall clock)' "$OUT/nightly.txt" | sed 's/.*: //')
rss=$(grep -m1 'Maximum resident set size' "$OUT/nightly.txt" | sed 's/.*: //')
grasps=$(grep -m1 '^# objects' "$OUT/nightly.txt" | sed 's/^# //')
nochange=$(grep 'Elapsed (wall clock)' "$OUT/nightly.txt" | sed -n 2p | sed 's/.*: //')
echo "| nightly build, 12 shared meshes × 4 SAH preshapes | ≤ 60 s wall | **$wall** wall, peak RSS $((rss / 1024)) MiB; $grasps | $load_nightly | \`bench/nightly_build.sh\` |"
echo "| no-change rebuild of that store | < 1 s | **$nochange** | — | same |"
echo
echo "Raw outputs: $OUT/criterion.txt, $OUT/ipc.json, $OUT/nightly.txt."
