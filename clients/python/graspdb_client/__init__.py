"""Python client of the graspdb query service (protocol 3, docs/protocol.md).

    from graspdb_client import Client
    with Client("graspdb/query", wait="spin", timeout=1.0) as c:
        for g in c.query("mug", k=5, stable_only=True):
            print(g.grasp_id, g.epsilon, g.joints)

Pure Python over PyPI ``iceoryx2==0.10.0``: ctypes mirrors of the wire types, no build step.
"""

from .client import (
    DEFAULT_SERVICE,
    Client,
    Grasp,
    GraspdbError,
    HandDescription,
    Joint,
    NoServer,
    QueryResult,
    StatusError,
    Timeout,
    TransportError,
    node_config,
    sweep_abandoned_segments,
)
from .wire import PROTOCOL_VERSION

__all__ = [
    "DEFAULT_SERVICE",
    "PROTOCOL_VERSION",
    "Client",
    "Grasp",
    "GraspdbError",
    "HandDescription",
    "Joint",
    "NoServer",
    "QueryResult",
    "StatusError",
    "Timeout",
    "TransportError",
    "node_config",
    "sweep_abandoned_segments",
]
