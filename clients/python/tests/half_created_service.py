"""The debris of a peer SIGKILLed inside iceoryx2's service creation must not hang the client.

iceoryx2 0.10 creates a service's dynamic config segment with ``shm_open``, then ``ftruncate``;
a creator killed between the two leaves an empty segment, and opening it retries without bound.
A node made with iceoryx2's default config opens it when it cleans up the dead creator
(docs/protocol.md, "Client nodes"). In a private namespace (``global_cfg.prefix`` = argv[1]) this
makes that debris, checks that a default node hangs on it (as root, where the segment's
write-only mode does not stop the open), and that ``graspdb_client.Client`` connects anyway and
removes it. Prints one JSON report; tests/it/python_client.rs asserts on it. Run with the
package installed: ``python half_created_service.py iox2t123_``.
"""

import json
import os
import subprocess
import sys
import time

PREFIX = sys.argv[1]
SHM = "/dev/shm"

NAMESPACE = """
import sys, iceoryx2 as iox2
iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
config = iox2.config.global_config()
config.global_cfg.prefix = iox2.FileName.new(sys.argv[1])
"""

CREATOR = NAMESPACE + """
import time
node = iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)
svc = node.service_builder(iox2.ServiceName.new("graspdb/test/half-created")).event().open_or_create()
print("graspdb-ready", flush=True)
time.sleep(600)
"""

DEFAULT_NODE = NAMESPACE + """
node = iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)
print("graspdb-created", flush=True)
"""

CLIENT = NAMESPACE + """
from graspdb_client import Client
Client("graspdb/test/half-created-client", config=config).close()
print("graspdb-connected", flush=True)
"""


def child(code):
    return subprocess.Popen(
        [sys.executable, "-c", code, PREFIX],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )


def said(proc, seconds):
    """The child's stdout if it exits within ``seconds``, else "hung" (it is killed)."""
    try:
        out, _ = proc.communicate(timeout=seconds)
        return out.strip()
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return "hung"


def namespace_files():
    found = [os.path.join(SHM, n) for n in os.listdir(SHM) if n.startswith(PREFIX)]
    for root, _, files in os.walk("/tmp/iceoryx2"):
        found += [os.path.join(root, n) for n in files if n.startswith(PREFIX)]
    return found


report = {}
try:
    creator = child(CREATOR)
    report["creator"] = creator.stdout.readline().strip()
    creator.kill()
    creator.wait()
    dynamic = [p for p in namespace_files() if p.startswith(SHM) and p.endswith(".dynamic")]
    report["dynamic_segments"] = len(dynamic)
    # What a kill between shm_open and ftruncate leaves: empty, owner-write only.
    os.truncate(dynamic[0], 0)
    os.chmod(dynamic[0], 0o200)
    if os.geteuid() == 0:
        report["default_node"] = said(child(DEFAULT_NODE), 3)
    started = time.monotonic()
    report["client"] = said(child(CLIENT), 12)
    report["client_seconds"] = time.monotonic() - started
    report["debris_left"] = os.path.exists(dynamic[0])
finally:
    for path in namespace_files():
        try:
            os.remove(path)
        except OSError:
            pass
print(json.dumps(report))
