#!/usr/bin/python3
"""Accuracy against speed of mesh-from-image on the phantom sample image: for several target
element sizes, the tet count, time per stage, min dihedral angle, and the Hausdorff and mean
distance (mm) from the mesh boundary to the exact phantom surfaces (sample_data/static/surfaces,
meshed finely by make-phantom), both directions. Writes scripts/bench/results/mesh_from_image.md.

Distances: both surfaces are sampled on barycentric grids (spacing --sample-mm) and the
distance of each sample to the other surface is its distance to the nearest triangle among the
k triangles with the nearest centroids (exact point-triangle distance, NumPy).

Each size is meshed twice: through our surface chain (marching cubes, decimation, Mesh_3 on the
polyhedral domain; the default) and through CGAL's labelled-image domain (`--label-domain`: Mesh_3
on the label image itself), so that CGAL's own image path stands beside ours on the same input.
The total is set against the goal of issue 16 (the sample run under 2 s).

Usage: scripts/bench/bench_mesh_from_image.py [--build build] [--sizes 5 4 3.5 3]
       [--extra --atlas sample_data/atlas/atlas_zones.nii.gz]
"""
import argparse
import datetime
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

import meshio
import numpy as np
from scipy.spatial import cKDTree

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def sample(V, F, spacing):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    longest = np.max(np.stack([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                               np.linalg.norm(a - c, axis=1)]), axis=0)
    n = np.maximum(1, np.ceil(longest / spacing).astype(int))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    pts, w = [], []
    for k in np.unique(n):
        idx = np.nonzero(n == k)[0]
        ij = np.array([(i, j) for i in range(k + 1) for j in range(k + 1 - i)], float) / k
        p = a[idx, None, :] + (b - a)[idx, None, :] * ij[None, :, 0:1] + (c - a)[idx, None, :] * ij[None, :, 1:2]
        pts.append(p.reshape(-1, 3))
        w.append(np.repeat(area[idx] / len(ij), len(ij)))
    return np.vstack(pts), np.concatenate(w)


def point_triangle_distance(P, A, B, C):
    """Exact distance from points P (n,3) to triangles (A,B,C) (n,3 each), vectorised (Ericson)."""
    ab, ac, ap = B - A, C - A, P - A
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = P - B
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = P - C
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 1.0 / (va + vb + vc)
        v = vb * denom
        w = vc * denom
        Q = A + ab * v[:, None] + ac * w[:, None]  # interior
        # edges and vertices
        m = (d1 <= 0) & (d2 <= 0); Q[m] = A[m]
        m = (d3 >= 0) & (d4 <= d3); Q[m] = B[m]
        m = (d6 >= 0) & (d5 <= d6); Q[m] = C[m]
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0) & ~((d1 <= 0) & (d2 <= 0))
        t = d1 / (d1 - d3); Q[m] = (A + ab * t[:, None])[m]
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0) & ~((d1 <= 0) & (d2 <= 0)) & ~((d6 >= 0) & (d5 <= d6))
        t = d2 / (d2 - d6); Q[m] = (A + ac * t[:, None])[m]
        m = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0) & ~((d3 >= 0) & (d4 <= d3)) & ~((d6 >= 0) & (d5 <= d6))
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6)); Q[m] = (B + (C - B) * t[:, None])[m]
    return np.linalg.norm(P - Q, axis=1)


def distance_to_surface(P, V, F, k=16):
    cent = V[F].mean(axis=1)
    tree = cKDTree(cent)
    _, idx = tree.query(P, k=k)
    best = np.full(len(P), np.inf)
    for j in range(k):
        f = F[idx[:, j]]
        best = np.minimum(best, point_triangle_distance(P, V[f[:, 0]], V[f[:, 1]], V[f[:, 2]]))
    return best


