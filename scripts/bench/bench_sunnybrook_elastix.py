#!/usr/bin/python3
"""Peer of the real-case benchmark (issue 12): elastix propagation of the experts' ED LV cavity.

Inputs: the cine as a 4D NIfTI (the case's own NIfTI copy), the experts' ED label image on the
DICOM grid and contours.json, both written by `contours-to-labels`, and the ED frame. The label
image is brought onto the NIfTI's grid through the two affines (the copies differ by the order of
their slices; the script checks the index map is an exact axis permutation/flip, else stops).
The cycle is turned to start at ED (frame ED, ED+1, ..., wrapping), every frame k+1 (fixed) is
registered to frame k (moving) with elastix (the B-spline parameters of bench_elastix.py), and
the ED cavity mask is carried to each frame by one transformix resampling through the composed
chain (float mask, linear interpolation). Per frame: the LV cavity volume (sum of the float mask
x voxel volume). At every expert-contoured phase: on each contoured slice, the 0.5 contour of the
propagated mask (skimage find_contours, in the slice's pixel grid, then world mm) against the
expert's polygon (contours.json's file, its pixel points on the DICOM slice -> world mm): the mean
of the two directed mean distances (the experts' vertices to the peer's contour; the peer's
contour, sampled every <= 0.5 mm, to the expert polygon) and the Hausdorff distance, as
lib/analysis/contour_distance.h defines them for the model.

  Usage: bench_sunnybrook_elastix.py NIFTI_4D LABELS_DIR ED_FRAME OUT_DIR [--threads N]
  Prints one JSON object (also OUT_DIR/elastix.json).
"""
import argparse
import json
import os
import sys
import time

import nibabel as nib
import numpy as np
from skimage import measure

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_elastix import PARAMS, propagate_mask  # noqa: E402  (the same registration as the phantom peer)


def read_points(path):
    pts = []
    for line in open(path):
        line = line.strip()
        if line:
            x, y = line.split()[:2]
            pts.append((float(x), float(y)))
    return np.array(pts)


def seg_dist(p, a, b):
    ab = b - a
    l2 = (ab * ab).sum(axis=1)
    s = np.clip(((p - a) * ab).sum(axis=1) / np.where(l2 > 0, l2, 1), 0, 1)
    q = a + s[:, None] * ab
    return np.sqrt(((q - p) ** 2).sum(axis=1)).min()


