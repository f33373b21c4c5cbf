#!/usr/bin/python3
"""Atlas alignment and labelling against a known truth, with elastix as the peer.

The "patient" is the sample atlas's own heart (scripts/atlas_phantom.json) moved by a known
similarity x -> s R x + t: every length parameter of the phantom scaled by s, its centre and
axes moved by (R, t), so the patient's myocardium is exactly the atlas's under the transform.
For each transform: make-phantom renders the patient's labels (1.5 mm) and its own zones (the
zone truth); mesh-from-image meshes it (CGAL, as the main job); label-mesh aligns the atlas
(sample_data/atlas/atlas_zones.nii.gz, 2 mm) and labels the tets. The error of an alignment is
the distance, over the mesh nodes, between where it maps a node into the atlas and where the
inverse of the true transform does (max and RMS, mm); the zones are scored by the share of tets
whose zone is the patient's own zone at their centroid.

The peer is elastix 5 (Debian's), registering the atlas myocardium mask (moving) to the
patient's (fixed) with an affine transform (Debian's build has no SimilarityTransform;
centre-of-gravity start, 3 resolutions, mean squares, adaptive stochastic gradient descent); its
transform (fixed -> moving in ITK's LPS frame) is evaluated on the same nodes. Times are wall times of the alignment alone: for
proheart, label-mesh with the atlas minus label-mesh without it (tagging and AHA cancel).

Writes scripts/bench/results/atlas.md. Usage: scripts/bench/bench_atlas.py [--build build]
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

import h5py
import nibabel as nib
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LENGTHS = ["lv_endo_radius_mm", "lv_endo_half_length_mm", "lv_wall_mm", "lv_apex_wall_mm", "base_height_mm",
           "rv_center_x_mm", "rv_center_z_mm", "rv_radius_x_mm", "rv_radius_y_mm", "rv_half_length_mm", "rv_wall_mm"]


def rotation(axis, deg):
    a = np.asarray(axis, float)
    a /= np.linalg.norm(a)
    t = np.radians(deg)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K


def moved_params(p, s, R, t):
    """The phantom parameters of the heart x -> s R x + t."""
    q = dict(p)
    for k in LENGTHS:
        q[k] = p[k] * s
    ez = np.asarray(p["long_axis"], float)
    ez /= np.linalg.norm(ez)
    ex = np.asarray(p["rv_direction"], float)
    ex = ex - ex.dot(ez) * ez
    ex /= np.linalg.norm(ex)
    q["long_axis"] = list(R @ ez)
    q["rv_direction"] = list(R @ ex)
    q["center_mm"] = list(s * R @ np.asarray(p["center_mm"], float) + t)
    return q


def run(cmd, **kw):
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"bench_atlas: {' '.join(cmd)} failed:\n{r.stdout}\n{r.stderr}")
    return dt, r.stdout


def metadata(h5):
    with h5py.File(h5, "r") as f:
        a = f.attrs["metadata"]
        return json.loads(a.decode() if isinstance(a, bytes) else a)


def versor_matrix(v):
    x, y, z = v
    w = np.sqrt(max(0.0, 1 - x * x - y * y - z * z))
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def elastix_map(tp_file):
    """The fixed -> moving map of an elastix transform file (similarity or affine), in NIfTI RAS (4x4)."""
    vals = {}
    for line in open(tp_file):
        line = line.strip()
        if line.startswith("(") and line.endswith(")"):
            parts = line[1:-1].split()
            vals[parts[0]] = parts[1:]
    p = [float(x) for x in vals["TransformParameters"]]
    c = np.array([float(x) for x in vals["CenterOfRotationPoint"]])
    kind = vals["Transform"][0].strip('"')
    if kind == "SimilarityTransform":  # versor, translation, scale
        A, t = p[6] * versor_matrix(p[0:3]), np.array(p[3:6])
    elif kind == "AffineTransform":  # matrix row by row, translation
        A, t = np.array(p[0:9]).reshape(3, 3), np.array(p[9:12])
    else:
        sys.exit(f"bench_atlas: unexpected elastix transform {kind}")
    b = c + t - A @ c  # y = A (x - c) + c + t in LPS
    F = np.diag([-1.0, -1.0, 1.0])  # RAS <-> LPS
    M = np.eye(4)
    M[:3, :3] = F @ A @ F
    M[:3, 3] = F @ b
    return M


ELASTIX_PARAMS = """(FixedInternalImagePixelType "float")
(MovingInternalImagePixelType "float")
(FixedImageDimension 3)
(MovingImageDimension 3)
(Registration "MultiResolutionRegistration")
(FixedImagePyramid "FixedSmoothingImagePyramid")
(MovingImagePyramid "MovingSmoothingImagePyramid")
(Interpolator "LinearInterpolator")
(ResampleInterpolator "FinalBSplineInterpolator")
(FinalBSplineInterpolationOrder 1)
(Resampler "DefaultResampler")
(Metric "AdvancedMeanSquares")
(Optimizer "AdaptiveStochasticGradientDescent")
(Transform "AffineTransform")
(AutomaticTransformInitialization "true")
(AutomaticTransformInitializationMethod "CenterOfGravity")
(AutomaticScalesEstimation "true")
(NumberOfResolutions 3)
(MaximumNumberOfIterations 500)
(NumberOfSpatialSamples 4096)
(NewSamplesEveryIteration "true")
(ImageSampler "RandomCoordinate")
(HowToCombineTransforms "Compose")
(WriteResultImage "false")
(ResultImagePixelType "float")
(DefaultPixelValue 0)
"""


def mask_image(labels_path, out_path, is_zones):
    img = nib.load(labels_path)
    d = np.asanyarray(img.dataobj)
    m = (d > 0) if is_zones else (d == 1)
    nib.save(nib.Nifti1Image(m.astype(np.float32), img.affine), out_path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    args = ap.parse_args()
    b = os.path.join(args.build, "bin")
    atlas_dir = os.path.join(ROOT, "sample_data", "atlas")
    atlas_zones = os.path.join(atlas_dir, "atlas_zones.nii.gz")
    p = json.load(open(os.path.join(ROOT, "scripts", "atlas_phantom.json")))  # every length is set there
    cases = [("rotation 20 deg, scale 1.10", 1.10, rotation([1, 1, 0], 20), np.array([10.0, -5.0, 8.0])),
             ("rotation 45 deg, scale 0.90", 0.90, rotation([0.2, -1, 0.5], 45), np.array([-20.0, 12.0, -6.0])),
             ("rotation 150 deg, scale 1.20", 1.20, rotation([1, 0.3, -0.4], 150), np.array([5.0, 30.0, -15.0]))]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        atlas_mask = os.path.join(tmp, "atlas_mask.nii.gz")
        mask_image(atlas_zones, atlas_mask, True)
        pfile = os.path.join(tmp, "elastix.txt")
        open(pfile, "w").write(ELASTIX_PARAMS)
        for k, (name, s, R, t) in enumerate(cases):
            d = os.path.join(tmp, f"case{k}")
            os.makedirs(d)
            json.dump(moved_params(p, s, R, t), open(os.path.join(d, "params.json"), "w"))
            run([os.path.join(b, "make-phantom"), "--out", os.path.join(d, "ph"), "--params", os.path.join(d, "params.json"),
                 "--modality", "labels", "--static", "--spacing", "1.5", "1.5", "1.5", "--atlas", "--no-surfaces", "-q"])
            labels = os.path.join(d, "ph", "labels.nii.gz")
            run([os.path.join(b, "mesh-from-image"), labels, "--labels", "1", "--no-anatomy", "--out", os.path.join(d, "m"), "-q"])
            model = os.path.join(d, "m", "heart.h5")
            t_plain, _ = run([os.path.join(b, "label-mesh"), model, "-o", os.path.join(d, "plain.h5"), "--label-image", labels, "-q"])
            t_atlas, _ = run([os.path.join(b, "label-mesh"), model, "-o", os.path.join(d, "atlas.h5"), "--label-image", labels,
                              "--atlas", atlas_zones, "-q"])
            meta = metadata(os.path.join(d, "atlas.h5"))
            M_ours = np.array(meta["anatomy"]["atlas"]["alignment"]["mesh_to_atlas"])
            with h5py.File(os.path.join(d, "atlas.h5"), "r") as f:
                P = f["mesh/points"][:]
                T = f["mesh/tets"][:]
                zones = f["cells/labels"][:]
            truth = (P - t) @ R / s  # the inverse map: R^T (p - t) / s, row-wise
            # Zones: the patient's own zone at each tet centroid (nearest voxel of its 1.5 mm zone image).
            zimg = nib.load(os.path.join(d, "ph", "atlas_zones.nii.gz"))
            zdat = np.asanyarray(zimg.dataobj)
            cen = P[T].mean(axis=1)
            ijk = np.rint(np.c_[cen, np.ones(len(cen))] @ np.linalg.inv(zimg.affine).T)[:, :3].astype(int)
            ijk = np.clip(ijk, 0, np.array(zdat.shape) - 1)
            own = zdat[ijk[:, 0], ijk[:, 1], ijk[:, 2]]
            inside = own > 0
            ours_zone = float(np.mean(zones[inside] == own[inside]))

            def err(M):
                q = P @ M[:3, :3].T + M[:3, 3]
                e = np.linalg.norm(q - truth, axis=1)
                return e.max(), np.sqrt(np.mean(e * e))

            e_max, e_rms = err(M_ours)
            rows.append((name, "proheart (moments + ICP)", t_atlas - t_plain, e_max, e_rms, ours_zone))
            # elastix
            fixed = os.path.join(d, "fixed.nii.gz")
            mask_image(labels, fixed, False)
            ex_out = os.path.join(d, "elastix")
            os.makedirs(ex_out)
            t_ex, _ = run(["elastix", "-f", fixed, "-m", atlas_mask, "-p", pfile, "-out", ex_out, "-threads", "1"])
            M_ex = elastix_map(os.path.join(ex_out, "TransformParameters.0.txt"))
            e_max_x, e_rms_x = err(M_ex)
            rows.append((name, "elastix 5 (affine, mean squares)", t_ex, e_max_x, e_rms_x, float("nan")))
            print(f"{name}: proheart {t_atlas - t_plain:.2f} s max {e_max:.2f} mm RMS {e_rms:.2f} mm zones {ours_zone:.3f}; "
                  f"elastix {t_ex:.2f} s max {e_max_x:.2f} mm RMS {e_rms_x:.2f} mm", flush=True)

    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    out = os.path.join(ROOT, "scripts", "bench", "results", "atlas.md")
    with open(out, "w") as f:
        f.write("# Atlas alignment (`scripts/bench/bench_atlas.py`)\n\n")
        f.write(f"Machine: {cpu}, {os.cpu_count()} cores; {platform.platform()}; date "
                f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC.\n\n")
        f.write("Patient: the sample atlas's heart moved by a known similarity (all lengths scaled, centre and axes "
                "moved), labels at 1.5 mm, meshed by mesh-from-image (CGAL). Atlas: `sample_data/atlas` (2 mm). "
                "Error: distance over the mesh nodes between the found mesh -> atlas map and the true inverse "
                "transform. Zones: share of tets (inside the patient's myocardium at their centroid) that get "
                "the patient's own zone. Time: the alignment alone, one thread.\n\n")
        f.write("| transform | method | time (s) | max error (mm) | RMS error (mm) | tets in their own zone |\n")
        f.write("|---|---|---|---|---|---|\n")
        for name, method, tt, emax, erms, z in rows:
            zs = "-" if z != z else f"{100 * z:.1f}%"
            f.write(f"| {name} | {method} | {tt:.2f} | {emax:.2f} | {erms:.2f} | {zs} |\n")
        by = {}
        for name, method, tt, emax, erms, z in rows:
            by.setdefault(name, []).append((tt, erms))
        f.write("\nRatio (elastix time / proheart time, same input): " +
                ", ".join(f"{n}: {v[1][0] / v[0][0]:.1f}x" for n, v in by.items()) + ".\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
