"""Images, heart models and series through proheart, against nibabel's and h5py's reading of the
same files."""

import json

import h5py
import nibabel as nib
import numpy as np
import pytest

import proheart
from conftest import ROOT

SAMPLE = ROOT / "sample_data" / "static"


@pytest.mark.parametrize("name", ["labels.nii.gz", "image.nii.gz"])
def test_read_image_equals_nibabel(name):
    arr, spacing, affine = proheart.read_image(SAMPLE / name)
    ref = nib.load(str(SAMPLE / name))
    assert arr.dtype == np.float32
    assert arr.shape == ref.shape[:3]
    np.testing.assert_array_equal(arr, ref.get_fdata(dtype=np.float32))
    assert arr[3, 5, 7] == np.asarray(ref.dataobj)[3, 5, 7]  # [i, j, k] as nibabel indexes it
    np.testing.assert_allclose(affine, ref.affine, rtol=0, atol=1e-6)
    np.testing.assert_allclose(spacing, ref.header.get_zooms()[:3], rtol=1e-6)


def test_read_image_int32_labels():
    arr, _, _ = proheart.read_image(SAMPLE / "labels.nii.gz", dtype="int32")
    ref = np.asarray(nib.load(str(SAMPLE / "labels.nii.gz")).dataobj)
    assert arr.dtype == np.int32
    np.testing.assert_array_equal(arr, ref)