def contour_distance(peer_polylines, expert):
    """Symmetric mean and Hausdorff distance (mm) between polylines (lists of Nx3 world arrays,
    open or closed) and a closed expert polygon (Mx3)."""
    if not peer_polylines:
        return None
    A = np.concatenate([p[:-1] for p in peer_polylines])
    B = np.concatenate([p[1:] for p in peer_polylines])
    d_e = np.array([seg_dist(q, A, B) for q in expert])
    EA, EB = expert, np.roll(expert, -1, axis=0)
    samples, weights = [], []
    for a, b in zip(A, B):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / 0.5)))
        for k in range(n):
            samples.append(a + (k + 0.5) / n * (b - a))
            weights.append(np.linalg.norm(b - a) / n)
    d_m = np.array([seg_dist(q, EA, EB) for q in samples])
    w = np.array(weights)
    m2e = float((d_m * w).sum() / w.sum())
    e2m = float(d_e.mean())
    return {"mean_mm": 0.5 * (m2e + e2m), "model_to_expert_mm": m2e, "expert_to_model_mm": e2m,
            "hausdorff_mm": float(max(d_e.max(), d_m.max()))}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("nifti")
    ap.add_argument("labels_dir")
    ap.add_argument("ed_frame", type=int)
    ap.add_argument("out")
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    cj = json.load(open(os.path.join(a.labels_dir, "contours.json")))
    img = nib.load(a.nifti)
    data = np.asarray(img.dataobj, dtype=np.float32)
    aff = img.affine
    nf = data.shape[3]
    ed = a.ed_frame
    lab_img = nib.load(os.path.join(a.labels_dir, "labels_phase%02d.nii.gz" % ed))
    lab_d = np.asarray(lab_img.dataobj)
    # DICOM-grid index -> NIfTI index: must be an exact permutation/flip of the axes.
    M = np.linalg.inv(aff) @ lab_img.affine
    R = np.round(M[:3, :3])
    if np.abs(M[:3, :3] - R).max() > 1e-3 or np.abs(M[:3, 3] - np.round(M[:3, 3])).max() > 1e-2 or \
            sorted(np.abs(R).sum(axis=0)) != [1, 1, 1]:
        raise SystemExit("the label grid is not the NIfTI grid up to an axis flip:\n%s" % M)
    ijk = np.indices(lab_d.shape).reshape(3, -1)
    to = (R @ ijk + np.round(M[:3, 3])[:, None]).astype(int)
    lab = np.zeros(data.shape[:3], dtype=lab_d.dtype)
    lab[to[0], to[1], to[2]] = lab_d.reshape(-1)
    vox_ml = abs(np.linalg.det(aff[:3, :3])) / 1000.0
    order = [(ed + k) % nf for k in range(nf)]  # the cycle from ED
    t0 = time.time()
    par = os.path.join(a.out, "bspline.txt")
    open(par, "w").write(PARAMS)
    frames = []
    for k, f in enumerate(order):
        fk = os.path.join(a.out, "frame_%03d.nii.gz" % k)
        nib.save(nib.Nifti1Image(data[..., f], aff), fk)
        frames.append(fk)
    cavity0 = (lab == 1).astype(np.float32)
    mask0 = os.path.join(a.out, "mask_000.nii.gz")
    nib.save(nib.Nifti1Image(cavity0, aff), mask0)
    masks = propagate_mask(frames, mask0, cavity0, par, a.out, a.threads)
    wall = time.time() - t0
    vols = [float(m.sum() * vox_ml) for m in masks]
    # Contour distances at every contoured phase, on the DICOM slices (mapped onto the NIfTI grid).
    lab_aff = lab_img.affine
    rows = []
    for c in cj["contours"]:
        if c["kind"] != "endo":
            continue
        pos = order.index(c["phase"])
        pix = read_points(c["file"])
        k_d = c["slice"]
        world = (lab_aff @ np.c_[pix[:, 0], pix[:, 1], np.full(len(pix), k_d), np.ones(len(pix))].T)[:3].T
        k_n = int(round((np.linalg.inv(aff) @ np.r_[world[0], 1])[2]))
        sl = masks[pos][:, :, k_n]
        lines = []
        for cl in measure.find_contours(sl, 0.5):
            ii = np.c_[cl[:, 0], cl[:, 1], np.full(len(cl), k_n), np.ones(len(cl))]
            lines.append((aff @ ii.T)[:3].T)
        d = contour_distance(lines, world)
        rows.append({"phase": c["phase"], "slice": k_d, "file": os.path.basename(c["file"]),
                     **(d if d else {"mean_mm": None})})
    phases = {}
    for r in rows:
        p = phases.setdefault(r["phase"], {"phase": r["phase"], "slices": 0, "with_contour": 0, "mean_mm": 0.0,
                                           "max_hausdorff_mm": 0.0})
        p["slices"] += 1
        if r["mean_mm"] is not None:
            p["with_contour"] += 1
            p["mean_mm"] += r["mean_mm"]
            p["max_hausdorff_mm"] = max(p["max_hausdorff_mm"], r["hausdorff_mm"])
    for p in phases.values():
        p["mean_mm"] = p["mean_mm"] / p["with_contour"] if p["with_contour"] else None
    expert = {p["phase"]: p["cavity_ml"] for p in cj["phases"] if p.get("endo_slices")}
    result = {"status": "ok", "wall_s": wall, "frames": nf, "order": order, "volumes_ml": vols,
              "edv_ml": max(vols), "esv_ml": min(vols), "ef_percent": 100 * (max(vols) - min(vols)) / max(vols),
              "volume_at_contoured_phases_ml": {str(p): vols[order.index(p)] for p in expert},
              "expert_ml": {str(p): v for p, v in expert.items()},
              "contours": rows, "phases": list(phases.values())}
    json.dump(result, open(os.path.join(a.out, "elastix.json"), "w"), indent=1)
    print(json.dumps({k: v for k, v in result.items() if k not in ("contours", "volumes_ml")}))


if __name__ == "__main__":
    main()
