#!/usr/bin/env bash
# catkin_make in Release, with node relays running the venv's interpreter.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
JOBS="${JOBS:-$(nproc)}"
# catkin_make and its Python helpers must run on Debian's interpreter, not pyenv's.
export PATH="/usr/bin:$PATH"
catkin_make -j"$JOBS" \
  -DCMAKE_BUILD_TYPE=Release \
  -DPYTHON_EXECUTABLE="$ROOT/.venv/bin/python" \
  -DCATKIN_ENABLE_TESTING=ON > "$ROOT/.build.log" 2>&1 || {
    echo "[build] catkin_make failed; last lines of $ROOT/.build.log:" >&2
    tail -40 "$ROOT/.build.log" >&2; exit 1; }
echo "[build] catkin_make: ok (log: .build.log)"
