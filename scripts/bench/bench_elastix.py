#!/usr/bin/python3
"""Peer of the segmentation benchmark (issue 11): elastix propagation of the ED LV-blood mask.

For a make-phantom sequence (4D image.nii.gz + truth.json, and a 4D label sequence on the same
grid whose frame 0 is the ED segmentation), every frame k+1 (fixed) is registered to frame k
(moving) with elastix (B-spline, mean squares, 3-level smoothing pyramid), so that T_k maps a
point of frame k+1 to frame k. The ED LV-blood mask (label 2) is carried to frame k by one
transformix resampling through the composed chain T_0(T_1(...T_{k-1}(x))) (elastix
"Compose" with InitialTransformParametersFileName), as a float mask with linear
interpolation; its per-frame LV volume is the sum of the float mask times the voxel volume
(partial volume). EF = (Vmax - Vmin) / Vmax over the frames; ESV error at the smallest-volume
frame against the truth's smallest frame volume; the ES surface error is the mean absolute
distance from the vertices of the true ES LV endocardial surface (truth.json's per-frame OBJ, world mm) to the 0.5
level of the propagated mask (upsampled to 1 mm, Euclidean distance transforms). The wall time
covers the splitting, all registrations and all transformix runs (not the surface error).

  Usage: bench_elastix.py SEQ_DIR LABELS_4D OUT_DIR [--threads N]
  Prints one JSON object (also written to OUT_DIR/elastix.json).
"""
import argparse
import json
import os
import subprocess
import sys
import time

import nibabel as nib
import numpy as np
from scipy import ndimage

PARAMS = """// B-spline frame-to-frame registration for the proheart segmentation benchmark peer
(FixedInternalImagePixelType "float")
(MovingInternalImagePixelType "float")
(FixedImageDimension 3)
(MovingImageDimension 3)
(UseDirectionCosines "true")
(Registration "MultiResolutionRegistration")
(Interpolator "BSplineInterpolator")
(ResampleInterpolator "FinalBSplineInterpolator")
(Resampler "DefaultResampler")
(FixedImagePyramid "FixedSmoothingImagePyramid")
(MovingImagePyramid "MovingSmoothingImagePyramid")
(Optimizer "AdaptiveStochasticGradientDescent")
(Transform "BSplineTransform")
(Metric "AdvancedMeanSquares")
(AutomaticScalesEstimation "true")
(AutomaticTransformInitialization "false")
(HowToCombineTransforms "Compose")
(NumberOfResolutions 3)
// in-plane 1.5-2 mm voxels are smoothed more than the (often 8 mm) slices
(ImagePyramidSchedule 4 4 1  2 2 1  1 1 1)
(FinalGridSpacingInPhysicalUnits 12.0)
(GridSpacingSchedule 4.0 2.0 1.0)
(MaximumNumberOfIterations 300)
(ImageSampler "RandomCoordinate")
(NumberOfSpatialSamples 5000)
(NewSamplesEveryIteration "true")
(CheckNumberOfSamples "true")
(BSplineInterpolationOrder 1)
(FinalBSplineInterpolationOrder 1)
(DefaultPixelValue 0)
(WriteResultImage "false")
(ResultImagePixelType "float")
(ResultImageFormat "nii.gz")
(WriteTransformParametersEachIteration "false")
(WriteTransformParametersEachResolution "false")
(ShowExactMetricValue "false")
"""


def run(cmd, log):
    with open(log, "w") as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        tail = open(log).read().strip().splitlines()[-3:]
        raise RuntimeError("%s failed (%d): %s" % (os.path.basename(cmd[0]), r.returncode, " | ".join(tail)))


def read_obj_vertices(path):
    v = []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                v.append([float(x) for x in line.split()[1:4]])
    return np.array(v)


