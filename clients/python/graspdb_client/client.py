"""The graspdb query client over iceoryx2 (PyPI ``iceoryx2==0.10.0``), written from
docs/protocol.md: the same services, limits, type names and wake-up events as the Rust client.
"""

import ctypes
import math
import os
import stat
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import iceoryx2 as iox2

from . import wire

DEFAULT_SERVICE = "graspdb/query"

#: How long a shared-memory segment may stay empty before it counts as abandoned by a creator
#: killed between ``shm_open`` and ``ftruncate`` (the Rust client's ``ABANDONED_AFTER``).
ABANDONED_AFTER = 2.0


def node_config(config=None):
    """The iceoryx2 config of a graspdb client node: ``config`` (default iceoryx2's global one)
    with the dead-node cleanup at node creation and destruction turned off, in place.

    Why (docs/protocol.md, "Client nodes"): in iceoryx2 0.10 that cleanup opens the dynamic
    segment of every service a dead node had joined, and opening one whose creator was killed
    between ``shm_open`` and ``ftruncate`` retries without bound: a robot's connect would hang
    on the debris of any killed peer. The server reclaims dead nodes instead."""
    if config is None:
        config = iox2.config.global_config()  # a copy: the global one is not changed
    config.global_cfg.node.cleanup_dead_nodes_on_creation = False
    config.global_cfg.node.cleanup_dead_nodes_on_destruction = False
    return config


def sweep_abandoned_segments(prefix: str, shm_dir: str = "/dev/shm") -> int:
    """Removes the empty shared-memory segments of the iceoryx2 namespace ``prefix`` that are
    older than ``ABANDONED_AFTER`` (what a creator killed inside segment creation leaves;
    nothing can map an empty segment). Waits while younger empty ones exist, for at most
    ``ABANDONED_AFTER`` and a little: a live creator sizes its segment within microseconds.
    Returns how many it removed; does nothing where ``shm_dir`` does not exist."""
    removed = 0
    start = time.monotonic()
    while True:
        young = 0
        try:
            names = os.listdir(shm_dir)
        except OSError:
            return removed
        for name in names:
            if not name.startswith(prefix):
                continue
            path = os.path.join(shm_dir, name)
            try:
                st = os.lstat(path)  # the entry itself, never a link's target
            except OSError:
                continue
            if not stat.S_ISREG(st.st_mode) or st.st_size != 0:
                continue
            if time.time() - st.st_mtime < ABANDONED_AFTER:
                young += 1
                continue
            try:
                os.remove(path)
                removed += 1
            except OSError:
                pass
        if young == 0 or time.monotonic() - start > ABANDONED_AFTER + 0.5:
            return removed
        time.sleep(0.02)


class GraspdbError(Exception):
    """Base of every error of this package."""


class TransportError(GraspdbError):
    """The service could not be reached: no server, a timeout, or an iceoryx2 failure."""


class NoServer(TransportError):
    """No query server is running on the service."""


class Timeout(TransportError):
    """No reply within the client's timeout."""


class StatusError(GraspdbError):
    """The server refused the request: ``status`` (and in ``detail``, for status 3 the field,
    for status 6 the damaged record)."""

    def __init__(self, status: int, detail: int, request_id: int):
        self.status = status
        self.detail = detail
        self.request_id = request_id
        what = wire.STATUS_NAMES.get(status, f"status {status}")
        if status == 3 and detail:
            what += f": field {wire.DETAIL_NAMES.get(detail, detail)}"
        elif status == 6 and detail:
            what += f": {wire.DAMAGED_NAMES.get(detail, detail)}"
        super().__init__(what)


@dataclass(frozen=True)
class Joint:
    name: str
    #: "revolute" (rad), "prismatic" (m) or "fixed" (always 0).
    joint_type: str
    lower: float
    upper: float
    #: Name of the joint this one follows (value = multiplier · leader + offset), or None.
    mimic: Optional[str] = None
    mimic_multiplier: float = 0.0
    mimic_offset: float = 0.0


@dataclass(frozen=True)
class HandDescription:
    name: str
    #: The hand's base link: the frame whose pose a grasp carries.
    root_link: str
    #: In wire order (the order of joint values in a reply).
    joints: Tuple[Joint, ...]
    #: In wire order (a grasp's ``preshape_index`` indexes this).
    preshapes: Tuple[str, ...]
    links: Tuple[str, ...]
    generation: int
    #: The served store's identity (see ``QueryResult.store_id``).
    store_id: Optional[str] = None

    @property
    def joint_names(self) -> List[str]:
        return [j.name for j in self.joints]


