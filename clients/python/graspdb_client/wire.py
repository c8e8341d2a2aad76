"""ctypes mirrors of the graspdb wire types, protocol version 3 (docs/protocol.md).

Field order, types and sizes follow the doc's layout tables; ``tests`` in the repository
compare ``ctypes.sizeof``/``offset`` of every field here with the Rust ``offset_of!``.
"""

import ctypes

PROTOCOL_VERSION = 3
NAME_LEN = 64
MAX_K = 32
MAX_JOINTS = 24
MAX_PRESHAPES = 16
MAX_LINKS = 32

FLAG_STABLE_ONLY = 1 << 0
FLAG_APPROACH_CONE = 1 << 1
FLAG_NOTIFY_REPLY = 1 << 2

KIND_GRASPS = 0
KIND_DESCRIBE_HAND = 1

JOINT_REVOLUTE = 0
JOINT_PRISMATIC = 1
JOINT_FIXED = 2

STATUS_NAMES = {
    0: "ok",
    1: "unknown object",
    2: "unknown hand",
    3: "bad request",
    4: "not ready",
    5: "unknown preshape",
    6: "damaged store records (rebuild the store)",
}

# `detail` of a status-6 reply: which stored record is damaged.
DAMAGED_NAMES = {
    1: "the stored grasps of this object and hand",
    2: "the stored model of this hand",
    3: "the stored record of this object",
}

DETAIL_NAMES = {
    1: "version",
    2: "flags",
    3: "object",
    4: "hand",
    5: "preshape",
    6: "k",
    7: "min_epsilon",
    8: "object_translation",
    9: "object_rotation",
    10: "approach_axis",
    11: "approach_max_angle",
    12: "kind",
}

# Service limits every peer states when opening (docs/protocol.md "Service setup").
MAX_CLIENTS = 64
MAX_SERVERS = 4
MAX_NODES = 76
MAX_ACTIVE_REQUESTS_PER_CLIENT = 4
EVENT_MAX_PORTS = 68

Name = ctypes.c_char * NAME_LEN


class _WireStruct(ctypes.Structure):
    """A wire struct: its iceoryx2 type name (``type_name()``, which the iceoryx2 bindings read
    to match the Rust ``#[type_name]``) is ``graspdb::`` and the class name."""

    @classmethod
    def type_name(cls):
        return "graspdb::" + cls.__name__


class QueryRequest(_WireStruct):
    """``graspdb::QueryRequest``: 264 bytes, alignment 8."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("request_id", ctypes.c_uint64),
        ("object", Name),
        ("hand", Name),
        ("preshape", Name),
        ("k", ctypes.c_uint32),
        ("min_epsilon", ctypes.c_float),
        ("object_translation", ctypes.c_float * 3),
        ("object_rotation", ctypes.c_float * 4),
        ("approach_axis", ctypes.c_float * 3),
        ("approach_max_angle", ctypes.c_float),
        ("kind", ctypes.c_uint32),
    ]


class ReplyGrasp(_WireStruct):
    """``graspdb::ReplyGrasp``: 232 bytes, alignment 8."""

    _fields_ = [
        ("grasp_id", ctypes.c_uint64),
        ("rank", ctypes.c_uint32),
        ("preshape_index", ctypes.c_uint32),
        ("preshape", Name),
        ("translation", ctypes.c_float * 3),
        ("rotation", ctypes.c_float * 4),
        ("joints", ctypes.c_float * MAX_JOINTS),
        ("dissimilarity", ctypes.c_float),
        ("epsilon", ctypes.c_float),
        ("stable", ctypes.c_uint32),
        ("contact_count", ctypes.c_uint32),
        ("approach", ctypes.c_float * 3),
    ]


class HandJoint(_WireStruct):
    """``graspdb::HandJoint``: 88 bytes, alignment 4."""

    _fields_ = [
        ("name", Name),
        ("joint_type", ctypes.c_uint32),
        ("lower", ctypes.c_float),
        ("upper", ctypes.c_float),
        ("mimic", ctypes.c_int32),
        ("mimic_multiplier", ctypes.c_float),
        ("mimic_offset", ctypes.c_float),
    ]


class HandDescription(_WireStruct):
    """``graspdb::HandDescription``: 5328 bytes, alignment 4."""

    _fields_ = [
        ("name", Name),
        ("root_link", Name),
        ("joint_count", ctypes.c_uint32),
        ("preshape_count", ctypes.c_uint32),
        ("link_count", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("joints", HandJoint * MAX_JOINTS),
        ("preshapes", Name * MAX_PRESHAPES),
        ("links", Name * MAX_LINKS),
    ]


class ReplyBody(ctypes.Union):
    """``graspdb::ReplyBody``: grasps (kind 0) or a hand description (kind 1)."""

    _fields_ = [
        ("grasps", ReplyGrasp * MAX_K),
        ("hand", HandDescription),
    ]


class QueryReply(_WireStruct):
    """``graspdb::QueryReply``: 7488 bytes, alignment 8."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("status", ctypes.c_uint32),
        ("request_id", ctypes.c_uint64),
        ("generation", ctypes.c_uint64),
        ("detail", ctypes.c_uint32),
        ("count", ctypes.c_uint32),
        ("matched", ctypes.c_uint32),
        ("joint_count", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("store_id", ctypes.c_uint8 * 16),
        ("body", ReplyBody),
    ]


def encode_name(name, field):
    """The bytes of ``name`` for a 64-byte name field; ValueError naming ``field`` when it does
    not fit (at most 63 bytes of UTF-8, no NUL)."""
    b = name.encode("utf-8")
    if len(b) >= NAME_LEN or b"\0" in b:
        raise ValueError(f"{field}: `{name}` is longer than {NAME_LEN - 1} bytes or has a NUL")
    return b


def decode_name(raw):
    """A name field's text: up to the first NUL (bytes after it are ignored)."""
    b = bytes(raw)
    end = b.find(b"\0")
    return b[: end if end >= 0 else len(b)].decode("utf-8", errors="replace")


def layout():
    """``{type: {field: (offset, size)}}`` of every mirrored struct (for the layout test)."""
    out = {}
    for t in (QueryRequest, QueryReply, ReplyGrasp, HandDescription, HandJoint):
        out[t.__name__] = {
            name: (getattr(t, name).offset, getattr(t, name).size) for name, _ in t._fields_
        }
        out[t.__name__]["__size__"] = (ctypes.sizeof(t), ctypes.alignment(t))
    return out