def boundary_faces(tets):
    faces = np.vstack([tets[:, [1, 2, 3]], tets[:, [0, 3, 2]], tets[:, [0, 1, 3]], tets[:, [0, 2, 1]]])
    key = np.sort(faces, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return faces[cnt[inv.ravel()] == 1]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--image", default=os.path.join(ROOT, "sample_data", "static", "labels.nii.gz"))
    ap.add_argument("--surfaces", default=os.path.join(ROOT, "sample_data", "static", "surfaces"))
    ap.add_argument("--sizes", type=float, nargs="+", default=[5.0, 4.0, 3.0])
    ap.add_argument("--goal-s", type=float, default=2.0, help="the time goal of the whole run (s)")
    ap.add_argument("--sample-mm", type=float, default=0.5)
    ap.add_argument("--extra", nargs=argparse.REMAINDER, default=[], help="more mesh-from-image options")
    ap.add_argument("--out", default=os.path.join(ROOT, "scripts", "bench", "results", "mesh_from_image.md"))
    args = ap.parse_args()
    exe = os.path.join(args.build, "bin", "mesh-from-image")
    if not os.path.exists(args.image):
        # No sample data yet: render the same static phantom (1.5 mm labels, fine exact surfaces).
        ph = tempfile.mkdtemp(prefix="bench_phantom_")
        subprocess.run([os.path.join(args.build, "bin", "make-phantom"), "--out", ph, "--static", "--modality",
                        "labels", "--spacing", "1.5", "1.5", "1.5", "--surface-edge", "0.5", "-q"], check=True)
        args.image, args.surfaces = os.path.join(ph, "labels.nii.gz"), os.path.join(ph, "surfaces")
        print(f"{args.image} made by make-phantom", flush=True)
    exact = [f for f in sorted(glob.glob(os.path.join(args.surfaces, "frame_000_*.obj")))
             if os.path.basename(f).split("frame_000_")[1][:-4] in ("lv_endo", "rv_endo", "epi", "base")]
    if not exact:
        sys.exit(f"no exact surfaces in {args.surfaces}")
    EV, EF, off = [], [], 0
    for f in exact:
        m = meshio.read(f)
        EV.append(m.points)
        EF.append(m.cells_dict["triangle"] + off)
        off += len(m.points)
    EV, EF = np.vstack(EV).astype(float), np.vstack(EF)
    exact_samples, exact_w = sample(EV, EF, args.sample_mm)
    voxel = None
    try:
        import nibabel
        voxel = float(np.min(nibabel.load(args.image).header.get_zooms()[:3]))
    except Exception:
        pass
    rows = []
    for h in args.sizes:
        for path, path_args in (("surface", []), ("labelled image", ["--label-domain"])):
            out = tempfile.mkdtemp(prefix="bench_mfi_")
            cmd = ([exe, args.image, "--labels", "1", "--out", out, "--cell-size", str(h), "--facet-size", str(h), "-q"]
                   + path_args + args.extra)
            t0 = time.perf_counter()
            r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            wall = time.perf_counter() - t0
            if r.returncode != 0:
                sys.exit(f"mesh-from-image failed: {' '.join(cmd)}\n{r.stdout}")
            q = json.load(open(os.path.join(out, "heart_quality.json")))
            g = meshio.read(os.path.join(out, "heart.vtu"))
            B = boundary_faces(g.cells_dict["tetra"])
            ms, mw = sample(g.points, B, args.sample_mm)
            d_me = distance_to_surface(ms, EV, EF)
            d_em = distance_to_surface(exact_samples, g.points, B)
            rows.append(dict(h=h, path=path, wall=wall, q=q, haus=max(d_me.max(), d_em.max()),
                             mean_me=float(np.sum(d_me * mw) / np.sum(mw)),
                             mean_em=float(np.sum(d_em * exact_w) / np.sum(exact_w))))
            print(f"H={h} {path}: {q['quality']['tets']} tets, {wall:.2f} s, Hausdorff {rows[-1]['haus']:.2f} mm, "
                  f"mean {rows[-1]['mean_me']:.3f} mm", flush=True)
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    lines = ["# mesh-from-image on the phantom: accuracy against speed", "",
             f"Machine: {cpu}, nproc {os.cpu_count()}; date {datetime.date.today().isoformat()}.",
             f"Input: `{os.path.relpath(args.image, ROOT) if args.image.startswith(ROOT) else 'make-phantom --static --modality labels --spacing 1.5 1.5 1.5 --surface-edge 0.5'}` (label 1 = myocardium"
             + (f", {voxel:g} mm voxels" if voxel else "") + "); exact surfaces: "
             + ", ".join(f"`{os.path.basename(f)}`" for f in exact) + ".",
             "Command: `mesh-from-image IMAGE --labels 1 --cell-size H --facet-size H` (other options default"
             + (": " + " ".join(args.extra) if args.extra else "") + "). Distances in mm, mesh boundary "
             "to exact surface (mean both ways: mesh→exact / exact→mesh), sampled every "
             f"{args.sample_mm} mm. Times in s (stage times from the tool's quality JSON; total = wall clock "
             "of the process, including reading and writing).", "",
             f"Goal: the whole run under {args.goal_s:g} s with min dihedral >= 10°, mean boundary distance <= 0.25 mm "
             "and Hausdorff <= 2.5 mm; \"× goal\" is total / goal.", "",
             "| H (mm) | domain | tets | points | total | × goal | read+select | cleanup | marching cubes | decimation "
             "| tetrahedra | anatomy | write | min dihedral (°) | max radius-edge | inverted | Hausdorff | mean mesh→exact "
             "| mean exact→mesh |",
             "|" + "---|" * 19]
    for r in rows:
        q, t = r["q"], r["q"]["times_ms"]
        lines.append(
            f"| {r['h']:g} | {r['path']} | {q['quality']['tets']} | {q.get('points', '–')} | {r['wall']:.2f} | "
            f"{r['wall'] / args.goal_s:.1f} | {t['read_and_select']/1e3:.2f} | "
            f"{t['cleanup']/1e3:.2f} | {t.get('marching_cubes', 0)/1e3:.2f} | {t.get('decimation', 0)/1e3:.2f} | "
            f"{t['tetrahedra']/1e3:.2f} | {t.get('anatomy', 0)/1e3:.2f} | {t['write']/1e3:.2f} | "
            f"{q['quality']['min_dihedral_deg']:.1f} | "
            f"{q['quality']['max_radius_edge_ratio']:.2f} | {q['quality']['inverted']} | {r['haus']:.2f} | "
            f"{r['mean_me']:.3f} | {r['mean_em']:.3f} |")
    if voxel:
        lines += ["", f"Half a voxel = {voxel / 2:g} mm (the goal for the mean surface distance)."]
    lines.append("")
    with open(args.out, "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
