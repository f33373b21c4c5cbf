#!/usr/bin/python3
"""Tetrahedra: CGAL Mesh_3 (tetra-from-surface) against TetGen 1.5 (tetgen -pq) on the same
closed surface at a similar element count. Measures wall time, element count, min/max dihedral
angle and radius-edge ratio of both meshes with the same independent NumPy code, and writes
scripts/bench/results/tetra.md.

Usage: scripts/bench/bench_tetra.py [--build build] [--surface SURF.ply] [--cell-size MM ...]
Without --surface, the surface is the decimated myocardium surface that mesh-from-image makes
from the sample label image (or from make-phantom's if sample_data is absent).
"""
import argparse
import datetime
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time

import meshio
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run(cmd):
    """Runs cmd; returns (CPU seconds user+sys of the child, output). CPU time, not wall time:
    the machine is shared, and both peers are single-threaded."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    dt = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if r.returncode != 0:
        sys.exit(f"command failed ({r.returncode}): {' '.join(cmd)}\n{r.stdout}")
    return dt, r.stdout


def quality(points, tets):
    """Min/max dihedral (deg), radius-edge ratio (max, mean), #inverted, on NumPy arrays."""
    p = points[tets]  # M x 4 x 3
    e1, e2, e3 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    det = np.einsum("ij,ij->i", e1, np.cross(e2, e3))
    faces = [(1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1)]  # outward for positive tets, opposite vertex k
    n = []
    for a, b, c in faces:
        v = np.cross(p[:, b] - p[:, a], p[:, c] - p[:, a])
        n.append(v / np.linalg.norm(v, axis=1)[:, None])
    ang = []
    for k in range(4):
        for l in range(k + 1, 4):
            ang.append(np.degrees(np.arccos(np.clip(-np.einsum("ij,ij->i", n[k], n[l]), -1, 1))))
    ang = np.array(ang)
    A = np.stack([e1, e2, e3], axis=1)
    rhs = 0.5 * np.stack([np.sum(e1 * e1, 1), np.sum(e2 * e2, 1), np.sum(e3 * e3, 1)], axis=1)
    x = np.linalg.solve(A, rhs[..., None])[..., 0]
    R = np.linalg.norm(x, axis=1)
    edges = [np.linalg.norm(p[:, i] - p[:, j], axis=1) for i in range(4) for j in range(i + 1, 4)]
    ratio = R / np.min(edges, axis=0)
    return dict(tets=len(tets), volume=float(np.sum(det) / 6), inverted=int(np.sum(det < 0)),
                min_dihedral=float(ang.min()), max_dihedral=float(ang.max()),
                max_ratio=float(ratio.max()), mean_ratio=float(ratio.mean()),
                below10=int(np.sum(ang.min(axis=0) < 10)))


def components(F):
    """Connected components of faces through shared vertices (union-find), list of face index arrays."""
    parent = np.arange(F.max() + 1)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a
    for f in F:
        ra, rb, rc = find(f[0]), find(f[1]), find(f[2])
        parent[rb] = ra
        parent[rc] = ra
    roots = np.array([find(f[0]) for f in F])
    return [np.nonzero(roots == r)[0] for r in np.unique(roots)]


def write_smesh(path, V, F):
    """TetGen .smesh with one hole point inside each cavity (components of negative volume:
    oriented outward from the wall, i.e. into the cavity)."""
    holes = []
    for comp in components(F):
        f = F[comp]
        vol = np.sum(np.einsum("ij,ij->i", V[f[:, 0]], np.cross(V[f[:, 1]], V[f[:, 2]]))) / 6
        if vol < 0:
            # A point just off the largest face, on the side its normal points to (the cavity).
            a, b, c = V[f[:, 0]], V[f[:, 1]], V[f[:, 2]]
            nrm = np.cross(b - a, c - a)
            i = np.argmax(np.linalg.norm(nrm, axis=1))
            g = (a[i] + b[i] + c[i]) / 3
            h = 0.1 * np.linalg.norm(b[i] - a[i])
            holes.append(g + h * nrm[i] / np.linalg.norm(nrm[i]))
    with open(path, "w") as out:
        out.write(f"{len(V)} 3 0 0\n")
        for i, v in enumerate(V):
            out.write(f"{i} {v[0]:.17g} {v[1]:.17g} {v[2]:.17g}\n")
        out.write(f"{len(F)} 0\n")
        for f in F:
            out.write(f"3 {f[0]} {f[1]} {f[2]}\n")
        out.write(f"{len(holes)}\n")
        for i, h in enumerate(holes):
            out.write(f"{i} {h[0]:.17g} {h[1]:.17g} {h[2]:.17g}\n")
        out.write("0\n")
    return len(holes)


