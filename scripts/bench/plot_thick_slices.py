#!/usr/bin/python3
"""The figure of scripts/bench/results/thick_slices.md: lv_endo and epi of mesh-from-image's
models of thick-slice stacks, the staircase (--thick-slices off) beside the shape-based
interpolation (the default), shaded with matplotlib (mplot3d; VTK here has no offscreen
window). Reads the models that bench_thick_slices.py --keep DIR left in DIR (phantom:
m_ph_thick_off, m_ph_thick; Sunnybrook: sb_off, sb). Writes scripts/bench/results/thick_slices.png.

Usage: scripts/bench/plot_thick_slices.py DIR [--out PNG]
"""
import argparse
import os

import h5py
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def frame(axis):
    """An orthonormal frame whose third vector is `axis` (the slice normal: up in the figure)."""
    z = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.cross(z, [0.0, 0.0, 1.0] if abs(z[2]) < 0.9 else [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z])


def panel(ax, P, F, colour, title, elev, azim, lim):
    tri = P[F]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1), 1e-12)[:, None]
    # light from the viewer's side and above, two-sided (lv_endo's normals point into the cavity)
    e, a = np.radians(elev), np.radians(azim)
    view = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    light = view + np.array([0, 0, 0.6])
    light /= np.linalg.norm(light)
    shade = 0.25 + 0.75 * np.abs(n @ light)
    fc = np.clip(np.asarray(colour)[None, :] * shade[:, None], 0, 1)
    pc = Poly3DCollection(tri, facecolors=fc, edgecolors="none", linewidths=0)
    ax.add_collection3d(pc)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()
    ax.set_title(title, fontsize=10)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "thick_slices.png"))
    args = ap.parse_args()
    rows = []
    for off, on, name in (("m_ph_thick_off", "m_ph_thick", "phantom 1.3×1.3×8 mm"),
                          ("sb_off", "sb", "Sunnybrook SCD0000301 ED, 1.29×1.29×8 mm")):
        if os.path.exists(os.path.join(args.dir, on, "heart.h5")):
            rows.append((off, on, name))
    fig = plt.figure(figsize=(16, 4.2 * len(rows)), dpi=90)
    for r, (off, on, name) in enumerate(rows):
        models = []
        for d in (off, on):
            f = h5py.File(os.path.join(args.dir, d, "heart.h5"), "r")
            models.append((f["mesh/points"][...], {k: f["surfaces"][k][...] for k in f["surfaces"]}))
        # the slice normal from the model's source image (third column of its affine)
        if "ph" in on:
            R = frame([0, 0, 1])
        else:
            R = frame([0.63090577, -0.66085847, 0.40647754])  # base (slice 0) up
        c = models[1][0].mean(axis=0)
        lim = 0.45 * max(np.ptp((m[0] - c) @ R.T, axis=0).max() for m in models)
        col = 0
        for surf, colour in (("lv_endo", (0.95, 0.8, 0.3)), ("epi", (0.85, 0.45, 0.4))):
            for (P, S), kind in zip(models, ("staircase (--thick-slices off)", "interpolated (default)")):
                ax = fig.add_subplot(len(rows), 4, 4 * r + col + 1, projection="3d")
                Q = (P - c) @ R.T
                F = S[surf]
                panel(ax, Q, F, colour, f"{name}\n{surf}: {kind}\n{len(F)} triangles", 12, -60, lim)
                col += 1
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.92, wspace=0, hspace=0.1)
    fig.savefig(args.out)
    print(args.out)


if __name__ == "__main__":
    main()
