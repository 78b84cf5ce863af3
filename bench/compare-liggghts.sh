#!/usr/bin/env bash
# Side-by-side throughput of diefill and LIGGGHTS 3.8.0 on the sc_settle
# benchmark (shared/bench/sc_settle.md), its flowing variant
# (bench/in.sc_flow, `diefill bench --flow`) and the dense block with a
# neighbour rebuild every 20 steps, with 1 and 2 processes/threads.
#
# Prints markdown tables on stdout (progress on stderr); the raw outputs
# (LIGGGHTS screen output, diefill JSON, /usr/bin/time reports) are kept in
# $BENCH_OUT (default: a fresh temporary directory, named at the end).
#
# Environment:
#   BENCH_STEP_DIVISOR=k  divide every step count by k (smoke test: 50)
#   BENCH_SIDES="22 37"   lattice sides to run (default "22 37 58")
#   BENCH_PROCS="1 2"     process/thread counts (default "1 2")
#   BENCH_REPEAT=r        run each pair r times, alternating (default 2);
#                         each code's figure is its best run
#   BENCH_OUT=dir         where to keep the raw outputs
#   BENCH_REPORT_ONLY=1   print the tables again from the raw outputs in $BENCH_OUT
#   BENCH_QUIET=x         before each round, wait until the two-CPU check
#                         reads at least x (e.g. 1.9), for at most
#   BENCH_QUIET_WAIT=s    s seconds (default 600); each round's reading is
#                         kept and printed with the round's speed-ups
#   SC_SETTLE_INPUT=path  in.sc_settle (default: shared/bench/ in or beside the checkout)
#
# Each LIGGGHTS run is followed at once by the matching diefill run, so both
# see much the same machine load; compare ratios from one run of this
# script. Each case is run in BENCH_REPEAT rounds, and each round runs the
# pair for every process count in turn (1 process: LIGGGHTS, diefill; 2:
# LIGGGHTS, diefill; then the next round), so that a slow spell of the
# machine, which here lasts minutes, falls on both process counts rather
# than on one. Each code is credited with its best run, the usual guard
# against a run slowed by other work on a shared machine (one code's run
# alone moved by 15-35 % between runs minutes apart here); the speed-up
# table also gives each round's own 1 -> 2 figure. LIGGGHTS' figure is its "Loop time" (set-up excluded); diefill's
# is its step loop (the first neighbour build is set-up, as in LIGGGHTS).
# Peak memory is /usr/bin/time's maximum RSS for both codes (with mpirun:
# the largest single process). The CPU share each run got (user + system
# over wall time, from /usr/bin/time) shows how much other work on the
# machine took: a 1-process run well below 100 % was slowed down by it.
# A second table divides by that CPU time instead of wall time. Two checks
# of the machine bracket the runs: two CPU-bound processes at once, and two
# 1-thread diefill runs at once (the memory side, which a second thread shares).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

DIV=${BENCH_STEP_DIVISOR:-1}
REPEAT=${BENCH_REPEAT:-2}
QUIET=${BENCH_QUIET:-}
QUIET_WAIT=${BENCH_QUIET_WAIT:-600}
for v in BENCH_STEP_DIVISOR:$DIV BENCH_REPEAT:$REPEAT; do
    if ! [[ ${v#*:} =~ ^[1-9][0-9]*$ ]]; then
        echo "${v%%:*}: '${v#*:}' is not a whole number of at least 1" >&2
        exit 2
    fi
done
if [ -n "$QUIET" ] && ! [[ $QUIET =~ ^[0-9]+(\.[0-9]+)?$ ]]; then
    echo "BENCH_QUIET: '$QUIET' is not a number (the two-CPU check to wait for, e.g. 1.9)" >&2
    exit 2
fi
if ! [[ $QUIET_WAIT =~ ^[0-9]+$ ]]; then
    echo "BENCH_QUIET_WAIT: '$QUIET_WAIT' is not a whole number of seconds" >&2
    exit 2
fi

SIDES=${BENCH_SIDES:-"22 37 58"}
PROCS=${BENCH_PROCS:-"1 2"}
OUT=${BENCH_OUT:-$(mktemp -d /tmp/compare-liggghts.XXXXXX)}
mkdir -p "$OUT"
RESULTS="$OUT/results.tsv"

log() { echo "[$(date -u +%H:%M:%S)] $*" >&2; }

# Steps per lattice side, as in sc_settle.md. The flowing variant runs half
# as many: it is cheaper per step, and once the block has spread the state
# no longer changes character.
settle_steps() { case $1 in 22) echo 20000 ;; 37) echo 10000 ;; 58) echo 4000 ;; *) echo 2000 ;; esac; }