def read_tetgen(stem):
    node = np.loadtxt(stem + ".node", comments="#", skiprows=1)
    ele = np.loadtxt(stem + ".ele", comments="#", skiprows=1, dtype=np.int64)
    pts = node[:, 1:4]
    first = int(node[0, 0])
    return pts, ele[:, 1:5] - first


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--surface", help="closed surface (.ply/.obj/.stl/.vtp); default: from the sample image")
    ap.add_argument("--image", default=os.path.join(ROOT, "sample_data", "static", "labels.nii.gz"))
    ap.add_argument("--cell-size", type=float, nargs="+", default=[4.0, 3.0])
    ap.add_argument("--out", default=os.path.join(ROOT, "scripts", "bench", "results", "tetra.md"))
    args = ap.parse_args()
    bin_dir = os.path.join(args.build, "bin")
    tmp = tempfile.mkdtemp(prefix="bench_tetra_")
    surf = args.surface
    if not surf:
        # The decimated myocardium surface that mesh-from-image meshes (label 1 of the sample).
        if not os.path.exists(args.image):
            ph = os.path.join(tmp, "phantom")
            run([os.path.join(bin_dir, "make-phantom"), "--out", ph, "--static", "--modality", "labels",
                 "--spacing", "1.5", "1.5", "1.5", "--no-surfaces", "-q"])
            args.image = os.path.join(ph, "labels.nii.gz")
        run([os.path.join(bin_dir, "mesh-from-image"), args.image, "--labels", "1", "--out", os.path.join(tmp, "mfi"),
             "-q"])
        surf = os.path.join(tmp, "mfi", "heart_surface.vtp")
    if surf.endswith(".vtp"):
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy
        rd = vtk.vtkXMLPolyDataReader()
        rd.SetFileName(surf)
        rd.Update()
        pd = rd.GetOutput()
        V = vtk_to_numpy(pd.GetPoints().GetData()).astype(float)
        F = vtk_to_numpy(pd.GetPolys().GetData()).reshape(-1, 4)[:, 1:].astype(np.int64)
    else:
        m = meshio.read(surf)
        V = m.points.astype(float)
        F = np.vstack([c.data for c in m.cells if c.type == "triangle"]).astype(np.int64)
    smesh = os.path.join(tmp, "surface.smesh")
    nholes = write_smesh(smesh, V, F)
    rows = []
    for h in args.cell_size:
        vtu = os.path.join(tmp, f"cgal_{h}.vtu")
        t_cgal, _ = run([os.path.join(bin_dir, "tetra-from-surface"), surf, "-o", vtu, "--cell-size", str(h),
                         "--facet-size", str(h), "-q"])
        g = meshio.read(vtu)
        qc = quality(g.points, g.cells_dict["tetra"])
        # TetGen: -p PLC, -q1.4 radius-edge bound (its quality criterion), -a max volume chosen
        # for a similar count (two tries), -Y keeps the surface triangles (same surface), -Q quiet.
        target = qc["tets"]
        a = qc["volume"] / target * 1.2
        for _ in range(3):
            for f in os.listdir(tmp):
                if f.startswith("surface.1."):
                    os.remove(os.path.join(tmp, f))
            t_tg, _ = run(["tetgen", f"-pq1.4a{a:.6g}YQ", smesh])
            pts, tets = read_tetgen(os.path.join(tmp, "surface.1"))
            if abs(len(tets) - target) < 0.15 * target:
                break
            a *= len(tets) / target
        qt = quality(pts, tets)
        # tetgen orients tets the other way round: measure with positive orientation.
        if qt["inverted"] == qt["tets"]:
            qt = quality(pts, tets[:, [0, 1, 3, 2]])
        rows.append((h, a, t_cgal, qc, t_tg, qt))
    cpu = "unknown"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    tg_version = "TetGen 1.5 (Debian package)"
    lines = [
        "# Tetrahedra: CGAL Mesh_3 against TetGen",
        "",
        f"Machine: {cpu}, nproc {os.cpu_count()}; date {datetime.date.today().isoformat()}; {platform.platform()}.",
        f"Surface: `{os.path.relpath(surf, ROOT) if surf.startswith(ROOT) else os.path.basename(surf)}`, "
        f"{len(V)} vertices, {len(F)} faces, {nholes} cavity hole(s) given to TetGen.",
        "CGAL: `tetra-from-surface --cell-size H --facet-size H` (facet angle 25°, radius-edge 3, "
        "perturb + exude; CPU time user+sys of the process, including reading the surface and writing the .vtu). "
        f"{tg_version}: `tetgen -pq1.4a<V>YQ` with the max volume V tuned to a similar tet count "
        "(-Y keeps the input surface). Quality measured by the same NumPy code for both.",
        "",
        "| H (mm) | CGAL tets | CGAL CPU time (s) | CGAL min/max dihedral (°) | CGAL radius-edge max/mean | "
        "TetGen tets | TetGen CPU time (s) | TetGen min/max dihedral (°) | TetGen radius-edge max/mean | "
        "time ratio CGAL/TetGen |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for h, a, tc, qc, tt, qt in rows:
        lines.append(
            f"| {h:g} | {qc['tets']} | {tc:.2f} | {qc['min_dihedral']:.1f} / {qc['max_dihedral']:.1f} | "
            f"{qc['max_ratio']:.2f} / {qc['mean_ratio']:.3f} | {qt['tets']} | {tt:.2f} | "
            f"{qt['min_dihedral']:.1f} / {qt['max_dihedral']:.1f} | {qt['max_ratio']:.2f} / {qt['mean_ratio']:.3f} | "
            f"{tc / tt:.1f} |")
    lines += ["", "Tets with a dihedral angle below 10°: " + ", ".join(
        f"H={h:g}: CGAL {qc['below10']}, TetGen {qt['below10']}" for h, a, tc, qc, tt, qt in rows) + ".",
        "Inverted tets: " + ", ".join(f"H={h:g}: CGAL {qc['inverted']}, TetGen {qt['inverted']}"
                                       for h, a, tc, qc, tt, qt in rows) + ".", ""]
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
