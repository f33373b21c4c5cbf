#!/usr/bin/python3
"""Marching cubes benchmark: proheart against scikit-image and VTK, same input, same run.

    /usr/bin/python3 scripts/bench/bench_marching_cubes.py [--build build] [--sizes 256 512]

For each volume (a sum of random Gaussian blobs, and a gyroid clipped to a ball: many more
triangles) and each size, writes a float32 NIfTI with nibabel, then times:
  - proheart::marching_cubes through build/bin/bench_marching_cubes_driver (kernel timed inside
    the driver, NIfTI reading excluded), single thread;
  - skimage.measure.marching_cubes (Lewiner) on the same array;
  - vtkFlyingEdges3D and vtkMarchingCubes on a vtkImageData of the same array, forced to one thread
    (vtkSMPTools.Initialize(1), vtkMultiThreader.SetGlobalMaximumNumberOfThreads(1)).
Each time is the best of --repeats runs of the kernel alone. Reports voxels/s, triangle counts,
the surface area of each output (same surface: areas agree to a fraction of a percent), and the
speed ratio against ours; writes scripts/bench/results/marching_cubes.md with machine and date.
"""
import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import nibabel as nib
import numpy as np
import skimage
import skimage.measure
import vtk
from vtk.util import numpy_support

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def blobs(n, rng):
    """Sum of 32 Gaussian blobs (sigma 3-8 % of the size) inside the central 70 %; iso 0.5."""
    x = np.arange(n, dtype=np.float32)
    f = np.zeros((n, n, n), dtype=np.float32)
    for _ in range(32):
        c = rng.uniform(0.15 * n, 0.85 * n, 3)
        s = rng.uniform(0.03 * n, 0.08 * n)
        g = [np.exp(-0.5 * ((x - c[a]) / s) ** 2).astype(np.float32) for a in range(3)]
        f += g[0][:, None, None] * g[1][None, :, None] * g[2][None, None, :]
    return f, 0.5


def gyroid_ball(n, rng):
    """Gyroid of period n/8 voxels, cut by a ball of radius 0.45 n (outside the ball: -1); iso 0."""
    t = (np.arange(n, dtype=np.float32) * np.float32(2 * np.pi * 8 / n))
    sx, cx = np.sin(t), np.cos(t)
    f = (sx[:, None, None] * cx[None, :, None] + sx[None, :, None] * cx[None, None, :]
         + sx[None, None, :] * cx[:, None, None]).astype(np.float32)
    r = np.arange(n, dtype=np.float32) - (n - 1) / 2
    d2 = r[:, None, None] ** 2 + r[None, :, None] ** 2 + r[None, None, :] ** 2
    f[d2 > (0.45 * n) ** 2] = -1.0
    return f, 0.0


def vtk_image(vol):
    img = vtk.vtkImageData()
    img.SetDimensions(*vol.shape)
    img.SetSpacing(1.0, 1.0, 1.0)
    img.SetOrigin(0.0, 0.0, 0.0)
    arr = numpy_support.numpy_to_vtk(np.ravel(vol, order="F"), deep=True, array_type=vtk.VTK_FLOAT)
    arr.SetName("f")
    img.GetPointData().SetScalars(arr)
    return img


def area_of(polydata):
    mp = vtk.vtkMassProperties()
    tri = vtk.vtkTriangleFilter()
    tri.SetInputData(polydata)
    mp.SetInputConnection(tri.GetOutputPort())
    mp.Update()
    return mp.GetSurfaceArea()


def time_vtk(cls, img, iso, repeats):
    best = float("inf")
    out = None
    for _ in range(repeats):
        f = cls()
        f.SetInputData(img)
        f.SetValue(0, iso)
        if hasattr(f, "ComputeNormalsOff"):
            f.ComputeNormalsOff()
        if hasattr(f, "ComputeGradientsOff"):
            f.ComputeGradientsOff()
        if hasattr(f, "ComputeScalarsOff"):
            f.ComputeScalarsOff()
        t0 = time.perf_counter()
        f.Update()
        best = min(best, time.perf_counter() - t0)
        out = f.GetOutput()
    return best, out.GetNumberOfPolys(), area_of(out)


def time_skimage(vol, iso, repeats):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        verts, faces, _, _ = skimage.measure.marching_cubes(vol, level=iso, allow_degenerate=True)
        best = min(best, time.perf_counter() - t0)
    area = skimage.measure.mesh_surface_area(verts, faces)
    return best, len(faces), area