@dataclass(frozen=True)
class Grasp:
    #: preshape_index · 2**32 + position in that preshape's stored list (docs/protocol.md).
    grasp_id: int
    rank: int
    preshape: str
    preshape_index: int
    #: World ← hand base link.
    translation: Tuple[float, float, float]
    #: ``(x, y, z, w)``, w ≥ 0.
    rotation: Tuple[float, float, float, float]
    #: Joint name → value, in the hand's joint order.
    joints: Dict[str, float]
    dissimilarity: float
    epsilon: float
    stable: bool
    contact_count: int
    #: Unit approach direction in the world.
    approach: Tuple[float, float, float]


@dataclass(frozen=True)
class QueryResult:
    """The grasps of one query (iterable, indexable, ``len``), with where they came from."""

    grasps: Tuple[Grasp, ...]
    #: Grasps that passed the filters in total (≥ len).
    matched: int
    generation: int
    hand: str
    #: The hand's base link: the frame each grasp pose places.
    hand_base_link: str
    #: The served store's identity, a hyphenated UUID as ``graspdb list --json`` prints it
    #: (``xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx``), or None when the reply carries none (all zero).
    store_id: Optional[str] = None

    def __iter__(self):
        return iter(self.grasps)

    def __len__(self):
        return len(self.grasps)

    def __getitem__(self, i):
        return self.grasps[i]


def store_id_text(raw) -> Optional[str]:
    """The wire's 16 ``store_id`` bytes as the hyphenated UUID graspdb prints (bytes in order,
    lowercase hex, grouped 8-4-4-4-12), or None for all zero (a server with nothing loaded)."""
    b = bytes(raw)
    if not any(b):
        return None
    h = b.hex()
    return f"{h[0:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}"


def _f(v) -> float:
    # f32 values widened exactly; JSON prints them like Rust's `f32 as f64`.
    return float(v)


