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
# roslaunch's $(find) of the MoveIt config packages shipped as examples (config/moveit_configs) and of
# example-robot-data, which the venv holds (pip), as a ROS package would be found
for _mf_share in "$_mf_root"/.venv/lib/python3*/site-packages/cmeel.prefix/share/example-robot-data; do
  [ -d "$_mf_share" ] && case ":$ROS_PACKAGE_PATH:" in
    *":$_mf_share:"*) ;;
    *) export ROS_PACKAGE_PATH="${ROS_PACKAGE_PATH:+$ROS_PACKAGE_PATH:}$_mf_share:$_mf_root/config/moveit_configs" ;;
  esac
done
unset _mf_root _mf_share
