#!/usr/bin/env python3
"""Side-by-side accuracy and time of one geodesic field: graspdb's fast marching against
potpourri3d (geometry-central) heat method and fast marching, on the same jittered sphere,
against the analytic great-circle distance.

    pip install potpourri3d
    cargo build --release -p graspdb-builder --example fmm_distances
    python3 bench/potpourri3d_compare.py [--level 5] [--radius 0.03]
    python3 bench/potpourri3d_compare.py --mesh ../shared/data/meshes/bunny_stanford_libigl.off

The sphere (radius 50 mm, icosphere with tangential jitter) is written to an OFF file that
both implementations read. Errors are mean |d - d_exact| / d_exact over the vertices with
0.1 R < d_exact <= 0.98 R, for several sources; times are the best of several runs.

With --mesh (scaled to --longest-side, 0.3 m by default) there is no analytic truth: the
reference is the length of potpourri3d's EdgeFlipGeodesicSolver path (a locally shortest
geodesic polyline, started from the Dijkstra path) from the source to up to --targets vertices
within R, and every method is scored against it on those vertices. fmm_distances writes the
mesh as graspdb loaded it (welded, cleaned, scaled) so both sides see the same vertices.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

R_SPHERE = 0.05


def icosphere(level):
    t = (1.0 + 5 ** 0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    v = [np.array(p, float) / np.linalg.norm(p) for p in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        mid = {}

        def m(a, b):
            k = (min(a, b), max(a, b))
            if k not in mid:
                p = v[a] + v[b]
                v.append(p / np.linalg.norm(p))
                mid[k] = len(v) - 1
            return mid[k]

        nf = []
        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return np.array(v), np.array(f, dtype=np.int64)


def jitter(V, F, amount, seed):
    """Tangential jitter by up to `amount` x mean edge length, rejecting moves that fold a face."""
    rng = np.random.default_rng(seed)
    e = np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1).mean()
    incident = [[] for _ in range(len(V))]
    for i, f in enumerate(F):
        for x in f:
            incident[x].append(i)
    V = V.copy()

    def ok(fi):
        a, b, c = V[F[fi]]
        n = np.cross(b - a, c - a)
        r = (a + b + c)
        r /= np.linalg.norm(r)
        return n @ r > 0.2 * np.linalg.norm(n)

    for i in range(len(V)):
        p = V[i].copy()
        n = p / np.linalg.norm(p)
        h = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
        e1 = np.cross(n, h)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        ang = rng.uniform(0, 2 * np.pi)
        amt = amount * e * rng.uniform()
        for _ in range(5):
            q = p + (np.cos(ang) * e1 + np.sin(ang) * e2) * amt
            V[i] = q / np.linalg.norm(q)
            if all(ok(fi) for fi in incident[i]):
                break
            V[i] = p
            amt *= 0.5
    return V


def obtuse_fraction(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    d = [((b - a) * (c - a)).sum(1), ((a - b) * (c - b)).sum(1), ((a - c) * (b - c)).sum(1)]
    return float(np.mean(np.min(d, axis=0) < 0))


def rel_error(d, exact, radius):
    sel = (exact > 0.1 * radius) & (exact <= 0.98 * radius)
    return float(np.mean(np.abs(d[sel] - exact[sel]) / exact[sel]))


def best_time(fn, repeats=5):
    best = float("inf")
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--level", type=int, default=5, help="icosphere level (5: 10242 vertices)")
    ap.add_argument("--jitter", type=float, default=0.8)
    ap.add_argument("--radius", type=float, default=0.03)
    ap.add_argument("--sources", type=int, default=4)
    ap.add_argument("--binary", default=None, help="path to the fmm_distances example")
    ap.add_argument("--mesh", default=None, help="a mesh file instead of the sphere")
    ap.add_argument("--longest-side", type=float, default=0.3)
    ap.add_argument("--targets", type=int, default=60)
    args = ap.parse_args()

    import potpourri3d as pp3d

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(root, "target"))
    binary = args.binary or os.path.join(target, "release", "examples", "fmm_distances")
    if not os.path.exists(binary):
        sys.exit(f"{binary} not found: cargo build --release -p graspdb-builder --example fmm_distances")

    if args.mesh:
        return compare_on_mesh(args, binary, pp3d)
    V, F = icosphere(args.level)
    V = jitter(V, F, args.jitter, 7) * R_SPHERE
    print(f"sphere R = {R_SPHERE} m, {len(V)} vertices, {len(F)} faces, "
          f"{100 * obtuse_fraction(V, F):.1f}% obtuse triangles; geodesic radius {args.radius} m")
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "sphere.off")
        with open(path, "w") as fh:
            fh.write(f"OFF\n{len(V)} {len(F)} 0\n")
            for p in V:
                fh.write(f"{p[0]:.17g} {p[1]:.17g} {p[2]:.17g}\n")
            for f in F:
                fh.write(f"3 {f[0]} {f[1]} {f[2]}\n")

        heat = pp3d.MeshHeatMethodDistanceSolver(V, F)
        fmm_solver = None
        if hasattr(pp3d, "MeshFastMarchingDistanceSolver"):
            fmm_solver = pp3d.MeshFastMarchingDistanceSolver(V, F)
        rng = np.random.default_rng(1)
        sources = rng.choice(len(V), args.sources, replace=False)
        rows = {"graspdb FMM (truncated at R)": [], "potpourri3d heat method": [],
                "potpourri3d fast marching": []}
        times = {k: [] for k in rows}
        full_times = []
        for s in sources:
            unit = V / np.linalg.norm(V, axis=1)[:, None]
            exact = R_SPHERE * np.arccos(np.clip(unit @ unit[s], -1, 1))
            res = subprocess.run([binary, path, str(s), str(args.radius), "20"],
                                 capture_output=True, text=True, check=True)
            ours = np.array([float(x) for x in res.stdout.split()])
            info = dict(line.split() for line in res.stderr.strip().splitlines())
            rows["graspdb FMM (truncated at R)"].append(rel_error(ours, exact, args.radius))
            times["graspdb FMM (truncated at R)"].append(float(info["fmm_truncated_s"]))
            full_times.append(float(info["fmm_full_s"]))
            t, d = best_time(lambda: heat.compute_distance(int(s)))
            rows["potpourri3d heat method"].append(rel_error(np.asarray(d), exact, args.radius))
            times["potpourri3d heat method"].append(t)
            if fmm_solver is not None:
                t, d = best_time(lambda: fmm_solver.compute_distance([[(int(s), [])]]))
                rows["potpourri3d fast marching"].append(rel_error(np.asarray(d), exact, args.radius))
                times["potpourri3d fast marching"].append(t)
        t_heat_setup, _ = best_time(lambda: pp3d.MeshHeatMethodDistanceSolver(V, F), 3)
        print(f"{'implementation':34} {'mean rel. error':>16} {'time per field':>16}")
        for k in rows:
            if rows[k]:
                print(f"{k:34} {np.mean(rows[k]):16.5f} {1e3 * np.mean(times[k]):13.3f} ms")
        print(f"graspdb FMM over the whole mesh: {1e3 * np.mean(full_times):.3f} ms; "
              f"potpourri3d heat solver set-up (factorisation): {1e3 * t_heat_setup:.1f} ms")


def compare_on_mesh(args, binary, pp3d):
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "mesh.off")
        res = subprocess.run([binary, args.mesh, "0", str(args.radius), "1",
                              "--longest-side", str(args.longest_side), "--write-off", path],
                             capture_output=True, text=True, check=True)
        V, F = pp3d.read_mesh(path)
        print(f"{os.path.basename(args.mesh)} scaled to {args.longest_side} m: {len(V)} vertices, "
              f"{len(F)} faces, {100 * obtuse_fraction(V, F):.1f}% obtuse triangles; "
              f"geodesic radius {args.radius} m; reference: EdgeFlipGeodesicSolver path lengths")
        heat = pp3d.MeshHeatMethodDistanceSolver(V, F)
        fmm_solver = pp3d.MeshFastMarchingDistanceSolver(V, F)
        flip = pp3d.EdgeFlipGeodesicSolver(V, F)
        rng = np.random.default_rng(1)
        names = ["graspdb FMM (truncated at R)", "potpourri3d heat method",
                 "potpourri3d fast marching"]
        errs = {k: [] for k in names}
        times = {k: [] for k in names}
        full_times = []
        used = 0
        for s in rng.choice(len(V), args.sources * 3, replace=False):
            res = subprocess.run([binary, path, str(s), str(args.radius), "20"],
                                 capture_output=True, text=True, check=True)
            ours = np.array([float(x) for x in res.stdout.split()])
            info = dict(line.split() for line in res.stderr.strip().splitlines())
            inside = np.where(np.isfinite(ours) & (ours > 0.1 * args.radius)
                              & (ours <= 0.98 * args.radius))[0]
            if len(inside) < 10:
                continue  # a source on a thin part: too few vertices within R
            targets = rng.choice(inside, min(args.targets, len(inside)), replace=False)
            ref = np.array([np.linalg.norm(np.diff(flip.find_geodesic_path(int(s), int(t)),
                                                   axis=0), axis=1).sum() for t in targets])
            t_heat, d_heat = best_time(lambda: heat.compute_distance(int(s)))
            t_fmm, d_fmm = best_time(lambda: fmm_solver.compute_distance([[(int(s), [])]]))
            for k, d, t in [(names[0], ours, float(info["fmm_truncated_s"])),
                            (names[1], np.asarray(d_heat), t_heat),
                            (names[2], np.asarray(d_fmm), t_fmm)]:
                errs[k].append(float(np.mean(np.abs(d[targets] - ref) / ref)))
                times[k].append(t)
            full_times.append(float(info["fmm_full_s"]))
            used += 1
            if used == args.sources:
                break
        print(f"{used} sources, up to {args.targets} target vertices each")
        print(f"{'implementation':34} {'mean rel. error':>16} {'time per field':>16}")
        for k in names:
            if errs[k]:
                print(f"{k:34} {np.mean(errs[k]):16.5f} {1e3 * np.mean(times[k]):13.3f} ms")
        if full_times:
            print(f"graspdb FMM over the whole mesh: {1e3 * np.mean(full_times):.3f} ms")


if __name__ == "__main__":
    main()
