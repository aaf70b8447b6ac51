# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Names shared by the bag writer, reader and recovery: errors, results, constants, typestore.

The message helpers (:func:`message_class`, :func:`type_hash`, :func:`serialize`,
:func:`deserialize`) use rosbags' ``Stores.ROS2_JAZZY`` typestore, whose RIHS01 hashes equal
those Jazzy's rclpy advertises.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.typesys import get_typestore, Stores

#: Storage plugins, the first is the default (as on Jazzy).
STORAGES = ('mcap', 'sqlite3')
#: Suffix of a bag directory that is being written, or whose writer was killed.
PARTIAL_SUFFIX = '.partial'
#: The human-readable note inside a bag that is not (known to be) complete.
INCOMPLETE_FILE = 'INCOMPLETE.txt'
#: ``custom_data`` keys written by :meth:`BagWriter.close`.
KEY_COMPLETE = 'auv_attitude.complete'
KEY_REASON = 'auv_attitude.reason'
#: ``custom_data`` key that :func:`bag_info` gives a killed recording: what was recovered.
KEY_RECOVERY = 'auv_attitude.recovery'
#: rosbag2 metadata version written (Jazzy).
METADATA_VERSION = 9
#: Storage file extension of each storage plugin.
EXTENSIONS = {'mcap': '.mcap', 'sqlite3': '.db3'}

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

# rmw's "infinite" duration, as rosbag2 records the QoS of discovered publishers.
_INFINITE = QosTime(9223372036, 854775807)
_RELIABILITY = {'reliable': QosReliability.RELIABLE, 'best_effort': QosReliability.BEST_EFFORT}
_DURABILITY = {'volatile': QosDurability.VOLATILE,
               'transient_local': QosDurability.TRANSIENT_LOCAL}
_QOS_ALIASES = {'reliable': 'reliable/volatile', 'best_effort': 'best_effort/volatile',
                'transient_local': 'reliable/transient_local'}


class BagError(RuntimeError):
    """A bag cannot be written or read; the message names the bag and the problem."""


class IncompleteBagError(BagError):
    """
    A bag is refused because it is incomplete; reading it with ``allow_incomplete`` would work.

    ``str()`` says how from Python (``read_raw(..., allow_incomplete=True)``); a command line
    says it with its own option: :meth:`hint`.
    """

    def __init__(self, what: str, *, path, read=None) -> None:
        """
        Describe the refusal.

        :param what: the sentence that names the bag and why it is incomplete.
        :param path: the bag refused.
        :param read: what to read instead (a killed recording's ``.partial``), default path.
        """
        self.what = what
        self.path = Path(path)
        self.read = Path(read) if read is not None else self.path
        super().__init__(f"{what}; read_raw('{self.read}', allow_incomplete=True) reads what "
                         'it holds')

    def hint(self, option: str = '--allow-incomplete') -> str:
        """
        Return the refusal with the command-line option that reads the bag anyway.

        :param option: e.g. ``'--allow-incomplete'`` or ``'allow_incomplete:=true'``.
        :return: one line.
        """
        where = f'give {self.read} and ' if self.read != self.path else ''
        return f'{self.what}; {where}pass {option} to read what it holds'


def clip(text: str, limit: int = 200) -> str:
    """
    Return ``text`` cut to ``limit`` characters (with its length) for a message.

    :param text: e.g. a reason read from a bag's metadata, a topic name given by a user.
    :param limit: longest text kept.
    :return: the text, or its start followed by ``... (N characters)``.
    """
    text = str(text)
    return text if len(text) <= limit else f'{text[:limit]}... ({len(text)} characters)'


@dataclasses.dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    msgtype: str  #: e.g. ``'sensor_msgs/msg/Imu'``
    count: int    #: messages in the bag