class Client:
    """A connection to a graspdb query endpoint. One request in flight at a time.

    ``wait``: ``"spin"`` busy-polls for the reply; ``"block"`` sleeps on the client's reply
    event; ``"hybrid"`` spins 20 µs, then blocks. In every mode the client notifies the server's
    ``wake-server`` event after sending, since it cannot know whether the server sleeps
    (``notify_server=False`` skips that, for a server known to spin).

    ``config``: an iceoryx2 ``Config`` (a deployment's own, or a private namespace: another
    ``global_cfg.prefix``); default iceoryx2's global one. Its dead-node cleanup flags are
    turned off (``node_config``), and the client never cleans up dead nodes itself.
    """

    def __init__(
        self,
        service: str = DEFAULT_SERVICE,
        wait: str = "spin",
        timeout: float = 1.0,
        notify_server: bool = True,
        config=None,
    ):
        if wait not in ("spin", "block", "hybrid"):
            raise ValueError(f"wait: `{wait}` is not spin, block or hybrid")
        self.service = service
        self.wait = wait
        self.timeout = float(timeout)
        self.notify_server = notify_server
        self.hybrid_spin = 20e-6
        self._next_id = 1
        self._hands: Dict[str, HandDescription] = {}
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self._config = node_config(config)
        self._prefix = self._config.global_cfg.prefix.to_string()
        sweep_abandoned_segments(self._prefix)
        self._node = (
            iox2.NodeBuilder.new()
            .config(self._config)
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        self._ports = None
        self._open()

    # -- connection -------------------------------------------------------------------------

    def _event(self, name: str):
        return (
            self._node.service_builder(iox2.ServiceName.new(name))
            .event()
            .max_notifiers(wire.EVENT_MAX_PORTS)
            .max_listeners(wire.EVENT_MAX_PORTS)
            .max_nodes(wire.MAX_NODES)
            .open_or_create()
        )

    def _open(self):
        self._ports = None
        # No dead-node cleanup here (it can wait without bound on a killed peer's debris; the
        # server reclaims dead nodes). Debris on the way to the services is swept, within a
        # bound.
        sweep_abandoned_segments(self._prefix)
        try:
            svc = (
                self._node.service_builder(iox2.ServiceName.new(self.service))
                .request_response(wire.QueryRequest, wire.QueryReply)
                .max_clients(wire.MAX_CLIENTS)
                .max_servers(wire.MAX_SERVERS)
                .max_nodes(wire.MAX_NODES)
                .max_active_requests_per_client(wire.MAX_ACTIVE_REQUESTS_PER_CLIENT)
                .max_loaned_requests(2)
                .max_response_buffer_size(2)
                .max_borrowed_responses_per_pending_response(2)
                .enable_safe_overflow_for_requests(False)
                .enable_safe_overflow_for_responses(False)
                .open_or_create()
            )
            client = (
                svc.client_builder()
                .max_active_requests(wire.MAX_ACTIVE_REQUESTS_PER_CLIENT)
                .create()
            )
            wake_server = self._event(f"{self.service}/wake-server").notifier_builder().create()
            # Our own reply event, created before the first request (docs/protocol.md).
            reply_event = f"{self.service}/reply/{client.id.value:032x}"
            wake_me = self._event(reply_event).listener_builder().create()
        except Exception as e:
            raise TransportError(f"cannot open `{self.service}`: {e!r}") from e
        self._ports = (svc, client, wake_server, wake_me)

    def close(self):
        """Releases the ports and the node (also done when the object is collected)."""
        self._ports = None
        self._node = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- requests ---------------------------------------------------------------------------

    def request(self, req: wire.QueryRequest) -> wire.QueryReply:
        """Sends a raw request and returns a copy of the raw reply (any status). Reconnects
        once when the request finds no server or its reply is lost."""
        req.version = wire.PROTOCOL_VERSION
        req.request_id = self._next_id
        self._next_id += 1
        if self._ports is None:
            self._open()
        reply = self._attempt(req)
        if reply is None:
            self._open()
            reply = self._attempt(req)
        if reply is None:
            raise NoServer(f"no query server is running on `{self.service}`")
        if reply.request_id != req.request_id:
            raise TransportError(
                f"reply for request {reply.request_id}, expected {req.request_id}"
            )
        return reply

    def _attempt(self, req: wire.QueryRequest) -> Optional[wire.QueryReply]:
        _svc, client, wake_server, wake_me = self._ports
        blocking = self.wait != "spin"
        if blocking:
            req.flags |= wire.FLAG_NOTIFY_REPLY
        try:
            pending = client.loan_uninit().write_payload(req).send()
        except Exception as e:
            self._ports = None
            raise TransportError(f"sending to `{self.service}`: {e!r}") from e
        if pending.number_of_server_connections == 0:
            return None
        if self.notify_server or self.wait == "block":
            wake_server.notify()
        start = time.perf_counter()
        spins = 0
        tick = iox2.Duration.from_millis(10)
        while True:
            response = pending.receive()
            if response is not None:
                # Copy out of shared memory, then release the sample.
                reply = wire.QueryReply.from_buffer_copy(response.payload().contents)
                response.delete()
                pending.delete()
                return reply
            elapsed = time.perf_counter() - start
            if elapsed > self.timeout:
                pending.delete()
                self._ports = None
                raise Timeout(f"no reply from `{self.service}` within {self.timeout} s")
            spins += 1
            if blocking and (self.wait == "block" or elapsed > self.hybrid_spin):
                left = max(self.timeout - elapsed, 0.0)
                wake_me.timed_wait(
                    tick if left > 0.01 else iox2.Duration.from_secs_f64(left)
                )
            # A request the server dropped without a reply: only a disconnect seen before a
            # last empty receive means none is coming (as in the Rust client).
            if spins % 256 == 0 and not pending.is_connected:
                response = pending.receive()
                if response is None:
                    pending.delete()
                    return None
                reply = wire.QueryReply.from_buffer_copy(response.payload().contents)
                response.delete()
                pending.delete()
                return reply

    def describe_hand(self, hand: Optional[str] = None) -> HandDescription:
        """The hand's joints (names, types, limits, couplings), preshapes and links in wire
        order; ``None`` = the server's default hand."""
        req = wire.QueryRequest()
        req.kind = wire.KIND_DESCRIBE_HAND
        req.hand = wire.encode_name(hand or "", "hand")
        rep = self.request(req)
        if rep.status != 0:
            raise StatusError(rep.status, rep.detail, rep.request_id)
        h = rep.body.hand
        joints = h.joints[: min(h.joint_count, wire.MAX_JOINTS)]
        names = [wire.decode_name(j.name) for j in joints]
        desc = HandDescription(
            name=wire.decode_name(h.name),
            root_link=wire.decode_name(h.root_link),
            joints=tuple(
                Joint(
                    name=names[i],
                    joint_type={wire.JOINT_PRISMATIC: "prismatic", wire.JOINT_FIXED: "fixed"}.get(
                        j.joint_type, "revolute"
                    ),
                    lower=_f(j.lower),
                    upper=_f(j.upper),
                    mimic=names[j.mimic] if 0 <= j.mimic < len(names) else None,
                    mimic_multiplier=_f(j.mimic_multiplier),
                    mimic_offset=_f(j.mimic_offset),
                )
                for i, j in enumerate(joints)
            ),
            preshapes=tuple(
                wire.decode_name(p) for p in h.preshapes[: min(h.preshape_count, wire.MAX_PRESHAPES)]
            ),
            links=tuple(wire.decode_name(n) for n in h.links[: min(h.link_count, wire.MAX_LINKS)]),
            generation=rep.generation,
            store_id=store_id_text(rep.store_id),
        )
        self._hands[hand or ""] = desc
        return desc

    def _hand(self, hand: Optional[str], generation: int, store_id: Optional[str]) -> HandDescription:
        # A store deleted and built again restarts at generation 1 with another hand perhaps:
        # the cached description holds only for the same store and generation.
        d = self._hands.get(hand or "")
        if d is None or d.generation != generation or d.store_id != store_id:
            d = self.describe_hand(hand)
        return d

    def query(
        self,
        object: str,
        k: int = 10,
        hand: Optional[str] = None,
        preshape: Optional[str] = None,
        stable_only: bool = False,
        min_epsilon: Optional[float] = None,
        object_pose: Optional[Sequence[float]] = None,
        approach_axis: Optional[Sequence[float]] = None,
        approach_max_angle: Optional[float] = None,
    ) -> QueryResult:
        """The best ``k`` grasps of ``object``, ranked stable first, ε descending, Ds ascending.

        ``object_pose``: world ← object as ``(x, y, z, qx, qy, qz, qw)``; grasp poses and
        approach directions are then in the world. ``approach_axis`` (world) with
        ``approach_max_angle`` (rad) keeps grasps whose approach direction is within the cone.
        Raises :class:`StatusError` for a refused request, :class:`TransportError` otherwise.
        """
        req = wire.QueryRequest()
        req.kind = wire.KIND_GRASPS
        req.object = wire.encode_name(object, "object")
        req.hand = wire.encode_name(hand or "", "hand")
        req.preshape = wire.encode_name(preshape or "", "preshape")
        req.k = int(k)
        req.min_epsilon = -math.inf if min_epsilon is None else float(min_epsilon)
        if stable_only:
            req.flags |= wire.FLAG_STABLE_ONLY
        pose = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0) if object_pose is None else tuple(object_pose)
        if len(pose) != 7:
            raise ValueError("object_pose: needs 7 numbers x, y, z, qx, qy, qz, qw")
        req.object_translation[:] = [float(v) for v in pose[:3]]
        req.object_rotation[:] = [float(v) for v in pose[3:]]
        if (approach_axis is None) != (approach_max_angle is None):
            raise ValueError("approach_axis and approach_max_angle go together")
        if approach_axis is not None:
            if len(approach_axis) != 3:
                raise ValueError("approach_axis: needs 3 numbers")
            req.flags |= wire.FLAG_APPROACH_CONE
            req.approach_axis[:] = [float(v) for v in approach_axis]
            req.approach_max_angle = float(approach_max_angle)
        rep = self.request(req)
        if rep.status != 0:
            raise StatusError(rep.status, rep.detail, rep.request_id)
        desc = self._hand(hand, rep.generation, store_id_text(rep.store_id))
        names = desc.joint_names
        n = min(rep.joint_count, wire.MAX_JOINTS)
        grasps = []
        for g in rep.body.grasps[: min(rep.count, wire.MAX_K)]:
            grasps.append(
                Grasp(
                    grasp_id=int(g.grasp_id),
                    rank=int(g.rank),
                    preshape=wire.decode_name(g.preshape),
                    preshape_index=int(g.preshape_index),
                    translation=tuple(_f(v) for v in g.translation),
                    rotation=tuple(_f(v) for v in g.rotation),
                    joints={
                        (names[i] if i < len(names) else f"#{i}"): _f(g.joints[i])
                        for i in range(n)
                    },
                    dissimilarity=_f(g.dissimilarity),
                    epsilon=_f(g.epsilon),
                    stable=bool(g.stable),
                    contact_count=int(g.contact_count),
                    approach=tuple(_f(v) for v in g.approach),
                )
            )
        return QueryResult(
            grasps=tuple(grasps),
            matched=int(rep.matched),
            generation=int(rep.generation),
            hand=desc.name,
            hand_base_link=desc.root_link,
            store_id=store_id_text(rep.store_id),
        )