install_tools() {
    local need=()
    command -v liggghts >/dev/null || need+=(liggghts)
    command -v mpirun >/dev/null || need+=(openmpi-bin)
    [ -x /usr/bin/time ] || need+=(time)
    command -v python3 >/dev/null || need+=(python3)
    if [ ${#need[@]} -gt 0 ]; then
        log "installing ${need[*]}"
        apt-get update >&2
        DEBIAN_FRONTEND=noninteractive apt-get install -y "${need[@]}" >&2
    fi
}

# Whether two CPU-bound processes really get a CPU each: the work two do in
# one second at once, relative to one alone (2.00 = two free CPUs).
cpu_check() {
    local spin='import time
t = time.time(); n = 0
while time.time() - t < 1.0: n += 1
print(n)'
    local one a b
    one=$(python3 -c "$spin")
    a=$(mktemp)
    b=$(mktemp)
    python3 -c "$spin" >"$a" &
    python3 -c "$spin" >"$b" &
    wait
    python3 -c "print(f'{($(cat "$a") + $(cat "$b")) / $one:.2f}')"
    rm -f "$a" "$b"
}

# Whether two memory-bound processes get the memory side twice over: the
# particle-steps two 1-thread diefill runs of sc_flow 50k do at once,
# relative to one alone (2.00 = no contention). A rough ceiling on a
# 2-thread run's speed-up on this machine at the time (two copies need two
# working sets in the shared L3 where one threaded run needs one, so it is
# not a strict bound).
memory_check() {
    local steps=$((1250 / DIV)) one a b
    local run=("$DIEFILL" bench --particles 50653 --steps "$steps" --threads 1 --flow)
    local rate='import json, sys; print(json.load(sys.stdin)["particle_steps_per_s"])'
    one=$("${run[@]}" 2>/dev/null | python3 -c "$rate")
    a=$(mktemp)
    b=$(mktemp)
    "${run[@]}" 2>/dev/null | python3 -c "$rate" >"$a" &
    "${run[@]}" 2>/dev/null | python3 -c "$rate" >"$b" &
    wait
    python3 -c "print(f'{($(cat "$a") + $(cat "$b")) / $one:.2f}')"
    rm -f "$a" "$b"
}

# Before a round: with BENCH_QUIET, wait (BENCH_QUIET_WAIT seconds at most)
# until the two-CPU check reads at least BENCH_QUIET, so that a round's
# 2-process runs are not measured while another guest holds the second
# CPU; the reading the round started on goes to file $1.
await_quiet() {
    local start=$SECONDS check
    check=$(cpu_check)
    while [ -n "$QUIET" ] && [ $((SECONDS - start)) -lt "$QUIET_WAIT" ] &&
        python3 -c "import sys; sys.exit(0 if $check < $QUIET else 1)"; do
        log "two-CPU check $check, below $QUIET: waiting"
        sleep 10
        check=$(cpu_check)
    done
    echo "$check" >"$1"
}

# run_set VARIANT SIDE STEPS [LIGGGHTS -var ARGS...] -- [diefill ARGS...]:
# BENCH_REPEAT rounds, each with every process count of BENCH_PROCS.
run_set() {
    local variant=$1 n=$2 steps=$3
    shift 3
    local lvars=()
    while [ $# -gt 0 ] && [ "$1" != "--" ]; do
        lvars+=("$1")
        shift
    done
    if [ $# -gt 0 ]; then shift; fi
    local input=$SETTLE_INPUT
    if [ "$variant" = flow ]; then input=$ROOT/bench/in.sc_flow; fi
    local load r np run launcher
    load=$(cut -d' ' -f1 /proc/loadavg)
    for r in $(seq "$REPEAT"); do
        await_quiet "$OUT/$variant-n$n.r$r.cpu_check"
        log "$variant-n$n round $r: two-CPU check $(cat "$OUT/$variant-n$n.r$r.cpu_check")"
        for np in $PROCS; do
            launcher=()
            if [ "$np" -gt 1 ]; then launcher=(mpirun -np "$np"); fi
            run=$variant-n$n-p$np.r$r
            log "$run: LIGGGHTS, $steps steps (load $(cut -d' ' -f1 /proc/loadavg))"
            (cd "$OUT" && /usr/bin/time -v -o "$run.liggghts.time" \
                "${launcher[@]}" liggghts -in "$input" -var n "$n" -var steps "$steps" \
                -var thevery 1000000 "${lvars[@]}" -log none >"$run.liggghts.out" 2>&1)
            log "$run: diefill"
            /usr/bin/time -v -o "$OUT/$run.diefill.time" \
                "$DIEFILL" bench --particles $((n * n * n)) --steps "$steps" --threads "$np" "$@" \
                >"$OUT/$run.diefill.json" 2>"$OUT/$run.diefill.err"
        done
    done
    for np in $PROCS; do
        printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$variant" "$n" "$steps" "$np" "$load" "$REPEAT" >>"$RESULTS"
    done
}

measure() {
    install_tools
    log "building diefill (release)"
    cargo build --release --quiet >&2
    DIEFILL=${CARGO_TARGET_DIR:-$ROOT/target}/release/diefill
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    SETTLE_INPUT=${SC_SETTLE_INPUT:-}
    for p in "$ROOT/shared/bench/in.sc_settle" "$ROOT/../shared/bench/in.sc_settle"; do
        if [ -z "$SETTLE_INPUT" ] && [ -f "$p" ]; then SETTLE_INPUT=$p; fi
    done
    if [ -z "$SETTLE_INPUT" ]; then
        echo "in.sc_settle not found; set SC_SETTLE_INPUT" >&2
        exit 2
    fi
    : >"$RESULTS"
    local before after n s np
    before=$(cpu_check)
    log "two-CPU check before: $before (2.00 = both CPUs free)"
    local mem_before mem_after
    mem_before=$(memory_check)
    log "two-copy memory check before: $mem_before (2.00 = no contention)"
    for n in $SIDES; do
        s=$(($(settle_steps "$n") / DIV))
        run_set settle "$n" "$s" --
    done
    for n in $SIDES; do
        s=$(($(settle_steps "$n") / 2 / DIV))
        run_set flow "$n" "$s" -- --flow
    done
    # The cost of a rebuild on the dense block (it never needs one): rebuild
    # every 20 steps (in.sc_settle's `nevery`/`ncheck` sensitivity option),
    # on the second lattice size given (37 by default).
    n=$(echo "$SIDES" | awk '{print ($2 != "") ? $2 : $1}')
    s=$((2000 / DIV))
    run_set rebuild20 "$n" "$s" -var nevery 20 -var ncheck no -- --rebuild-every 20
    after=$(cpu_check)
    log "two-CPU check after: $after"
    echo "$before $after" >"$OUT/cpu_check"
    mem_after=$(memory_check)
    log "two-copy memory check after: $mem_after"
    echo "$mem_before $mem_after" >"$OUT/memory_check"
}

if [ -z "${BENCH_REPORT_ONLY:-}" ]; then measure; fi

python3 - "$OUT" "$DIV" <<'PY'
import json, re, sys
out, div = sys.argv[1:]

def grab(path, pattern, cast=float, default=float("nan")):
    m = re.search(pattern, open(path).read())
    return cast(m.group(1)) if m else default

def loop_time(lout):
    m = re.search(r"Loop time of ([\d.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms",
                  open(lout).read())
    if not m:
        sys.exit(f"no 'Loop time' in {lout}")
    return float(m.group(1)), int(m.group(2)), int(m.group(3))

rows = []
for line in open(f"{out}/results.tsv"):
    fields = line.split()
    variant, n, steps, np_, load = fields[:5]
    repeat = int(fields[5]) if len(fields) > 5 else 0
    tag = f"{variant}-n{n}-p{np_}"
    # Each code's best run (the raw outputs of older runs have no .rK).
    runs = [f"{tag}.r{k}" for k in range(1, repeat + 1)] or [tag]
    lrun = min(runs, key=lambda r: loop_time(f"{out}/{r}.liggghts.out")[0])
    drun = min(runs, key=lambda r: json.load(open(f"{out}/{r}.diefill.json"))["loop_s"])
    lout = f"{out}/{lrun}.liggghts.out"
    t, s, atoms = loop_time(lout)
    zpp = grab(lout, r"RESULT .* Zpp (\S+)")
    zpw = grab(lout, r"RESULT .* Zpw (\S+)")
    d = json.load(open(f"{out}/{drun}.diefill.json"))
    digests = {json.load(open(f"{out}/{r}.diefill.json"))["state_digest"] for r in runs}
    if len(digests) != 1:
        sys.exit(f"{tag}: the diefill runs ended in different states: {sorted(digests)}")
    lt, dt = f"{out}/{lrun}.liggghts.time", f"{out}/{drun}.diefill.time"
    l_all = [atoms * s / loop_time(f"{out}/{r}.liggghts.out")[0] for r in runs]
    d_all = [json.load(open(f"{out}/{r}.diefill.json"))["particle_steps_per_s"] for r in runs]
    rss = r"Maximum resident set size \(kbytes\): (\d+)"
    cpu = r"Percent of CPU this job got: (\d+)%"
    rows.append(dict(
        variant=variant, N=atoms, steps=s, np=int(np_), load=float(load),
        l_rate=atoms * s / t, d_rate=d["particle_steps_per_s"],
        l_z=zpp + zpw, d_z=d["contacts_per_particle_pp"] + d["contacts_per_particle_wall"],
        l_builds=grab(lout, r"Neighbor list builds = (\d+)", int, -1),
        d_builds=d["neighbour_rebuilds"],
        l_rss=grab(lt, rss) / 1024, d_rss=grab(dt, rss) / 1024,
        l_cpu=grab(lt, cpu, int, -1), d_cpu=grab(dt, cpu, int, -1),
        l_cpu_s=grab(lt, r"User time \(seconds\): (\S+)") + grab(lt, r"System time \(seconds\): (\S+)"),
        d_cpu_s=grab(dt, r"User time \(seconds\): (\S+)") + grab(dt, r"System time \(seconds\): (\S+)"),
        stages=d["stage_s"], loop=d["loop_s"], l_all=l_all, d_all=d_all))

names = {"settle": "sc_settle", "flow": "sc_flow", "rebuild20": "sc_settle, rebuild every 20"}
before, after = open(f"{out}/cpu_check").read().split()
print("Two-CPU check (work of two CPU-bound processes at once / one alone; 2.00 = both CPUs free): "
      f"{before} before, {after} after." + (f" Step counts divided by {div}." if div != "1" else "")
      + (f" Each code's best of {len(rows[0]['l_all'])} alternating runs (every run in the last table)."
         if rows and len(rows[0]["l_all"]) > 1 else ""))
try:
    mb, ma = open(f"{out}/memory_check").read().split()
    print()
    print("Two-copy memory check (particle-steps of two 1-thread diefill sc_flow 50k runs at once / "
          f"one alone; 2.00 = no contention; roughly the most a second thread can give): {mb} before, {ma} after.")
except FileNotFoundError:
    pass
print()
print("| benchmark | N | steps | procs/threads | LIGGGHTS M particle-steps/s | diefill M particle-steps/s "
      "| diefill / LIGGGHTS | contacts/particle at end, pp + wall (LIGGGHTS / diefill) "
      "| neighbour builds (LIGGGHTS / diefill) | peak RSS MiB (LIGGGHTS / diefill) "
      "| CPU % got (LIGGGHTS / diefill) | load avg at start |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for r in rows:
    print(f"| {names[r['variant']]} | {r['N']:,} | {r['steps']:,} | {r['np']} "
          f"| {r['l_rate']/1e6:.2f} | {r['d_rate']/1e6:.2f} | {r['d_rate']/r['l_rate']:.2f} "
          f"| {r['l_z']:.3f} / {r['d_z']:.3f} | {r['l_builds']} / {r['d_builds']} "
          f"| {r['l_rss']:.0f} / {r['d_rss']:.0f} | {r['l_cpu']} / {r['d_cpu']} | {r['load']:.2f} |")

print()
print("Per CPU-second (particle-steps over the user + system time of the whole process, set-up "
      "included): much less sensitive to other work on the machine, so the 1-process ratio is the "
      "robust code-against-code figure; with 2 processes it measures parallel efficiency (and MPI busy-waiting when a rank waits for a CPU), not speed.")
print()
print("| benchmark | N | procs/threads | LIGGGHTS M particle-steps per CPU-s | diefill M particle-steps per CPU-s | diefill / LIGGGHTS |")
print("|---|---:|---:|---:|---:|---:|")
for r in rows:
    # (/usr/bin/time counts in hundredths of a second: a tiny run may read 0)
    per = lambda cpu_s: r["N"] * r["steps"] / cpu_s if cpu_s > 0 else float("nan")
    lr, dr = per(r["l_cpu_s"]), per(r["d_cpu_s"])
    print(f"| {names[r['variant']]} | {r['N']:,} | {r['np']} | {lr/1e6:.2f} | {dr/1e6:.2f} | {dr/lr:.2f} |")

by = {(r["variant"], r["N"], r["np"]): r for r in rows}
scaling = [(k, by[(k[0], k[1], 2)]) for k in by if k[2] == 1 and (k[0], k[1], 2) in by]
if scaling:
    print()
    print("Speed-up 1 → 2 from each code's best runs, and each round's own (its 2-process "
          "run over its 1-process run, the two minutes apart at most).")
    print()
    print("| benchmark | N | LIGGGHTS speed-up 1 → 2 | diefill speed-up 1 → 2 "
          "| LIGGGHTS by round | diefill by round | two-CPU check by round |")
    print("|---|---:|---:|---:|---|---|---|")
    rounds = lambda a, b: " / ".join(f"{y/x:.2f}" for x, y in zip(a, b))
    def checks(variant, n, count):
        # The two-CPU check each round started on (older runs kept none).
        try:
            return " / ".join(open(f"{out}/{variant}-n{n}.r{k}.cpu_check").read().strip()
                              for k in range(1, count + 1))
        except FileNotFoundError:
            return "–"
    for k, two in scaling:
        one = by[k]
        side = round(k[1] ** (1 / 3))
        print(f"| {names[k[0]]} | {k[1]:,} | {two['l_rate']/one['l_rate']:.2f} "
              f"| {two['d_rate']/one['d_rate']:.2f} | {rounds(one['l_all'], two['l_all'])} "
              f"| {rounds(one['d_all'], two['d_all'])} "
              f"| {checks(k[0], side, len(one['l_all']))} |")

print()
print("diefill time per stage (seconds, share of the step loop; in vacuum the gather moves each "
      "particle once summed, so its time holds the integration's):")
print()
print("| benchmark | N | threads | neighbour | pair forces | wall forces | gather and move | integrate (own pass) | loop s |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for r in rows:
    st = r["stages"]
    cells = " | ".join(f"{st[k]:.2f} ({100 * st[k] / r['loop']:.0f} %)"
                       for k in ("neighbour", "pair_forces", "wall_forces", "gather", "integrate"))
    print(f"| {names[r['variant']]} | {r['N']:,} | {r['np']} | {cells} | {r['loop']:.2f} |")
print()
print("Every run (M particle-steps/s, in the order run):")
print()
print("| benchmark | N | procs/threads | LIGGGHTS | diefill |")
print("|---|---:|---:|---|---|")
for r in rows:
    runs = lambda xs: " / ".join(f"{x/1e6:.2f}" for x in xs)
    print(f"| {names[r['variant']]} | {r['N']:,} | {r['np']} | {runs(r['l_all'])} | {runs(r['d_all'])} |")
PY
log "raw outputs in $OUT"