def read_vtp_triangles(path):
    """Points and triangles of a segment-sequence surface (VTP, raw appended, UInt64 headers)."""
    import re
    raw = open(path, "rb").read()
    head, _, rest = raw.partition(b'<AppendedData encoding="raw">')
    data = rest[rest.index(b"_") + 1:]
    arrays = {}
    for m in re.finditer(rb'<DataArray type="(\w+)" Name="(\w+)"[^>]*offset="(\d+)"', head):
        typ, name, off = m.group(1).decode(), m.group(2).decode(), int(m.group(3))
        n = int(np.frombuffer(data[off:off + 8], dtype="<u8")[0])
        dt = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4", "UInt64": "<u8"}[typ]
        arrays[name] = np.frombuffer(data[off + 8:off + 8 + n], dtype=dt)
    pts = arrays["Points"].reshape(-1, 3)
    off = arrays["offsets"]
    if np.any(np.diff(np.r_[0, off]) != 3):
        raise RuntimeError("%s: not all polygons are triangles" % path)
    return pts, arrays["connectivity"].reshape(-1, 3)


def mesh_surface_error(vtp, obj, step=0.3):
    """Mean |distance| (mm) from the vertices of obj to the triangles of vtp (densely sampled)."""
    from scipy.spatial import cKDTree
    pts, tri = read_vtp_triangles(vtp)
    a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    edge = max(np.linalg.norm(b - a, axis=1).max(), np.linalg.norm(c - a, axis=1).max(),
               np.linalg.norm(c - b, axis=1).max())
    n = max(1, int(np.ceil(edge / step)))
    uv = np.array([(i / n, j / n) for i in range(n + 1) for j in range(n + 1 - i)])
    samples = (a[:, None, :] + uv[None, :, 0:1] * (b - a)[:, None, :] + uv[None, :, 1:2] * (c - a)[:, None, :])
    d, _ = cKDTree(samples.reshape(-1, 3)).query(read_obj_vertices(obj))
    return float(np.mean(d))


def surface_error(mask, affine, vertices, step=1.0):
    """Mean |distance| (mm) from vertices (world mm, NIfTI frame) to the 0.5 level of mask."""
    sp = np.sqrt((affine[:3, :3] ** 2).sum(axis=0))
    zoom = sp / step
    up = ndimage.zoom(mask.astype(np.float32), zoom, order=1, grid_mode=False) >= 0.5
    # voxel i of up lies at original index i / zoom' (grid_mode False keeps the end points)
    scale = (np.array(mask.shape) - 1) / (np.array(up.shape) - 1)
    fsp = sp * scale  # fine-grid spacing (mm), about step on each axis
    d_out = ndimage.distance_transform_edt(~up, sampling=fsp)
    d_in = ndimage.distance_transform_edt(up, sampling=fsp)
    # the level set lies about half a fine step beyond the boundary voxel centres
    h = 0.5 * float(fsp.min())
    sdf = np.where(up, -(d_in - h), d_out - h)
    ijk = np.linalg.solve(affine, np.c_[vertices, np.ones(len(vertices))].T)[:3]
    fine = ijk / scale[:, None]
    d = ndimage.map_coordinates(sdf, fine, order=1, mode="nearest")
    return float(np.mean(np.abs(d))), float(np.mean(d))


