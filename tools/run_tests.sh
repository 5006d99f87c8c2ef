#!/usr/bin/env bash
# The whole suite: ruff, pytest unit tests, and every rostest launch file in test/ros/.
# The rostests run beside pytest (they mostly wait for the simulated cell's real-time motion;
# pytest runs at a lower priority, so the nodes get the CPU when they need it) and print their
# output when both are done. Exits non-zero when a test fails or when no test ran; ends with one
# summary line.
# --rostest-only: the rostests alone.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
passed=0 failed=0 status=0
# The suite's own cache (compiled kernels, ACM, pair tables), new for every run: results must not
# depend on what this machine has cached, nor may tests touch the user's cache.
if [ -z "${MANIPULATION_FRAMEWORK_CACHE:-}" ]; then
  MANIPULATION_FRAMEWORK_CACHE="$(mktemp -d -t mf-test-cache.XXXXXX)"
  trap 'rm -rf "$MANIPULATION_FRAMEWORK_CACHE"' EXIT
fi
export MANIPULATION_FRAMEWORK_CACHE
echo "test cache: $MANIPULATION_FRAMEWORK_CACHE"
mkdir -p .cache
suite_start=$SECONDS

# Every rostest launch file in turn; its last line is "passed failed status".
rostests() {
  local passed=0 failed=0 status=0 launch name out rc start t e f
  for launch in test/ros/*.test; do
    [ -e "$launch" ] || continue
    name=$(basename "$launch")
    echo "=== rostest $name"
    # rostest's time-limit bounds each test node; this bounds the whole launch file (a hung node)
    start=$SECONDS
    out=$(timeout --kill-after=30 1200 rostest --text manipulation_framework "$name" 2>&1)
    rc=$?
    echo "rostest $name: $((SECONDS - start)) s"
    echo "$out" | grep -E 'SUMMARY|RESULT|\* TESTS|\* ERRORS|\* FAILURES|FAILURE|ERROR' | head -n 20
    t=$(echo "$out" | sed -n 's/^ \* TESTS: \([0-9]*\).*/\1/p' | tail -n1)
    e=$(echo "$out" | sed -n 's/^ \* ERRORS: \([0-9]*\).*/\1/p' | tail -n1)
    f=$(echo "$out" | sed -n 's/^ \* FAILURES: \([0-9]*\).*/\1/p' | tail -n1)
    t=${t:-0} e=${e:-0} f=${f:-0}
    # rostest --text exits 0 when its test nodes report failures: the summary decides too.
    if [ $rc -ne 0 ] || [ "$t" -eq 0 ] || [ $((e + f)) -gt 0 ] || grep -q 'RESULT: FAIL' <<<"$out"; then
      status=1
      echo "$out" | tail -n 60
      [ $((e + f)) -eq 0 ] && f=1
    fi
    passed=$((passed + t - e - f)); failed=$((failed + e + f))
  done
  echo "$passed $failed $status"
}

# The rostests' cell (every launch file runs the UR10 cell with acm_samples 300): its caches first,
# so that their nodes start at once (pytest's UR10 tests use the same ones).
echo "=== caches of the rostests' cell"
start=$SECONDS
python tools/warm_cache.py config/cells/ur10/cell.yaml --acm-samples 300 || status=1
echo "caches: $((SECONDS - start)) s"

if [ "${1:-}" != "--rostest-only" ]; then
  echo "=== ruff"
  ruff check --quiet src scripts bench test tools && ruff format --check --quiet src scripts bench test tools || status=1
  rostests > .cache/rostests.out 2>&1 &
  rostests_pid=$!
  echo "=== pytest (the rostests run beside it)"
  start=$SECONDS
  nice -n 10 python -m pytest -q test/unit -p no:cacheprovider --durations=15 --junitxml=.cache/pytest.xml
  rc=$?
  echo "pytest: $((SECONDS - start)) s"
  if [ $rc -ne 0 ]; then status=1; fi
  read -r p f < <(python - <<'PY'
import xml.etree.ElementTree as ET
try:
    s = ET.parse(".cache/pytest.xml").getroot()
    s = s if s.tag == "testsuite" else s[0]
    t, f, e, sk = (int(s.get(k, 0)) for k in ("tests", "failures", "errors", "skipped"))
    print(t - f - e - sk, f + e)
except Exception:
    print(0, 1)
PY
)
  passed=$((passed + p)); failed=$((failed + f))
  wait "$rostests_pid"
else
  rostests > .cache/rostests.out 2>&1
fi
head -n -1 .cache/rostests.out
read -r p f s < <(tail -n 1 .cache/rostests.out)
if ! [[ "${p:-}" =~ ^-?[0-9]+$ && "${f:-}" =~ ^[0-9]+$ && "${s:-}" =~ ^[01]$ ]]; then
  echo "the rostests ended without their summary"
  p=0 f=1 s=1
fi
passed=$((passed + p)); failed=$((failed + f))
[ "$s" -eq 0 ] || status=1

if [ $((passed + failed)) -eq 0 ]; then
  echo "no test ran"
  status=1
fi
echo "suite: $((SECONDS - suite_start)) s"
echo "$passed passed, $failed failed"
exit $status
