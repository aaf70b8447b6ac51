# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Frame ids, checked where they enter: parameters at start, input messages per sample.

A frame id names a frame of the TF tree.  tf2 refuses an empty one and one that starts with
``/`` (``BufferCore::validateFrameId``: "frame_ids cannot be empty", "cannot start with a
'/'"), and a transform whose child is its parent (``TF_SELF_TRANSFORM``).  Frame ids are
names (URDF links, REP 105's ``odom``, ``base_link``, ``imu_link``): this package also refuses
whitespace and control characters in them, which no tool could type or show, and more than
:data:`FRAME_ID_MAX` characters.

* Parameters (``fixed_frame``, ``base_frame``, launch_sim's ``frame_id`` and
  ``world_frame_id``) are refused at start, with the reason (:func:`check_frame_id`,
  :func:`check_distinct`).
* An input message's ``frame_id`` is not the node's to refuse (the IMU reading is good): one
  longer than :data:`FRAME_ID_MAX` is cut to that length in every output and counted
  (:func:`bounded`); one that cannot be a ``/tf`` child (empty, ``/...``, the parent itself)
  gets no ``/tf`` transform, counted too (:func:`tf_problem`).
"""

from __future__ import annotations

from auv_attitude.core.params import ConfigError, shown

#: Longest frame id accepted (a frame id is a short name; a megabyte one is a mistake).
FRAME_ID_MAX = 256


def frame_id_problem(frame_id: str) -> str | None:
    """
    Return why ``frame_id`` cannot name a TF frame, or None when it can.

    :param frame_id: the frame id.
    :return: e.g. ``"starts with '/'"``.
    """
    if not frame_id:
        return 'is empty'
    if len(frame_id) > FRAME_ID_MAX:
        return f'has {len(frame_id)} characters, more than the {FRAME_ID_MAX} allowed'
    if frame_id.startswith('/'):
        return "starts with '/' (tf2 frame ids have no leading slash)"
    if any(ch.isspace() or not ch.isprintable() for ch in frame_id):
        return 'holds whitespace or control characters'
    return None


def check_frame_id(name: str, frame_id: str, *, required: bool = True) -> None:
    """
    Refuse a frame-id parameter that cannot name a TF frame.

    :param name: the parameter, e.g. ``'fixed_frame'``.
    :param frame_id: its value.
    :param required: an empty value is refused ('' may mean "none" otherwise).
    :raises ConfigError: naming the parameter and the problem.
    """
    if not frame_id and not required:
        return
    problem = frame_id_problem(frame_id)
    if problem is not None:
        raise ConfigError(f'parameter {name!r}: the frame id {shown(frame_id)} {problem}')


def check_distinct(parent: tuple[str, str], child: tuple[str, str]) -> None:
    """
    Refuse a child frame equal to its parent (tf2's ``TF_SELF_TRANSFORM``).

    :param parent: (parameter name, frame id).
    :param child: (parameter name, frame id).
    :raises ConfigError: naming both parameters.
    """
    if parent[1] == child[1]:
        raise ConfigError(f'parameters {parent[0]!r} and {child[0]!r} are both '
                          f'{shown(parent[1])}: a frame cannot be its own parent')


def bounded(frame_id: str) -> tuple[str, bool]:
    """
    Return an input's frame id cut to :data:`FRAME_ID_MAX` characters, and whether it was cut.

    :param frame_id: the input message's ``frame_id``.
    :return: (the frame id for the outputs, cut).
    """
    if len(frame_id) <= FRAME_ID_MAX:
        return frame_id, False
    return frame_id[:FRAME_ID_MAX], True


def tf_problem(parent: str, child: str) -> str | None:
    """
    Return why ``parent -> child`` cannot go on ``/tf``, or None when it can.

    :param parent: the parent frame (a checked parameter).
    :param child: the child frame (from an input message, already :func:`bounded`).
    :return: the reason, for the warning.
    """
    problem = frame_id_problem(child)
    if problem is not None:
        return f'the frame id {shown(child)} {problem}'
    if child == parent:
        return f'the frame id {shown(child)} is the parent frame itself'
    return None
