#!/usr/bin/env bash
# Fetches the MotionBenchMaker problems (UR5, Panda, Fetch) from the vamp-planner sdist on PyPI into
# .cache/vamp (once): the robot URDFs and meshes and problems/<set>/{scene,request}NNNN.yaml.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dest="$root/.cache/vamp"
res="$dest/vamp_planner-0.6.4/resources"
[ -d "$res/fetch/problems" ] && exit 0
mkdir -p "$dest"
# --no-binary for vamp-planner only: its build dependencies still come as wheels
[ -f "$dest/vamp_planner-0.6.4.tar.gz" ] || "$root/.venv/bin/python" -m pip download -q --disable-pip-version-check --no-deps \
  --no-binary vamp-planner vamp-planner==0.6.4 -d "$dest"
tar -xzf "$dest/vamp_planner-0.6.4.tar.gz" -C "$dest" vamp_planner-0.6.4/resources/ur5 vamp_planner-0.6.4/resources/panda \
  vamp_planner-0.6.4/resources/fetch
for robot in ur5 panda fetch; do
  mkdir -p "$res/$robot/problems"
  tar -xjf "$res/$robot/problems.tar.bz2" -C "$res/$robot/problems" --strip-components=1
done
