# Source this file to use the package by hand:  source tools/env.sh
# It puts the venv (made from /usr/bin/python3, seeing Debian's ROS) first on PATH, ahead of
# any pyenv python, and sources the catkin workspace.
_mf_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
export PATH="$_mf_root/.venv/bin:/usr/bin:$PATH"
export VIRTUAL_ENV="$_mf_root/.venv"
if [ -f "$_mf_root/.ws/devel/setup.bash" ]; then
  # shellcheck disable=SC1091
  source "$_mf_root/.ws/devel/setup.bash"
fi
unset _mf_root
