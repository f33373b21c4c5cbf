"""proheart.segment_sequence against the segment-sequence tool on the same inputs (a coarse model
of the sample heart in a small phantom cine made by make-phantom): the same displacements and
volumes (the same code, deterministic), read back from the tool's series by h5py; then
analyse_motion on them against the phantom's truth."""

import csv
import json

import h5py
import numpy as np
import pytest

import proheart
from conftest import run_tool


@pytest.fixture(scope="module")
def cine(tmp_path_factory):
    d = tmp_path_factory.mktemp("cine")
    run_tool("make-phantom", "-o", d, "--modality", "mri", "--spacing", "3", "3", "6", "--frames", "4",
             "--snr", "30", "--seed", "2", "--no-surfaces", "-q")
    return d


def test_segment_sequence_equals_the_tool(cine, coarse_mesh, tmp_path):
    params = {"regions": {"rv_endo": {"enabled": False}}}
    (tmp_path / "params.json").write_text(json.dumps(params))
    run_tool("segment-sequence", coarse_mesh, cine / "image.nii.gz", "-o", tmp_path / "seg", "--model", "passive",
             "--params", tmp_path / "params.json", "--no-surfaces", "-q")
    r = proheart.segment_sequence(coarse_mesh, cine / "image.nii.gz", model_kind="passive", params=params)

    with h5py.File(tmp_path / "seg" / "series.h5") as f:
        keys = sorted(f["steps"].keys())
        times = f["times_ms"][...]
        disp = np.stack([f["steps"][k]["displacement"][...] for k in keys])
    rows = list(csv.DictReader(open(tmp_path / "seg" / "volumes.csv")))
    lv_tool = np.array([float(row["lv_volume_mL"]) for row in rows])

    assert r["displacement"].shape == disp.shape == (4, len(proheart.read_heart_model(coarse_mesh)["points"]), 3)
    np.testing.assert_array_equal(r["times_ms"], times)
    np.testing.assert_array_equal(r["displacement"], disp)
    np.testing.assert_allclose(r["lv_volume_ml"], lv_tool, rtol=1e-9)  # the CSV keeps 10 digits
    assert r["summary"]["model"] == "passive"

    # The segmented motion analysed in Python: the LV empties toward end-systole, as the
    # phantom's does (its truth in truth.json).
    truth = json.load(open(cine / "truth.json"))
    lv_truth = [fr["lv_volume_ml"] for fr in truth["frames"]]
    assert np.argmin(r["lv_volume_ml"]) == int(np.argmin(lv_truth))
    a = proheart.analyse_motion(coarse_mesh, r["times_ms"], r["displacement"], strain=False, thickness=False)
    np.testing.assert_allclose(a["lv_volume_ml"], r["lv_volume_ml"], rtol=1e-6)  # one cavity-volume code
    assert a["lv_ef_percent"] > 5


def test_segment_sequence_bad_input_names_the_field(cine, coarse_mesh):
    with pytest.raises(proheart.InputError) as e:
        proheart.segment_sequence(coarse_mesh, cine / "image.nii.gz", model_kind="elastic")
    assert e.value.field == "model"
    with pytest.raises(proheart.InputError) as e:
        proheart.segment_sequence(coarse_mesh, cine / "image.nii.gz", ed_frame=9)
    assert e.value.field == "ed_frame"
