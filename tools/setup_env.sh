#!/usr/bin/env bash
# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0
#
# Create the project's virtual environment (.venv inside the checkout) and install the pinned
# requirements.  With ROS 2 Jazzy sourced (rclpy importable from a Python 3.12), the venv sees the
# system packages and the ros-jazzy-* wheels are not installed; otherwise they come from PyPI.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
venv="$here/.venv"
req="$here/requirements.txt"
stamp="$venv/.installed"

if [ -f "$stamp" ] && [ "$stamp" -nt "$req" ] && "$venv/bin/python" -c 'import rclpy' 2>/dev/null; then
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
touch "$stamp"
echo 'setup: done'