def oblique_affine():
    c, s = np.cos(0.3), np.sin(0.3)
    A = np.eye(4)
    A[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.diag([1.5, 0.8, 2.0])
    A[:3, 3] = [-10.5, 20.25, 3.0]
    return A


def test_write_image_read_by_nibabel_and_h5py(tmp_path):
    rng = np.random.default_rng(1)
    arr = rng.normal(size=(7, 5, 4)).astype(np.float32)
    A = oblique_affine()
    proheart.write_image(tmp_path / "a.nii.gz", arr, affine=A)
    ref = nib.load(str(tmp_path / "a.nii.gz"))
    assert ref.get_data_dtype() == np.float32
    np.testing.assert_array_equal(ref.get_fdata(dtype=np.float32), arr)
    np.testing.assert_allclose(ref.affine, A, atol=1e-5)  # NIfTI-1 stores the sform in float32

    labels = (arr > 0).astype(np.int16) * 3
    proheart.write_image(tmp_path / "l.h5", labels, affine=A)
    with h5py.File(tmp_path / "l.h5") as f:
        data = f["image/data"][...]  # (nz, ny, nx): data[k, j, i]
        np.testing.assert_array_equal(data.transpose(2, 1, 0), labels)
        np.testing.assert_allclose(np.asarray(f["image"].attrs["affine"]).reshape(4, 4), A, rtol=0, atol=0)
    back, spacing, affine = proheart.read_image(tmp_path / "l.h5", dtype="int16")
    np.testing.assert_array_equal(back, labels)
    np.testing.assert_array_equal(affine, A)


def test_write_image_refuses_an_unknown_dtype(tmp_path):
    with pytest.raises(proheart.InputError) as e:
        proheart.write_image(tmp_path / "c.nii", np.zeros((2, 2, 2), np.complex64))
    assert e.value.field == "dtype"
    assert not (tmp_path / "c.nii").exists()


def h5_model(path):
    with h5py.File(path) as f:
        d = {k: f[k][...] for k in ("mesh/points", "mesh/tets", "cells/aha", "cells/fibres")}
        d["surfaces"] = {k: f["surfaces"][k][...] for k in f["surfaces"]}
        d["labels"] = f["cells/labels"][...] if "cells/labels" in f else np.zeros(0)
        d["sheets"] = f["cells/sheets"][...] if "cells/sheets" in f else np.zeros((0, 3))
        d["metadata"] = json.loads(f.attrs["metadata"])
    return d


def test_read_heart_model_equals_h5py(coarse_mesh):
    m = proheart.read_heart_model(coarse_mesh)
    ref = h5_model(coarse_mesh)
    np.testing.assert_array_equal(m["points"], ref["mesh/points"])
    np.testing.assert_array_equal(m["tets"], ref["mesh/tets"])
    assert m["tets"].dtype == np.int32 and m["points"].shape[1] == 3 and m["tets"].shape[1] == 4
    np.testing.assert_array_equal(m["aha"], ref["cells/aha"])
    np.testing.assert_array_equal(m["fibres"], ref["cells/fibres"])
    np.testing.assert_array_equal(m["sheets"], ref["sheets"])
    np.testing.assert_array_equal(m["labels"], ref["labels"])
    assert sorted(m["surfaces"]) == sorted(ref["surfaces"]) and {"lv_endo", "rv_endo", "epi", "base"} <= set(m["surfaces"])
    for k, tri in ref["surfaces"].items():
        np.testing.assert_array_equal(m["surfaces"][k], tri)
    assert m["metadata"] == ref["metadata"]
    assert m["metadata"]["tool"] == "mesh-from-image"


def test_write_heart_model_read_back_by_h5py(coarse_mesh, tmp_path):
    m = proheart.read_heart_model(coarse_mesh)
    m["labels"] = (m["aha"] % 7).astype(np.int64)  # any integer dtype goes in
    m["metadata"]["note"] = {"by": "test_io", "values": [1, 2.5, "x"]}
    del m["surfaces"]["base"]
    proheart.write_heart_model(m, tmp_path / "w.h5")
    assert (tmp_path / "w.xdmf").exists()
    ref = h5_model(tmp_path / "w.h5")
    np.testing.assert_array_equal(ref["mesh/points"], m["points"])
    np.testing.assert_array_equal(ref["mesh/tets"], m["tets"])
    np.testing.assert_array_equal(ref["labels"], m["labels"])
    np.testing.assert_array_equal(ref["cells/fibres"], m["fibres"])
    assert sorted(ref["surfaces"]) == sorted(m["surfaces"])
    assert ref["metadata"]["note"] == {"by": "test_io", "values": [1, 2.5, "x"]}
    back = proheart.read_heart_model(tmp_path / "w.h5")
    np.testing.assert_array_equal(back["labels"], m["labels"])


def test_write_heart_model_names_the_bad_key(coarse_mesh, tmp_path):
    m = proheart.read_heart_model(coarse_mesh)
    m["tets"] = m["tets"][:, :3]
    with pytest.raises(proheart.InputError) as e:
        proheart.write_heart_model(m, tmp_path / "bad.h5")
    assert e.value.field == "tets" and isinstance(e.value, ValueError)
    m = proheart.read_heart_model(coarse_mesh)
    m["surfaces"]["epi"] = m["surfaces"]["epi"] + len(m["points"])
    with pytest.raises(proheart.InputError) as e:
        proheart.write_heart_model(m, tmp_path / "bad.h5")
    assert e.value.field == "surfaces.epi"
    assert not (tmp_path / "bad.h5").exists()


def test_missing_and_damaged_files_are_input_errors(tmp_path):
    with pytest.raises(proheart.InputError) as e:
        proheart.read_heart_model(tmp_path / "none.h5")
    assert e.value.file.endswith("none.h5")
    (tmp_path / "junk.nii").write_bytes(b"\0" * 100)
    with pytest.raises(proheart.InputError) as e:
        proheart.read_image(tmp_path / "junk.nii")
    assert "junk.nii" in e.value.file


def test_read_time_series_equals_h5py(eikonal_run):
    _, out = eikonal_run
    s = proheart.read_time_series(out / "ep.h5")
    with h5py.File(out / "ep.h5") as f:
        np.testing.assert_array_equal(s["times_ms"], f["times_ms"][...])
        np.testing.assert_array_equal(s["points"], f["mesh/points"][...])
        for k in f["static"]:
            np.testing.assert_array_equal(s["static"][k], f["static"][k][...])
        assert s["metadata"] == json.loads(f.attrs["metadata"])