def propagate_mask(frames, mask0, mask0_array, par, out, threads):
    """Registers every frame k+1 (fixed) to frame k (moving) with elastix (parameter file `par`),
    so that T_k maps a point of frame k+1 to frame k, and carries the mask of frame 0 (file
    `mask0`, array `mask0_array`) to every frame k by one transformix resampling through the
    composed chain T_0(T_1(...T_{k-1}(x))) (elastix "Compose" with
    InitialTransformParametersFileName). Returns the float masks, clipped to [0, 1]."""
    nf = len(frames)
    tp = []
    for k in range(nf - 1):
        d = os.path.join(out, "reg_%03d" % k)
        os.makedirs(d, exist_ok=True)
        run(["/usr/bin/elastix", "-f", frames[k + 1], "-m", frames[k], "-p", par, "-out", d,
             "-threads", str(threads)], os.path.join(d, "run.log"))
        tp.append(open(os.path.join(d, "TransformParameters.0.txt")).read())
    masks = [mask0_array]
    for k in range(1, nf):
        d = os.path.join(out, "chain_%03d" % k)
        os.makedirs(d, exist_ok=True)
        # chain for frame k: T_0 outermost, its initial T_1, ..., T_{k-1} innermost
        names = [os.path.join(d, "T_%03d.txt" % j) for j in range(k)]
        for j in range(k):
            init = names[j + 1] if j + 1 < k else "NoInitialTransform"
            txt = "\n".join(
                '(InitialTransformParametersFileName "%s")' % init
                if line.startswith("(InitialTransformParametersFileName") else
                '(HowToCombineTransforms "Compose")' if line.startswith("(HowToCombineTransforms") else line
                for line in tp[j].splitlines())
            open(names[j], "w").write(txt + "\n")
        run(["/usr/bin/transformix", "-in", mask0, "-tp", names[0], "-out", d, "-threads", str(threads)],
            os.path.join(d, "run.log"))
        res = [f for f in os.listdir(d) if f.startswith("result.")]
        if not res:
            raise RuntimeError("transformix wrote no result for frame %d" % k)
        m = np.asarray(nib.load(os.path.join(d, res[0])).dataobj, dtype=np.float32)
        masks.append(np.clip(m, 0.0, 1.0))
    return masks


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("seq")
    ap.add_argument("labels")
    ap.add_argument("out")
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    truth = json.load(open(os.path.join(a.seq, "truth.json")))
    result = {"status": "ok"}
    t0 = time.time()
    try:
        img = nib.load(os.path.join(a.seq, "image.nii.gz"))
        data = np.asarray(img.dataobj, dtype=np.float32)
        aff = img.affine
        nf = data.shape[3]
        lab = np.asarray(nib.load(a.labels).dataobj)
        lab0 = lab[..., 0] if lab.ndim == 4 else lab
        if lab0.shape != data.shape[:3]:
            raise RuntimeError("label grid %s is not the image grid %s" % (lab0.shape, data.shape[:3]))
        vox_ml = abs(np.linalg.det(aff[:3, :3])) / 1000.0
        par = os.path.join(a.out, "bspline.txt")
        open(par, "w").write(PARAMS)
        frames = []
        for k in range(nf):
            fk = os.path.join(a.out, "frame_%03d.nii.gz" % k)
            nib.save(nib.Nifti1Image(data[..., k], aff), fk)
            frames.append(fk)
        mask0 = os.path.join(a.out, "mask_000.nii.gz")
        nib.save(nib.Nifti1Image((lab0 == 2).astype(np.float32), aff), mask0)
        masks = propagate_mask(frames, mask0, (lab0 == 2).astype(np.float32), par, a.out, a.threads)
        wall = time.time() - t0
        vols = [float(m.sum() * vox_ml) for m in masks]
        tv = [f["lv_volume_ml"] for f in truth["frames"]]
        vmax, vmin = max(vols), min(vols)
        ef = (vmax - vmin) / vmax
        ef_true = truth["summary"].get("lv_ef_frames", (max(tv) - min(tv)) / max(tv))
        es = int(np.argmin(vols))
        es_true = int(np.argmin(tv))
        result.update({
            "frames": nf, "voxels": int(np.prod(data.shape[:3])), "wall_s": wall, "lv_volume_ml": vols, "lv_volume_true_ml": tv,
            "ef_percent": 100 * ef, "ef_true_percent": 100 * ef_true, "ef_error_points": 100 * (ef - ef_true),
            "es_frame": es, "es_frame_true": es_true, "esv_ml": vmin, "esv_error_ml": vmin - min(tv),
            "edv_error_ml": vols[0] - tv[0],
            "max_volume_error_ml": float(max(abs(v - t) for v, t in zip(vols, tv))),
        })
        surf = truth["frames"][es_true].get("surfaces", {}).get("lv_endo")
        sp = os.path.join(a.seq, surf) if surf else None
        if sp and os.path.exists(sp):
            verts = read_obj_vertices(sp)
            mae, bias = surface_error(masks[es_true], aff, verts)
            ed_obj = os.path.join(a.seq, truth["frames"][0]["surfaces"]["lv_endo"])
            mae0, _ = surface_error(masks[0], aff, read_obj_vertices(ed_obj))
            result.update({"es_surface_error_mm": mae, "es_surface_bias_mm": bias,
                           "ed_surface_error_mm": mae0})
    except Exception as e:  # recorded, not hidden
        result.update({"status": "failed: %s" % str(e).replace(",", ";")[:200], "wall_s": time.time() - t0})
    json.dump(result, open(os.path.join(a.out, "elastix.json"), "w"), indent=1)
    print(json.dumps(result))
    return 0 if result["status"] == "ok" else 1


if __name__ == "__main__":
    sys.exit(main())
