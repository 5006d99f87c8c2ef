#!/usr/bin/env bash
# `make demo` N times in a row on this (warm) checkout (benchmarks 6: a start-up race shows as a failure
# rate, not as a slower time): each run's exit code, its start-up (from make demo's mission client starting,
# beside roslaunch, to the planning node serving its actions) and its mission time; then a table and a JSON
# line. Usage: bench/demo_repeat.sh [N=20]. Logs go to bench/results/demo_repeat/.
set -uo pipefail
cd "$(dirname "$0")/.."
runs=${1:-20}
out=bench/results/demo_repeat
mkdir -p "$out"
ok=0
startups=() missions=() codes=()
for i in $(seq 1 "$runs"); do
  start=$SECONDS
  make demo > "$out/run_$i.log" 2>&1
  rc=$?
  startup=$(sed -n 's/^the planning node serves its actions \([0-9.]*\) s after.*/\1/p' "$out/run_$i.log" | tail -n1)
  mission=$(sed -n 's/^mission [A-Z]*: .* in \([0-9.]*\) s, .*/\1/p' "$out/run_$i.log" | tail -n1)
  codes+=("$rc") startups+=("${startup:-nan}") missions+=("${mission:-nan}")
  [ "$rc" -eq 0 ] && ok=$((ok + 1))
  printf 'run %2d: exit %d, start-up %5s s, mission %5s s, make demo %3d s\n' "$i" "$rc" "${startup:-?}" "${mission:-?}" $((SECONDS - start))
done
python3 - "$ok" "$runs" "${startups[*]}" "${missions[*]}" "${codes[*]}" <<'PY'
import json, statistics, sys
ok, runs = int(sys.argv[1]), int(sys.argv[2])
startups = [float(v) for v in sys.argv[3].split() if v != "nan"]
missions = [float(v) for v in sys.argv[4].split() if v != "nan"]
def stats(values):
    if not values:
        return {}
    ordered = sorted(values)
    return {"median": statistics.median(ordered), "p95": ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))],
            "min": ordered[0], "max": ordered[-1]}
s, m = stats(startups), stats(missions)
print(f"{ok} of {runs} make demo runs succeeded")
if s:
    print(f"start-up (mission client start -> actions served): median {s['median']:.1f} s, p95 {s['p95']:.1f}, "
          f"min {s['min']:.1f}, max {s['max']:.1f}")
if m:
    print(f"mission: median {m['median']:.1f} s, p95 {m['p95']:.1f}")
print("JSON " + json.dumps({"bench": "demo_repeat", "runs": runs, "succeeded": ok, "startup_s": startups,
                           "startup": s, "mission": m, "exit_codes": [int(c) for c in sys.argv[5].split()]}))
PY
[ "$ok" -eq "$runs" ]