@dataclasses.dataclass(frozen=True)
class BagInfo:
    """What :func:`bag_info` found in a bag."""

    path: Path                   #: the bag directory
    storage: str                 #: ``'mcap'`` or ``'sqlite3'``
    topics: dict[str, TopicInfo]  #: by fully qualified topic name
    start_ns: int                #: bag time of the first message, ns (0 without messages)
    end_ns: int                  #: bag time of the last message, ns (0 without messages)
    custom: dict[str, str]       #: metadata ``custom_data``
    complete: bool               #: False when the recording is marked or known incomplete
    #: offered QoS of each topic's publishers as :func:`parse_qos` reads it (``qos_words``),
    #: ``''`` for a topic recorded without profiles
    qos: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def message_count(self) -> int:
        """Return the number of messages on all topics."""
        return sum(t.count for t in self.topics.values())


def check_type(msgtype: str, what: str = '') -> None:
    """
    Refuse a message type that is not in the Jazzy typestore.

    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :param what: prefix of the error message (which bag, which topic).
    :raises BagError: when the type is unknown.
    """
    if msgtype not in TYPESTORE.fielddefs:
        raise BagError(f'{what}message type {clip(repr(msgtype), 100)} is not in the ROS 2 '
                       'Jazzy typestore of rosbags (expected a name like sensor_msgs/msg/Imu)')


def final_name(directory: Path) -> str:
    """
    Return the bag name of a bag directory, without the ``.partial`` suffix.

    :param directory: ``<name>`` or ``<name>.partial``.
    :return: ``<name>``, which also names the storage file (``<name>.mcap``).
    """
    name = directory.name
    return name[:-len(PARTIAL_SUFFIX)] if name.endswith(PARTIAL_SUFFIX) else name


def first_line(path: Path) -> str:
    """
    Return the first line of a text file, or ``''`` when it is missing or empty.

    :param path: e.g. a bag's ``INCOMPLETE.txt``.
    :return: the line, without its newline.
    """
    try:
        return path.read_text(encoding='utf-8', errors='replace').splitlines()[0]
    except (OSError, IndexError):
        return ''


def message_class(msgtype: str):
    """
    Return the rosbags typestore class of a message type, for building messages.

    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :return: the class (fields as in the .msg definition, numpy arrays for float arrays).
    :raises BagError: when the type is not in the Jazzy typestore.
    """
    check_type(msgtype)
    return TYPESTORE.types[msgtype]


def type_hash(msgtype: str) -> str:
    """
    Return the RIHS01 type description hash of a Jazzy message type.

    It equals ``rclpy`` ``TopicEndpointInfo.topic_type_hash`` for the same type on Jazzy.

    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :return: ``'RIHS01_<64 hex digits>'``.
    :raises BagError: when the type is not in the Jazzy typestore.
    """
    check_type(msgtype)
    return TYPESTORE.hash_rihs01(msgtype)


def deserialize(raw: bytes, msgtype: str):
    """
    Decode CDR bytes into a rosbags typestore message.

    :param raw: CDR bytes (as rclpy serialises and bags store).
    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :return: the message object.
    :raises BagError: unknown type, or bytes that are not a message of that type.
    """
    check_type(msgtype)
    try:
        return TYPESTORE.deserialize_cdr(bytes(raw), msgtype)
    except Exception as err:  # rosbags raises several kinds on bad bytes
        raise BagError(f'cannot decode {len(raw)} bytes as {msgtype}: {err}') from err


def serialize(msg, msgtype: str) -> bytes:
    """
    Encode a rosbags typestore message as CDR bytes (as rclpy does, up to alignment padding).

    :param msg: a message object of :func:`message_class` ``(msgtype)``.
    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :return: CDR bytes.
    :raises BagError: unknown type, or a message that does not fit the type.
    """
    check_type(msgtype)
    try:
        return bytes(TYPESTORE.serialize_cdr(msg, msgtype))
    except Exception as err:  # rosbags raises several kinds on a bad message
        raise BagError(f'cannot encode {type(msg).__name__} as {msgtype}: {err}') from err


