#!/usr/bin/env bash
# The performance goals of docs/benchmarks.md, measured side by side with a previous binary:
#
#   benches/goals.sh [--bin PATH] [--baseline-bin PATH] [--runs N] [--only NAME[,NAME...]]
#
# --bin defaults to target/release/railimpact (build it first: cargo build --release).
# Each goal runs N times (default 5) per binary, interleaved (A, B, A, B, ...) so that both see
# the same machine load, each binary with its own warm cache; the table gives the median and the best wall time, the goal, and
# the load average before and after (the figures are only comparable within one table).
# Goals (NAME): default (warm default run), hertz (--contact hertz), sweep and sweep-hertz
# (examples/speeds.toml, 20 speeds; these take minutes: --runs 1 is usual), cold (every
# cache empty: track and wheel bases and the wheel's radiation computed), radiation (the
# wheel's radiation computed, the bases cached; the figure is the run's wall time, compare
# it with "default" for what the radiation adds).
set -euo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
bin="$repo/target/release/railimpact"
baseline=""
runs=5
only="default,hertz,cold,radiation,sweep,sweep-hertz"
while [ $# -gt 0 ]; do
    case "$1" in
        --bin) bin=$2; shift 2 ;;
        --baseline-bin) baseline=$2; shift 2 ;;
        --runs) runs=$2; shift 2 ;;
        --only) only=$2; shift 2 ;;
        -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
        *) echo "goals.sh: unknown argument '$1' (expected --bin, --baseline-bin, --runs, --only)" >&2; exit 2 ;;
    esac
done
for b in "$bin" $baseline; do
    [ -x "$b" ] || { echo "goals.sh: '$b' is not an executable railimpact binary" >&2; exit 2; }
done
case "$runs" in ''|*[!0-9]*|0) echo "goals.sh: --runs expects a positive integer, got '$runs'" >&2; exit 2 ;; esac

work=$(mktemp -d "${TMPDIR:-/tmp}/railimpact-goals.XXXXXX")
trap 'rm -rf "$work"' EXIT
# One warm cache per binary: two binaries of different cache formats would otherwise
# replace each other's files at every run.
warm_of() { if [ "$1" = "$bin" ]; then echo "$work/warm-new"; else echo "$work/warm-baseline"; fi; }
mkdir -p "$work/warm-new" "$work/warm-baseline"
hertz_sweep="$work/speeds-hertz.toml"
sed 's/^\[\[axis\]\]/contact = ["hertz"]\n\n[[axis]]/' "$repo/examples/speeds.toml" > "$hertz_sweep"

# One timed command: prints the wall seconds. $1 binary, $2 cache mode, rest arguments.
timed() {
    local b=$1 mode=$2; shift 2
    local warm; warm=$(warm_of "$b")
    local cache="$warm"
    case "$mode" in
        cold) cache="$work/cold-$RANDOM$RANDOM"; mkdir -p "$cache/railimpact" ;;
        radiation)
            cache="$work/rad-$RANDOM$RANDOM"; mkdir -p "$cache/railimpact"
            cp "$warm"/railimpact/modes-*.bin "$warm"/railimpact/wheel-modes-*.bin "$cache/railimpact/"
            cp "$warm"/railimpact/noise-stage-*.bin "$cache/railimpact/" 2>/dev/null || true ;;
    esac
    local out="$work/out-$RANDOM$RANDOM" s e
    s=$(date +%s.%N)
    XDG_CACHE_HOME="$cache" "$b" "$@" --out "$out" > /dev/null 2> "$work/stderr" \
        || { echo "goals.sh: '$b $*' failed:" >&2; cat "$work/stderr" >&2; exit 1; }
    e=$(date +%s.%N)
    rm -rf "$out"
    [ "$mode" = warm ] || rm -rf "$cache"
    echo "$e - $s" | bc
}

# median and best of a list of numbers
stats() { tr ' ' '\n' | grep . | sort -g | awk '{v[NR]=$1} END {m = (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2; printf "%.2f s / %.2f s", m, v[1]}'; }

# Fill the warm caches (track and wheel bases, the wheel's radiation, the noise stage).
timed "$bin" warm run > /dev/null
[ -n "$baseline" ] && timed "$baseline" warm run > /dev/null

printf '| goal | target | %s (median / best of %d) |' "$(basename "$bin")" "$runs"
[ -n "$baseline" ] && printf ' %s (median / best) | ratio of medians |' "$(basename "$baseline")"
printf '\n|---|---|---|'
[ -n "$baseline" ] && printf -- '---|---|'
printf '\n'
load_before=$(cut -d' ' -f1 /proc/loadavg)
IFS=, read -ra wanted <<< "$only"
for goal in "${wanted[@]}"; do
    case "$goal" in
        default) mode=warm; target="< 1.6 s"; args=(run) ;;
        hertz) mode=warm; target="< 0.45 s"; args=(run --contact hertz) ;;
        cold) mode=cold; target="< 3 s"; args=(run) ;;
        radiation) mode=radiation; target="default + 2 s"; args=(run) ;;
        sweep) mode=warm; target="< 20 s"; args=(sweep "$repo/examples/speeds.toml" --jobs 2) ;;
        sweep-hertz) mode=warm; target="< 3 s"; args=(sweep "$hertz_sweep" --jobs 2) ;;
        *) echo "goals.sh: unknown goal '$goal'" >&2; exit 2 ;;
    esac
    a=""; b=""
    for _ in $(seq "$runs"); do
        a="$a $(timed "$bin" "$mode" "${args[@]}")"
        [ -n "$baseline" ] && b="$b $(timed "$baseline" "$mode" "${args[@]}")"
    done
    printf '| %s | %s | %s |' "$goal" "$target" "$(echo "$a" | stats)"
    if [ -n "$baseline" ]; then
        ma=$(echo "$a" | stats | cut -d' ' -f1); mb=$(echo "$b" | stats | cut -d' ' -f1)
        printf ' %s | %.2f |' "$(echo "$b" | stats)" "$(echo "$ma / $mb" | bc -l)"
    fi
    printf '\n'
done
echo "load average before / after: $load_before / $(cut -d' ' -f1 /proc/loadavg) ($(nproc) cores)"
