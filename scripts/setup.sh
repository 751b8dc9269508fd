#!/usr/bin/env bash
# Installs what is missing, and nothing else: Debian's ROS 1 packages, then a venv
# (from /usr/bin/python3, --system-site-packages so rospy/cv_bridge stay visible)
# with the pinned Python requirements. Idempotent: a second run takes about a second.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"

mapfile -t DEB_PACKAGES < <(grep -v '^\s*#' "$ROOT/scripts/debian-packages.txt" | tr -s ' \t' '\n' | sed '/^$/d')

missing=()
for pkg in "${DEB_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'ok installed' || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] installing ${#missing[@]} Debian packages: ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq "${missing[@]}" > "$ROOT/.apt-install.log" 2>&1 || {
    echo "[setup] apt-get install failed; see $ROOT/.apt-install.log" >&2; tail -20 "$ROOT/.apt-install.log" >&2; exit 1; }
else
  echo "[setup] Debian packages: all ${#DEB_PACKAGES[@]} present"
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "[setup] creating venv $VENV"
  /usr/bin/python3 -m venv --system-site-packages "$VENV"
fi
want="$(cat "$ROOT/requirements.txt" "$ROOT/constraints.txt" | sha256sum | cut -d' ' -f1)"
have="$(cat "$VENV/.requirements.sha256" 2>/dev/null || true)"
if [ "$want" != "$have" ]; then
  echo "[setup] installing Python requirements into the venv"
  PIP_DISABLE_PIP_VERSION_CHECK=1 "$VENV/bin/pip" install -q -r "$ROOT/requirements.txt" -c "$ROOT/constraints.txt" 2> >(grep -v "is ignored: it is neither" >&2)
  echo "$want" > "$VENV/.requirements.sha256"
else
  echo "[setup] Python requirements: up to date"
fi
