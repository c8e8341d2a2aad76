"""``python -m graspdb_client``: query a running ``graspdb serve`` from the command line.

``query`` takes the flags of ``graspdb query --via-service`` and with ``--json`` prints the
same grasps, with the same keys for every field the wire carries (the stored contacts and
bodies do not cross the wire). ``describe-hand`` prints a hand's joints, preshapes and links.
``bench`` times round trips.
"""

import argparse
import json
import math
import sys
import time

from .client import DEFAULT_SERVICE, Client, GraspdbError, StatusError


def _floats(n, flag):
    def parse(s):
        v = [float(x) for x in s.split(",")]
        if len(v) != n:
            raise argparse.ArgumentTypeError(f"{flag} needs {n} comma-separated numbers")
        return v

    return parse


def _query_json(args, res):
    return {
        "object": args.object,
        "hand": res.hand,
        "generation": res.generation,
        "store_id": res.store_id,
        # Poses are world ← hand base link with --object-pose, else object ← hand base link.
        "frame_id": "world" if args.object_pose is not None else args.object,
        "hand_base_link": res.hand_base_link,
        "grasps": [
            {
                "rank": g.rank,
                "grasp_id": g.grasp_id,
                "preshape": g.preshape,
                "pose": {"translation": list(g.translation), "rotation": list(g.rotation)},
                "joints": g.joints,
                "dissimilarity": g.dissimilarity,
                "epsilon": g.epsilon,
                "stable": g.stable,
                "approach": list(g.approach),
            }
            for g in res
        ],
    }


def _query(c, args):
    cone = None
    if (args.approach is None) != (args.max_angle is None):
        raise SystemExit("graspdb_client: --approach and --max-angle go together")
    if args.approach is not None:
        cone = (args.approach, math.radians(args.max_angle))
    res = c.query(
        args.object,
        k=args.k,
        hand=args.hand,
        preshape=args.preshape,
        stable_only=args.stable_only,
        min_epsilon=args.min_epsilon,
        object_pose=args.object_pose,
        approach_axis=cone[0] if cone else None,
        approach_max_angle=cone[1] if cone else None,
    )
    return res


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m graspdb_client", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("--service", default=DEFAULT_SERVICE)
        sp.add_argument("--wait", choices=["spin", "block", "hybrid"], default="spin")
        sp.add_argument("--timeout-ms", type=float, default=2000.0)

    q = sub.add_parser("query", help="ranked grasps of one object")
    common(q)
    q.add_argument("--object", required=True)
    q.add_argument("--hand")
    q.add_argument("--preshape")
    q.add_argument("-k", "--top", dest="k", type=int, default=10)
    q.add_argument("--stable-only", action="store_true")
    q.add_argument("--min-epsilon", type=float)
    q.add_argument("--object-pose", type=_floats(7, "--object-pose"))
    q.add_argument("--approach", type=_floats(3, "--approach"))
    q.add_argument("--max-angle", type=float, help="cone half-angle in degrees")
    q.add_argument("--json", action="store_true")

    d = sub.add_parser("describe-hand", help="a hand's joints, preshapes and links")
    common(d)
    d.add_argument("--hand")

    b = sub.add_parser("bench", help="round-trip latency of one query, in µs")
    common(b)
    b.add_argument("--object", required=True)
    b.add_argument("-k", type=int, default=10)
    b.add_argument("-n", type=int, default=10000)
    b.add_argument("--json", action="store_true")

    args = p.parse_args(argv)
    try:
        with Client(args.service, wait=args.wait, timeout=args.timeout_ms / 1000.0) as c:
            if args.command == "query":
                res = _query(c, args)
                if args.json:
                    print(json.dumps(_query_json(args, res), indent=2))
                else:
                    print(f"{args.object} with {res.hand}: {len(res)} grasps (generation {res.generation})")
                    print("rank  grasp_id        preshape        stable  epsilon     Ds")
                    for g in res:
                        print(
                            f"{g.rank:<5} {g.grasp_id:<15} {g.preshape:<15} {str(g.stable):<7} "
                            f"{g.epsilon:<11.6f} {g.dissimilarity:<11.5f}"
                        )
            elif args.command == "describe-hand":
                h = c.describe_hand(args.hand)
                print(
                    json.dumps(
                        {
                            "name": h.name,
                            "root_link": h.root_link,
                            "generation": h.generation,
                            "store_id": h.store_id,
                            "joints": [vars(j) for j in h.joints],
                            "preshapes": list(h.preshapes),
                            "links": list(h.links),
                        },
                        indent=2,
                    )
                )
            else:
                c.query(args.object, k=args.k)  # warm up, fill the hand cache
                t = []
                for _ in range(args.n):
                    s = time.perf_counter_ns()
                    c.query(args.object, k=args.k)
                    t.append(time.perf_counter_ns() - s)
                t.sort()
                pct = lambda q: t[min(len(t) - 1, int(q * len(t)))] / 1000.0  # noqa: E731
                out = {"n": len(t), "wait": args.wait, "k": args.k,
                       "p50_us": pct(0.5), "p90_us": pct(0.9), "p99_us": pct(0.99)}
                print(json.dumps(out) if args.json else
                      f"{args.wait}: p50 {out['p50_us']:.1f} µs, p90 {out['p90_us']:.1f} µs, p99 {out['p99_us']:.1f} µs over {len(t)}")
    except StatusError as e:
        print(f"graspdb_client: the service answered {e}", file=sys.stderr)
        return 1
    except GraspdbError as e:
        print(f"graspdb_client: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
