#!/usr/bin/python3
"""Thick slices: mesh-from-image on the phantom's ED labels rendered as a cine stack
(1.3 x 1.3 x 8 mm) with and without shape-based interpolation, against the same from an
isotropic 1.3 mm rendering, all measured against the phantom's exact surfaces; then the
Sunnybrook ED label (if ../shared/data is there). Writes scripts/bench/results/thick_slices.md.

Per model: distance (mm) from its lv_endo and epi to the exact lv_endo and epi (area-weighted
mean, 95th percentile and max over samples every --sample-mm of the model surface, and the mean
the other way, exact -> model, which sees holes), tets, min dihedral, tets below 10 degrees,
lv_endo's boundary loops (1 = open at the base only), wall time of the process (the staircase
and the interpolated run are peers on the same input in the same run).

Usage: scripts/bench/bench_thick_slices.py [--build build-thick] [--slice-mm 8] [--quiet-check]
"""
import argparse
import datetime
import json
import os
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np
import meshio

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from bench_mesh_from_image import sample, distance_to_surface  # noqa: E402

SUNNYBROOK = os.path.join(os.path.dirname(ROOT), "shared", "data", "sunnybrook-SCD0000301", "nifti",
                          "SCD0000301_frame20_gt.nii.gz")


def run(cmd):
    t0 = time.perf_counter()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{r.stdout}")
    return time.perf_counter() - t0, r.stdout


def boundary_loops(F):
    """Number of boundary loops of a triangle surface (edges used once), and whether every edge
    has at most two triangles."""
    E = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.sort(E, axis=1)
    u, cnt = np.unique(key, axis=0, return_counts=True)
    manifold = bool(cnt.max() <= 2)
    b = u[cnt == 1]
    if len(b) == 0:
        return 0, manifold
    parent = {}

    def find(x):
        while parent.setdefault(x, x) != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    for a, c in b:
        parent[find(a)] = find(c)
    return len({find(v) for v in b.ravel()}), manifold


def cavity_volume_ml(P, F):
    """Volume of the cavity bounded by an endocardium (heart-model orientation: normals into the
    cavity) closed by a fan over each boundary loop (centroid of the loop's vertices)."""
    E = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.sort(E, axis=1)
    u, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    bd = E[cnt[inv.ravel()] == 1]
    tris = [F]
    Pn = [P]
    n = len(P)
    nxt = {a: c for a, c in bd}
    seen = set()
    for start in list(nxt):
        if start in seen:
            continue
        loop, v = [], start
        while v not in seen:
            seen.add(v)
            loop.append(v)
            v = nxt[v]
        c = P[loop].mean(axis=0)
        Pn.append(c[None])
        # the cap continues the surface's orientation: boundary edge a->b, cap triangle (b, a, c)
        tris.append(np.array([[loop[(i + 1) % len(loop)], loop[i], n] for i in range(len(loop))]))
        n += 1
    V = np.vstack(Pn)
    T = np.vstack(tris)
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    return -np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0 / 1000.0


def tet_volume_ml(P, T):
    p = P[T]
    return np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0])).sum() / 6e3


