"""Fixtures of the proheart Python tests: the module (build/python on PYTHONPATH), the CLI tools
beside it (build/bin) and a coarse mesh of the sample heart made by mesh-from-image, which every
comparison shares (meshed once per session)."""

import json
import os
import subprocess
from pathlib import Path

import pytest

import proheart

ROOT = Path(__file__).resolve().parents[2]
SAMPLE_LABELS = ROOT / "sample_data" / "static" / "labels.nii.gz"
# Coarse meshing options (tests/ep/test_ep_phantom_heart.cpp's): a few thousand tets in ~1 s.
COARSE = {"cell_size_mm": 5.0, "facet_size_mm": 5.0, "decimate_faces": 3000}
COARSE_ARGS = ["--labels", "1", "--cell-size", "5", "--facet-size", "5", "--decimate-faces", "3000"]


def tools_dir() -> Path:
    env = os.environ.get("PROHEART_TOOLS_DIR")
    if env:
        return Path(env)
    return Path(proheart.__file__).resolve().parent.parent / "bin"  # <build>/python/.. -> <build>/bin


def run_tool(name, *args, expect=0):
    exe = tools_dir() / name
    assert exe.exists(), f"{exe} is not built (cmake --build <build> --target {name})"
    r = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == expect, f"{name} exited {r.returncode}:\n{r.stdout}\n{r.stderr}"
    return r


@pytest.fixture(scope="session")
def coarse_mesh(tmp_path_factory):
    """mesh-from-image's coarse model of the sample labels: out/heart.h5."""
    d = tmp_path_factory.mktemp("mesh")
    run_tool("mesh-from-image", SAMPLE_LABELS, *COARSE_ARGS, "-q", "--out", d)
    return d / "heart.h5"


@pytest.fixture(scope="session")
def eikonal_run(tmp_path_factory, coarse_mesh):
    """simulate-heart's eikonal run on the coarse model: (scene dict, output folder)."""
    d = tmp_path_factory.mktemp("eik")
    scene = {"ep_model": "eikonal"}
    (d / "scene.json").write_text(json.dumps(scene))
    run_tool("simulate-heart", coarse_mesh, "--scene", d / "scene.json", "--out", d / "out", "-q")
    return scene, d / "out"
