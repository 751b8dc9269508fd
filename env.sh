# Source me: `source env.sh` gives this shell the venv and the built workspace.
_ORCHARD_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ -f "$_ORCHARD_ROOT/.venv/bin/activate" ]; then
  # shellcheck disable=SC1091
  VIRTUAL_ENV_DISABLE_PROMPT=1 source "$_ORCHARD_ROOT/.venv/bin/activate"
fi
if [ -f "$_ORCHARD_ROOT/devel/setup.bash" ]; then
  # shellcheck disable=SC1091
  source "$_ORCHARD_ROOT/devel/setup.bash"
fi
export ROS_LOG_DIR="${ROS_LOG_DIR:-$_ORCHARD_ROOT/build/ros_logs}"
export ORCHARD_ROOT="$_ORCHARD_ROOT"
unset _ORCHARD_ROOT
