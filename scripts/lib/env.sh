# shellcheck shell=bash
# Sourced by scripts/roboat and scripts/test: makes ./.venv on first use (or when a pinned file or a
# package's manifest changed), then exports what the ROS 2 wheels need. Nobody has to `source` anything.
#
# Why a stamp: a second call with nothing changed must start in about a second, so the expensive
# pip step runs only when requirements.txt, constraints.txt or a package's setup.py/package.xml change.
# Python sources are installed editable (like colcon --symlink-install), so code edits need no reinstall.

ROBOAT_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
ROBOAT_VENV="${ROBOAT_VENV:-$ROBOAT_ROOT/.venv}"
export ROBOAT_ROOT ROBOAT_VENV

roboat_die() { echo "roboat: $*" >&2; exit 2; }

roboat_python() {
  # The ROS 2 Jazzy wheels are built for CPython 3.11 (cp311) only.
  local py
  for py in "${ROBOAT_PYTHON:-}" python3.11 python3; do
    [ -n "$py" ] || continue
    command -v "$py" >/dev/null 2>&1 || continue
    if "$py" -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' 2>/dev/null; then
      echo "$py"; return 0
    fi
  done
  roboat_die "needs CPython 3.11 (the ROS 2 Jazzy wheels are cp311); set ROBOAT_PYTHON to one"
}

roboat_packages() { ls -d "$ROBOAT_ROOT"/ros2_ws/src/*/ 2>/dev/null | sed 's:/$::'; }

roboat_stamp() {
  {
    cat "$ROBOAT_ROOT/requirements.txt" "$ROBOAT_ROOT/constraints.txt" "$ROBOAT_ROOT/scripts/lib/env.sh"
    local pkg
    for pkg in $(roboat_packages); do
      echo "$pkg"; cat "$pkg/setup.py" "$pkg/package.xml"
      ls "$pkg/config" 2>/dev/null || true
    done
  } | sha256sum | cut -d' ' -f1
}

roboat_link_ament_index() {
  # What colcon --symlink-install would put under the install prefix: the ament resource marker,
  # package.xml and the config directory, so ament_index_python finds every package in the venv.
  local pkg name share
  mkdir -p "$ROBOAT_VENV/share/ament_index/resource_index/packages"
  for pkg in $(roboat_packages); do
    name="$(basename "$pkg")"
    share="$ROBOAT_VENV/share/$name"
    rm -rf "$share"; mkdir -p "$share"
    touch "$ROBOAT_VENV/share/ament_index/resource_index/packages/$name"
    ln -s "$pkg/package.xml" "$share/package.xml"
    if [ -d "$pkg/config" ]; then ln -s "$pkg/config" "$share/config"; fi
  done
}

roboat_setup() {
  local want have py
  want="$(roboat_stamp)"
  have="$(cat "$ROBOAT_VENV/.roboat-stamp" 2>/dev/null || true)"
  [ "$want" = "$have" ] && return 0
  mkdir -p "$(dirname "$ROBOAT_VENV")"
  # One setup at a time, even when ./scripts/test and ./scripts/roboat start together.
  exec {setup_fd}>"$ROBOAT_VENV.lock"
  flock "$setup_fd"
  have="$(cat "$ROBOAT_VENV/.roboat-stamp" 2>/dev/null || true)"
  if [ "$want" != "$have" ]; then
    echo "roboat: setting up $ROBOAT_VENV (first use or pinned files changed) ..." >&2
    py="$(roboat_python)"
    [ -x "$ROBOAT_VENV/bin/python" ] || "$py" -m venv "$ROBOAT_VENV" || roboat_die "could not create $ROBOAT_VENV"
    "$ROBOAT_VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
      -r "$ROBOAT_ROOT/requirements.txt" -c "$ROBOAT_ROOT/constraints.txt" >&2 \
      || roboat_die "pip install of requirements.txt failed (see above)"
    local pkg
    for pkg in $(roboat_packages); do
      "$ROBOAT_VENV/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps \
        --no-build-isolation -e "$pkg" >&2 || roboat_die "installing $(basename "$pkg") failed"
    done
    roboat_link_ament_index
    echo "$want" > "$ROBOAT_VENV/.roboat-stamp"
    echo "roboat: environment ready" >&2
  fi
  flock -u "$setup_fd"; exec {setup_fd}>&-
}

roboat_pick_domain() {
  # A free ROS_DOMAIN_ID, held by an flock for the life of this process and its children, so that
  # concurrent runs and test sessions on one machine never share a DDS domain. The Python side
  # (roboat_runtime.domain) uses the same lock files.
  [ -n "${ROS_DOMAIN_ID:-}" ] && return 0
  local dir="${ROBOAT_DOMAIN_LOCK_DIR:-/tmp/roboat-domain-locks}" id start i
  mkdir -p "$dir"
  start=$(( ($$ % 100) + 1 ))
  for i in $(seq 0 99); do
    id=$(( ((start + i - 1) % 100) + 1 ))
    exec {ROBOAT_DOMAIN_FD}>"$dir/$id.lock"
    if flock -n "$ROBOAT_DOMAIN_FD"; then
      export ROS_DOMAIN_ID="$id" ROBOAT_DOMAIN_LOCKED=1
      return 0
    fi
    exec {ROBOAT_DOMAIN_FD}>&-
  done
  roboat_die "no free ROS_DOMAIN_ID in 1..100 (all locked under $dir)"
}

roboat_env() {
  roboat_setup
  export VIRTUAL_ENV="$ROBOAT_VENV"
  export PATH="$ROBOAT_VENV/bin:$PATH"
  export AMENT_PREFIX_PATH="$ROBOAT_VENV"
  export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
  # Every DDS packet stays on this machine.
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  export ROS_STATIC_PEERS=""
  export ROS_HOME="${ROS_HOME:-$ROBOAT_ROOT/.ros}"
  export ROS_LOG_DIR="${ROS_LOG_DIR:-$ROS_HOME/log}"
  export PYTHONUNBUFFERED=1
  roboat_pick_domain
}