def cpu_model():
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"), help="build folder with bin/bench_marching_cubes_driver")
    ap.add_argument("--sizes", type=int, nargs="+", default=[256, 512])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-skimage-above", type=int, default=10**9, help="skip scikit-image above this size")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "marching_cubes.md"))
    args = ap.parse_args()
    driver = os.path.join(args.build, "bin", "bench_marching_cubes_driver")
    if not os.path.exists(driver):
        sys.exit(f"{driver} not found: build the target bench_marching_cubes_driver first")

    vtk.vtkSMPTools.Initialize(1)
    vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(1)
    rows = []
    rng = np.random.default_rng(20261212)
    with tempfile.TemporaryDirectory(prefix="bench-mc-") as tmp:
        for name, make in (("blobs", blobs), ("gyroid-ball", gyroid_ball)):
            for n in args.sizes:
                vol, iso = make(n, rng)
                path = os.path.join(tmp, f"{name}-{n}.nii")
                nib.save(nib.Nifti1Image(vol, np.eye(4)), path)
                vox = float(n) ** 3
                res = subprocess.run([driver, path, str(iso), str(args.repeats)], capture_output=True, text=True)
                if res.returncode != 0:
                    sys.exit(f"driver failed: {res.stderr}")
                ours = json.loads(res.stdout)
                os.remove(path)
                entries = [("proheart marching_cubes", ours["seconds"], ours["triangles"], ours["area"])]
                img = vtk_image(vol)
                entries.append(("vtkFlyingEdges3D (1 thread)",) + time_vtk(vtk.vtkFlyingEdges3D, img, iso, args.repeats))
                entries.append(("vtkMarchingCubes",) + time_vtk(vtk.vtkMarchingCubes, img, iso, args.repeats))
                del img
                if n <= args.skip_skimage_above:
                    entries.append(("skimage marching_cubes (Lewiner)",) + time_skimage(vol, iso, max(1, args.repeats - 1)))
                del vol
                for method, sec, tris, area in entries:
                    rows.append(dict(volume=name, n=n, method=method, seconds=sec, mvox=vox / sec / 1e6, tris=tris,
                                     area=area, ratio=sec / ours["seconds"], area_rel=area / ours["area"] - 1,
                                     topo=f"closed={ours['closed']} manifold={ours['manifold']} oriented={ours['oriented']} "
                                          f"euler={ours['euler']}" if method.startswith("proheart") else ""))
                    print(f"{name:12s} {n:4d}^3 {method:34s} {sec:8.3f} s {vox / sec / 1e6:8.1f} Mvox/s "
                          f"{tris:10d} tris  area {area:12.1f}  time/ours {sec / ours['seconds']:6.2f}", flush=True)

    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# Marching cubes benchmark",
        "",
        f"Machine: {cpu_model()}, nproc {os.cpu_count()}, {platform.system()} {platform.release()}; date {date}.",
        f"VTK {vtk.vtkVersion.GetVTKVersion()}, scikit-image {skimage.__version__}, numpy {np.__version__}.",
        "Command: `/usr/bin/python3 scripts/bench/bench_marching_cubes.py --build " + os.path.relpath(args.build, ROOT) +
        " --sizes " + " ".join(map(str, args.sizes)) + "`",
        "",
        "Times are the best of the repeats of the kernel alone (no file I/O, no conversion to VTK), one thread for",
        "every method (VTK forced to 1 thread). `time / ours` > 1 means slower than proheart. `area vs ours` is",
        "the relative difference of the total surface area (the same iso-surface, triangulated differently where",
        "faces are ambiguous). proheart closes the surface at the image border (none of these volumes touch it).",
        "Note: the machine is shared with other jobs, so absolute times carry noise; all methods ran in the same",
        "process sequence on the same input.",
        "",
        "| volume | size | method | time (s) | Mvoxels/s | triangles | time / ours | area vs ours |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(f"| {r['volume']} | {r['n']}³ | {r['method']} | {r['seconds']:.3f} | {r['mvox']:.1f} | {r['tris']:,} | "
                     f"{r['ratio']:.2f} | {r['area_rel'] * 100:+.3f} % |")
    lines.append("")
    lines.append("proheart topology of each output (check_topology):")
    lines.append("")
    for r in rows:
        if r["topo"]:
            lines.append(f"- {r['volume']} {r['n']}³: {r['topo']}")
    lines.append("")
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