def measure(model_dir, exact, sample_mm):
    f = h5py.File(os.path.join(model_dir, "heart.h5"), "r")
    P = f["mesh/points"][...]
    T = f["mesh/tets"][...]
    S = {k: f["surfaces"][k][...] for k in f["surfaces"]}
    q = json.load(open(os.path.join(model_dir, "heart_quality.json")))
    row = dict(tets=len(T), min_dihedral=q["quality"]["min_dihedral_deg"],
               below10=q["quality"].get("tets_below_10_deg", -1), surfaces={k: len(v) for k, v in S.items()},
               interpolated=q.get("thick_slices", {}).get("interpolated", False),
               myo_ml=tet_volume_ml(P, T))
    row["lv_loops"], row["lv_manifold"] = boundary_loops(S["lv_endo"]) if "lv_endo" in S else (-1, False)
    if "lv_endo" in S:
        row["lv_ml"] = cavity_volume_ml(P, S["lv_endo"])
    if exact:
        allF = np.vstack(list(S.values()))
        for name in ("lv_endo", "epi"):
            EV, EF = exact[name]
            ms, mw = sample(P, S[name], sample_mm)
            d = distance_to_surface(ms, *exact["all"])
            es, ew = sample(EV, EF, sample_mm)
            de = distance_to_surface(es, P, allF)
            order = np.argsort(d)
            cw = np.cumsum(mw[order]) / mw.sum()
            row[name] = dict(mean=float(np.sum(d * mw) / mw.sum()), p95=float(d[order][np.searchsorted(cw, 0.95)]),
                             max=float(d.max()), back=float(np.sum(de * ew) / ew.sum()))
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build-thick"))
    ap.add_argument("--slice-mm", type=float, default=8.0)
    ap.add_argument("--pixel-mm", type=float, default=1.3)
    ap.add_argument("--sample-mm", type=float, default=0.5)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "thick_slices.md"))
    ap.add_argument("--keep", help="keep the models in this folder (for the figure)")
    ap.add_argument("--load-note", default="", help="what the machine was doing")
    args = ap.parse_args()
    bin_ = os.path.join(args.build, "bin")
    work = args.keep or tempfile.mkdtemp(prefix="bench_thick_")
    os.makedirs(work, exist_ok=True)
    px, sz = args.pixel_mm, args.slice_mm
    for name, sp in (("thick", (px, px, sz)), ("iso", (px, px, px))):
        run([os.path.join(bin_, "make-phantom"), "--out", os.path.join(work, "ph_" + name), "--static", "--modality",
             "labels", "--spacing", *map(str, sp), "--surface-edge", "0.5", "-q"])
    exact = {}
    for name in ("lv_endo", "rv_endo", "epi", "base"):
        m = meshio.read(os.path.join(work, "ph_iso", "surfaces", f"frame_000_{name}.obj"))
        exact[name] = (m.points.astype(float), m.cells_dict["triangle"])
    V, F, off = [], [], 0
    for name in ("lv_endo", "rv_endo", "epi", "base"):
        V.append(exact[name][0])
        F.append(exact[name][1] + off)
        off += len(exact[name][0])
    exact["all"] = (np.vstack(V), np.vstack(F))
    mfi = os.path.join(bin_, "mesh-from-image")
    cases = [("thick, staircase (--thick-slices off)", "ph_thick", ["--thick-slices", "off"]),
             ("thick, interpolated (default)", "ph_thick", []),
             ("isotropic 1.3 mm", "ph_iso", [])]
    rows = []
    for label, ph, extra in cases:
        out = os.path.join(work, "m_" + ph + ("_off" if extra else ""))
        wall, _ = run([mfi, os.path.join(work, ph, "labels.nii.gz"), "--labels", "1", "--out", out, "-q"] + extra)
        r = measure(out, exact, args.sample_mm)
        r.update(label=label, wall=wall, dir=out)
        rows.append(r)
        print(label, json.dumps({k: v for k, v in r.items() if k not in ("dir",)}), flush=True)
    real = []
    if os.path.exists(SUNNYBROOK):
        for label, extra in (("staircase (--thick-slices off)", ["--thick-slices", "off"]), ("interpolated", [])):
            out = os.path.join(work, "sb" + ("_off" if extra else ""))
            wall, _ = run([mfi, SUNNYBROOK, "--labels", "2", "--lv-label", "1", "--out", out, "-q"] + extra)
            r = measure(out, None, args.sample_mm)
            r.update(label=label, wall=wall, dir=out)
            real.append(r)
            print("sunnybrook", label, json.dumps({k: v for k, v in r.items() if k != "dir"}), flush=True)

    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    load = open("/proc/loadavg").read().split()[:3]
    L = ["# Thick slices: shape-based interpolation in mesh-from-image", "",
         f"Machine: {cpu}, nproc {os.cpu_count()}; date {datetime.date.today().isoformat()}; load average at the end "
         f"{' '.join(load)}{' (' + args.load_note + ')' if args.load_note else ''} (shared machine: times are "
         "comparable only within this run).",
         f"Command: `scripts/bench/bench_thick_slices.py --build {os.path.relpath(args.build, ROOT)}`.", "",
         f"Phantom: `make-phantom --static --modality labels --spacing {px:g} {px:g} {sz:g}` (the cine stack) and "
         f"`--spacing {px:g} {px:g} {px:g}` (isotropic), ED, label 1 = myocardium; "
         f"`mesh-from-image LABELS --labels 1` (defaults otherwise). Distances in mm from the model's lv_endo and "
         f"epi to the exact myocardium boundary (make-phantom's lv_endo, rv_endo, epi and base, 0.5 mm edges; "
         "so a triangle tagged differently is not counted as a geometric error), sampled every "
         f"{args.sample_mm:g} mm: area-weighted mean, 95th percentile and max; and the mean from the exact "
         "lv_endo / epi to the model's whole boundary (exact → model, which sees holes and missing caps).", "",
         "| input | tets | min dihedral (°) | tets < 10° | lv_endo: mean / p95 / max | lv_endo exact→model "
         "| epi: mean / p95 / max | epi exact→model | lv_endo boundary loops | base triangles | wall time (s) |",
         "|" + "---|" * 11]
    for r in rows:
        le, ep = r["lv_endo"], r["epi"]
        L.append(f"| {r['label']} | {r['tets']} | {r['min_dihedral']:.1f} | {r['below10']} | "
                 f"{le['mean']:.2f} / {le['p95']:.2f} / {le['max']:.2f} | {le['back']:.2f} | "
                 f"{ep['mean']:.2f} / {ep['p95']:.2f} / {ep['max']:.2f} | {ep['back']:.2f} | {r['lv_loops']} | "
                 f"{r['surfaces'].get('base', 0)} | {r['wall']:.1f} |")
    if real:
        L += ["", "Sunnybrook SCD0000301 ED label (`SCD0000301_frame20_gt.nii.gz`, 256×256×10, 1.289 × 1.289 × 8 mm; "
              "`mesh-from-image LABEL --labels 2 --lv-label 1`). Expert slice-summation volumes: LV cavity 232.7 mL, "
              "myocardium 126.6 mL. LV cavity: the model's lv_endo closed by a fan over each boundary loop.", "",
              "| model | tets | min dihedral (°) | tets < 10° | lv_endo / epi / base triangles | lv_endo boundary loops "
              "| lv_endo manifold | LV cavity (mL) | myocardium (mL) | wall time (s) |", "|" + "---|" * 10]
        for r in real:
            s = r["surfaces"]
            L.append(f"| {r['label']} | {r['tets']} | {r['min_dihedral']:.1f} | {r['below10']} | "
                     f"{s.get('lv_endo', 0)} / {s.get('epi', 0)} / {s.get('base', 0)} | {r['lv_loops']} | "
                     f"{'yes' if r['lv_manifold'] else 'no'} | {r.get('lv_ml', float('nan')):.1f} | {r['myo_ml']:.1f} | "
                     f"{r['wall']:.1f} |")
    L.append("")
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        f.write("\n".join(L))
    print("\n".join(L))


if __name__ == "__main__":
    main()
