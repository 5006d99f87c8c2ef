#!/usr/bin/env bash
# Prints, one per line, the packages of interfaces/ that the system lacks: those the workspace
# must build. The system has <pkg> when <prefix>/share/<pkg>/package.xml exists for a prefix in
# MF_SYSTEM_PREFIXES (colon-separated; default /usr:/opt/ros/noetic, where Debian's ROS packages
# and an /opt/ros install put them; set but empty: no system prefix, so every package is printed).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
IFS=: read -r -a prefixes <<< "${MF_SYSTEM_PREFIXES-/usr:/opt/ros/noetic}"
for dir in "$root"/interfaces/*/; do
  [ -f "$dir/package.xml" ] || continue
  pkg="$(basename "$dir")"
  found=0
  for prefix in "${prefixes[@]}"; do
    if [ -n "$prefix" ] && [ -f "$prefix/share/$pkg/package.xml" ]; then
      found=1
      break
    fi
  done
  if [ "$found" -eq 0 ]; then echo "$pkg"; fi
done