def tf_message(transforms: list[bytes]) -> bytes:
    """
    Wrap serialised geometry_msgs/TransformStamped messages into one tf2_msgs/TFMessage.

    rclpy cannot build a TFMessage without tf2_msgs (not among the PyPI wheels); rosbags'
    typestore knows the type, so the offline replay writes ``/tf`` through it.

    :param transforms: CDR bytes of each TransformStamped (as rclpy serialises them).
    :return: CDR bytes of the TFMessage.
    """
    tf_class = message_class('tf2_msgs/msg/TFMessage')
    items = [deserialize(raw, 'geometry_msgs/msg/TransformStamped') for raw in transforms]
    return serialize(tf_class(transforms=items), 'tf2_msgs/msg/TFMessage')


def parse_qos(qos: str) -> list[Qos]:
    """
    Turn a compact QoS description into rosbag2 ``offered_qos_profiles``.

    ``qos`` lists one profile per publisher, comma separated, each ``reliability/durability``
    with ``reliable`` or ``best_effort`` and ``volatile`` or ``transient_local``; the
    shorthands ``reliable``, ``best_effort`` and ``transient_local`` (reliable) are accepted;
    ``''`` records no profile.  History, depth and the durations are recorded as rosbag2
    records discovered publishers (history unknown, depth 0, infinite durations, automatic
    liveliness): only reliability and durability matter to ``ros2 bag play``.

    :param qos: e.g. ``'reliable/volatile'`` or ``'reliable/transient_local'``.
    :return: the profiles.
    :raises BagError: on a word it does not know.
    """
    out = []
    for item in (x.strip() for x in qos.split(',')):
        if not item:
            continue
        rel, _, dur = _QOS_ALIASES.get(item, item).partition('/')
        if rel not in _RELIABILITY or dur not in _DURABILITY:
            raise BagError(f'QoS {item!r} not understood: expected reliable|best_effort/'
                           'volatile|transient_local, comma separated')
        out.append(Qos(QosHistory.UNKNOWN, 0, _RELIABILITY[rel], _DURABILITY[dur], _INFINITE,
                       _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False))
    return out


_RELIABILITY_WORDS = {1: 'reliable', 2: 'best_effort', 'reliable': 'reliable',
                      'best_effort': 'best_effort'}
_DURABILITY_WORDS = {1: 'transient_local', 2: 'volatile', 'transient_local': 'transient_local',
                     'volatile': 'volatile'}


def qos_words(profiles) -> str:
    """
    Return the compact description (:func:`parse_qos`) of offered QoS profiles.

    :param profiles: rosbags ``Qos`` objects, or the mappings of a ``metadata.yaml`` /
        mcap channel (``reliability`` and ``durability`` as numbers or words).
    :return: e.g. ``'reliable/transient_local'``, one entry per profile, comma separated;
        a policy other than these two (system default, unknown) reads as reliable / volatile,
        what ``ros2 bag play`` offers then.
    """
    out = []
    for prof in profiles or ():
        if isinstance(prof, dict):
            rel, dur = prof.get('reliability'), prof.get('durability')
        else:
            rel, dur = getattr(prof, 'reliability', None), getattr(prof, 'durability', None)
        rel = getattr(rel, 'value', rel)
        dur = getattr(dur, 'value', dur)
        out.append(f'{_RELIABILITY_WORDS.get(rel, "reliable")}/'
                   f'{_DURABILITY_WORDS.get(dur, "volatile")}')
    return ','.join(out)


def qos_words_of_text(text) -> str:
    """
    Return :func:`qos_words` of profiles serialised as rosbag2 stores them (YAML text).

    :param text: the ``offered_qos_profiles`` string of an mcap channel or a sqlite3 topic.
    :return: the compact description, ``''`` when there is none or it cannot be read.
    """
    import yaml
    if not text or not isinstance(text, str):
        return ''
    try:
        tree = yaml.safe_load(text)
    except yaml.YAMLError:
        return ''
    return qos_words([p for p in tree if isinstance(p, dict)]) if isinstance(tree, list) else ''
