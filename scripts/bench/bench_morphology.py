#!/usr/bin/python3
"""Distance transform and ball erosion: proheart (lib/image) against scipy.ndimage.

On a 256^3 noisy spherical shell mask (1 mm voxels by default), in the same run and on the same
file:
  - proheart distance_transform (exact EDT, mm)   vs  scipy.ndimage.distance_transform_edt
  - proheart erode(mask, r) with a ball of r mm   vs  scipy.ndimage.binary_erosion with the
    ball structuring element {d : |d|_mm <= r} and border_value=0 (outside = background, the
    convention of lib/image/morphology.h), for r = 1, 3, 6, 10 mm.
Both run single-threaded (scipy.ndimage is single-threaded; the proheart driver has no threads).
The results are compared (max |EDT difference| in mm, number of differing erosion voxels), and
the times (min over the repetitions of wall and process CPU time) and their ratios are printed
and written to scripts/bench/results/morphology.md with the machine and the date.

Usage (from the source tree, after building the driver):
  cmake --build build --target bench_morphology_driver
  /usr/bin/python3 scripts/bench/bench_morphology.py [--build build] [--size 256] [--repeat 3]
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
from scipy import ndimage

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def noisy_shell(n, spacing, seed=1):
    """A spherical shell (radii 0.23 n and 0.43 n mm at 1 mm) with a smooth random boundary
    perturbation (+-3 mm) and sparse salt-and-pepper noise (1e-5 of the voxels flipped, so a
    10 mm ball rarely meets a pinhole and the eroded shell stays): a noisy segmentation mask.
    Indexed [x, y, z] (nibabel's order: axis 0 is the NIfTI i)."""
    rng = np.random.default_rng(seed)
    c = (n - 1) / 2.0
    x, y, z = np.ogrid[0:n, 0:n, 0:n]
    r = np.sqrt(((x - c) * spacing[0]) ** 2 + ((y - c) * spacing[1]) ** 2 + ((z - c) * spacing[2]) ** 2)
    coarse = rng.normal(0.0, 1.0, (n // 16 + 1,) * 3)
    r = r + ndimage.zoom(coarse, 16, order=1)[:n, :n, :n] * 3.0
    m = (r > 0.23 * n) & (r < 0.43 * n)
    m ^= rng.random(m.shape) < 1e-5
    return m.astype(np.uint8)


def ball(radius_mm, spacing):
    R = [int(np.floor(radius_mm / s)) for s in spacing]
    g = np.mgrid[-R[0]:R[0] + 1, -R[1]:R[1] + 1, -R[2]:R[2] + 1].astype(np.float64)
    d2 = (spacing[0] ** 2 * g[0] ** 2 + spacing[1] ** 2 * g[1] ** 2) + spacing[2] ** 2 * g[2] ** 2
    return d2 <= radius_mm * radius_mm


def timed(f, repeat):
    wall, cpu, out = [], [], None
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        out = f()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return out, wall, cpu


def machine():
    cpu = "unknown"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    return cpu, os.cpu_count(), os.getloadavg()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"), help="CMake build folder with bin/bench_morphology_driver")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--spacing", type=float, nargs=3, default=[1.0, 1.0, 1.0], help="voxel size (mm)")
    ap.add_argument("--radii", type=float, nargs="+", default=[1, 3, 6, 10], help="erosion radii (mm)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "morphology.md"))
    a = ap.parse_args()

    driver = os.path.join(a.build, "bin", "bench_morphology_driver")
    if not os.path.exists(driver):
        sys.exit(f"{driver} not found: cmake --build {a.build} --target bench_morphology_driver")
    work = tempfile.mkdtemp(prefix="bench_morphology_")
    sp = a.spacing
    mask = noisy_shell(a.size, sp)
    affine = np.diag([sp[0], sp[1], sp[2], 1.0])
    mask_path = os.path.join(work, "mask.nii")
    nib.save(nib.Nifti1Image(mask, affine), mask_path)
    print(f"mask {mask.shape} spacing {sp} mm, {int(mask.sum())} foreground voxels ({100 * mask.mean():.1f}%) -> {mask_path}")

    radii_s = [("%g" % r) for r in a.radii]
    proc = subprocess.run([driver, mask_path, work, str(a.repeat)] + radii_s, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"driver failed ({proc.returncode}): {proc.stderr}")
    ours = [json.loads(l) for l in proc.stdout.splitlines() if l.startswith("{")]
    ours_edt = next(o for o in ours if o["op"] == "edt")
    ours_erode = {("%g" % o["radius_mm"]): o for o in ours if o["op"] == "erode"}

    m = mask.astype(bool)
    rows = []
    # EDT: distance of every voxel to the nearest foreground voxel = scipy's EDT of the complement.
    ref, wall, cpu = timed(lambda: ndimage.distance_transform_edt(~m, sampling=sp), a.repeat)
    got = np.asanyarray(nib.load(os.path.join(work, "edt.nii")).dataobj)
    err = float(np.max(np.abs(got - ref)))
    rows.append(("EDT (distance_transform_edt)", "-", ours_edt, wall, cpu, f"max abs diff {err:.2e} mm"))
    del ref, got
    for r, rs in zip(a.radii, radii_s):
        se = ball(r, sp)
        # scipy's erosion costs grow with the ball (minutes at 10 mm on 256^3): run it once there.
        peer_repeat = a.repeat if r < 6 else 1
        ref, wall, cpu = timed(lambda: ndimage.binary_erosion(m, structure=se, border_value=0), peer_repeat)
        got = np.asanyarray(nib.load(os.path.join(work, f"erode_{rs}.nii")).dataobj).astype(bool)
        diff = int(np.count_nonzero(got != ref))
        rows.append((f"erosion, ball r = {rs} mm ({int(se.sum())} voxels)", rs, ours_erode[rs], wall, cpu,
                     f"{diff} voxels differ ({int(ref.sum())} remain)"))

    cpu_model, ncpu, load = machine()
    lines = []
    lines.append("# Distance transform and ball erosion: proheart vs scipy.ndimage\n")
    lines.append(f"- Date: {datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}")
    lines.append(f"- Machine: {cpu_model}, nproc = {ncpu}, load average at the end {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}"
                 " (the machine is shared; CPU times are the fairer comparison when it is busy)")
    lines.append(f"- Python {platform.python_version()}, numpy {np.__version__}, scipy {__import__('scipy').__version__}; proheart Release build ({a.build})")
    lines.append(f"- Input: {a.size}^3 noisy spherical shell, spacing {sp} mm, {int(mask.sum())} foreground voxels; the same .nii file for both")
    lines.append(f"- Single-threaded, min over {a.repeat} runs (scipy's erosion at r >= 6 mm: 1 run); times of the call only (no file I/O)")
    lines.append("- Command: `/usr/bin/python3 scripts/bench/bench_morphology.py " + " ".join(sys.argv[1:]) + "`\n")
    lines.append("| operation | proheart wall (s) | scipy wall (s) | speed-up (wall) | proheart CPU (s) | scipy CPU (s) | speed-up (CPU) | agreement |")
    lines.append("|---|---:|---:|---:|---:|---:|---:|---|")
    for name, _, o, wall, cpu, agree in rows:
        ow, oc = min(o["wall_s"]), min(o["cpu_s"])
        sw, sc = min(wall), min(cpu)
        lines.append(f"| {name} | {ow:.3f} | {sw:.3f} | {sw / ow:.1f}x | {oc:.3f} | {sc:.3f} | {sc / oc:.1f}x | {agree} |")
    text = "\n".join(lines) + "\n"
    print(text)
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as f:
        f.write(text)
    print(f"written {a.out}")


if __name__ == "__main__":
    main()
