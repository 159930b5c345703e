#!/usr/bin/env bash
# The link benchmark of hw-gateway/README.md ("Real-time link: measured"): the gateway
# in link mode, real time at 1 kHz, against the in-process board emulator, over
# loopback TCP and over a pty, on the machine as it is ("idle") and beside a
# CPU-heavy process (one busy loop per core, normal priority: "loaded"). Prints one
# markdown table: overruns, step-start jitter p50/p99/p99.9/max, round trip p50/p99,
# physics ticks between consecutive reports (0 / 1 / 2 / 3+), and the CPU time the
# host took from the machine meanwhile (steal).
#
#   tools/bench_link.sh [--seconds S] [--before REV]
#
# --seconds: length of each run (default 60, as in the README).
# --before REV: also build nhwmm-link-bench at git revision REV (in a temporary
#   worktree, its own target dir under target/bench-before) and run it the same way:
#   the "before" rows (that bench has no p99.9 and no tick histogram: "-").
# Run it on an otherwise idle machine: other processes are load the "idle" rows do
# not account for.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=60
before=""
while [ $# -gt 0 ]; do
    case "$1" in
        --seconds) seconds="$2"; shift 2 ;;
        --before) before="$2"; shift 2 ;;
        *) echo "usage: $0 [--seconds S] [--before REV]" >&2; exit 2 ;;
    esac
done

cargo build --release -p nhwmm-board-emulator >&2
after_bench=target/release/nhwmm-link-bench

before_bench=""
if [ -n "$before" ]; then
    wt=$(mktemp -d /tmp/nhwmm-bench-before.XXXXXX)
    git worktree add --detach "$wt" "$before" >&2
    CARGO_TARGET_DIR="$PWD/target/bench-before" cargo build --release \
        --manifest-path "$wt/Cargo.toml" -p nhwmm-board-emulator >&2
    before_bench="$PWD/target/bench-before/release/nhwmm-link-bench"
    git worktree remove --force "$wt" >&2
fi

hogs=()
start_load() {
    for _ in $(seq "$(nproc)"); do
        (while :; do :; done) &
        hogs+=("$!")
    done
}
stop_load() {
    for p in "${hogs[@]}"; do
        kill "$p" 2>/dev/null || true
        wait "$p" 2>/dev/null || true
    done
    hogs=()
}
trap stop_load EXIT

# The old bench prints no markdown: its lines turned into a row ("-" for what it
# does not measure).
# CPU time the host took from this machine so far [ms] (steal, /proc/stat, 10 ms ticks)
steal_ms() { awk '/^cpu /{print $9 * 10}' /proc/stat; }

old_row() {
    local label="$1" out="$2" steal="$3"
    local jitter rtt overruns
    jitter=$(grep 'step start jitter' <<<"$out" | sed -E 's/.*p50 ([0-9.]+) us, p99 ([0-9.]+) us, max ([0-9.]+) us.*/\1 \/ \2 \/ - \/ \3/')
    rtt=$(grep 'round trip in the loop' <<<"$out" | sed -E 's/.*p50 ([0-9.]+) us, p99 ([0-9.]+) us.*/\1 \/ \2/')
    overruns=$(grep -o 'overruns [0-9]*' <<<"$out" | awk '{print $2}')
    echo "| $label | $overruns | $jitter | $rtt | - | $steal |"
}

# what the machine itself takes away from a busy loop on each CPU, idle: no pacing
# can hide a gap in which its CPU does not run
probe=$("$after_bench" --stall-probe "$seconds")

echo "| run ($seconds s at 1 kHz) | overruns | step-start jitter p50 / p99 / p99.9 / max [us] | round trip p50 / p99 [us] | physics ticks per step 0 / 1 / 2 / 3+ | host steal [ms] |"
echo "|---|---|---|---|---|---|"
for load in idle loaded; do
    [ "$load" = loaded ] && start_load
    for link in tcp pty; do
        args=(--seconds "$seconds")
        [ "$link" = pty ] && args+=(--pty)
        if [ -n "$before_bench" ]; then
            s0=$(steal_ms)
            out=$("$before_bench" "${args[@]}")
            # the whole invocation (the back-to-back round trips too)
            old_row "before: $link, $load" "$out" "$(( $(steal_ms) - s0 ))"
        fi
        "$after_bench" "${args[@]}" --markdown "after: $link, $load" | grep '^|'
    done
    [ "$load" = loaded ] && stop_load
done
echo
echo "Stall probe, idle, before the runs (\`nhwmm-link-bench --stall-probe $seconds\`):"
sed 's/^/- /' <<<"$probe"
