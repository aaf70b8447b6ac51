#!/usr/bin/env bash
# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0
#
# Create the project's virtual environment (.venv inside the checkout), install the pinned
# requirements, then this checkout itself in editable mode without dependencies, so that
# .venv/bin/auv-attitude exists (on PATH after `source .venv/bin/activate`) and `dask worker`
# processes started from .venv import auv_attitude.  With ROS 2 Jazzy sourced (rclpy importable
# from a Python 3.12), the venv sees the system packages and the ros-jazzy-* wheels are not
# installed; otherwise they come from PyPI.
#
# The editable install's import hook comes after sys.path, so colcon's install/ tree (on
# PYTHONPATH after `source install/setup.bash`) is still what the installed nodes and
# `colcon test` import.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
venv="$here/.venv"
req="$here/requirements.txt"
stamp="$venv/.installed"

install_command() {
  # --no-build-isolation: the venv's own setuptools (colcon needs it too), nothing downloaded.
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps \
    --no-build-isolation -e "$here"
  "$venv/bin/auv-attitude" --version >/dev/null
}

if [ -f "$stamp" ] && [ "$stamp" -nt "$req" ] && "$venv/bin/python" -c 'import rclpy' 2>/dev/null; then
  # (from / so that the checkout is not on sys.path: the question is what the venv imports)
  if [ ! -x "$venv/bin/auv-attitude" ] || ! (cd / && "$venv/bin/python" -c \
      'import auv_attitude, sys; sys.exit(not auv_attitude.__file__.startswith(sys.argv[1]))' \
      "$here/" 2>/dev/null); then
    echo "setup: installing the auv-attitude command into $venv"
    (cd / && install_command)
  fi
  exit 0
fi

works() { "$1" -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 12) else 1)' 2>/dev/null; }

python=''
ros_sourced=0
if [ -n "${ROS_DISTRO:-}" ] && command -v python3 >/dev/null && works python3 \
    && python3 -c 'import rclpy' 2>/dev/null \
    && case "$(command -v python3)" in "$venv"/*) false ;; *) true ;; esac; then
  python=$(command -v python3)
  ros_sourced=1
else
  for cand in "${AUV_ATTITUDE_PYTHON:-}" python3.12 python3; do
    [ -n "$cand" ] || continue
    path=$(command -v "$cand" || true)
    # Never the interpreter of the venv about to be recreated (make puts .venv/bin on PATH).
    case "$path" in "$venv"/*|'') continue ;; esac
    if works "$path"; then python=$path; break; fi
  done
  if [ -z "$python" ] && command -v pyenv >/dev/null; then
    for cand in "$(pyenv root)"/versions/3.12*/bin/python3.12; do
      if [ -x "$cand" ] && works "$cand"; then python=$cand; break; fi
    done
  fi
fi
if [ -z "$python" ]; then
  echo 'auv_attitude needs Python 3.12 (ROS 2 Jazzy wheels are cp312 only): install python3.12 with' \
       'its venv module (or source ROS 2 Jazzy), or point AUV_ATTITUDE_PYTHON at one, then rerun.' >&2
  exit 1
fi

echo "setup: creating $venv with $python$([ $ros_sourced = 1 ] && echo ' (sourced ROS 2 Jazzy rclpy)')"
rm -rf "$venv"
if [ $ros_sourced = 1 ]; then
  "$python" -m venv --system-site-packages "$venv"
  grep -v '^ros-jazzy-' "$req" > "$venv/requirements-no-ros.txt"
  req_used="$venv/requirements-no-ros.txt"
else
  "$python" -m venv "$venv"
  req_used="$req"
fi
touch "$venv/COLCON_IGNORE"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req_used"
"$venv/bin/python" -c 'import rclpy, sensor_msgs.msg, rosbags, numpy, scipy, numba, mcap, h5py'
(cd / && install_command)
touch "$stamp"
echo "setup: done; the command is $venv/bin/auv-attitude (auv-attitude after source .venv/bin/activate)"
