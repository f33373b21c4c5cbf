"""proheart.mesh_from_image and the meshing pieces against mesh-from-image's model of the same
image with the same options (CGAL is seeded: equal inputs give equal meshes), read by h5py."""

import json

import h5py
import numpy as np
import pytest

import proheart
from conftest import COARSE, SAMPLE_LABELS


def test_mesh_from_image_equals_the_tool(coarse_mesh):
    m = proheart.mesh_from_image(SAMPLE_LABELS, labels=[1], **COARSE)
    with h5py.File(coarse_mesh) as f:
        np.testing.assert_allclose(m["points"], f["mesh/points"][...], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(m["tets"], f["mesh/tets"][...])
        np.testing.assert_array_equal(m["aha"], f["cells/aha"][...])
        np.testing.assert_allclose(m["fibres"], f["cells/fibres"][...], rtol=0, atol=1e-12)
        assert sorted(m["surfaces"]) == sorted(f["surfaces"])
        for k in f["surfaces"]:
            np.testing.assert_array_equal(m["surfaces"][k], f["surfaces"][k][...])
        meta = json.loads(f.attrs["metadata"])
    assert m["metadata"]["meshing"]["quality"] == pytest.approx(meta["meshing"]["quality"])
    assert m["metadata"]["anatomy"] == meta["anatomy"]
    q = m["metadata"]["meshing"]["quality"]
    assert q["inverted"] == 0 and q["tets"] == len(m["tets"]) > 3000


def test_meshing_pieces():
    # image -> mask -> marching cubes -> decimation -> tetrahedra, through the pieces.
    labels, _, affine = proheart.read_image(SAMPLE_LABELS, dtype="int32")
    mask = labels == 1
    V, F = proheart.marching_cubes(mask, affine)
    # A closed surface: every edge shared by two faces; its volume is the mask's (voxels 1.5 mm).
    edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert (counts == 2).all()
    vol = np.einsum("ij,ij->i", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6
    assert vol == pytest.approx(mask.sum() * 1.5 ** 3, rel=0.02)
    V2, F2, hausdorff = proheart.decimate(V, F, 1500)
    assert len(F2) <= 1500 and 0 < hausdorff < 3
    # Coarse tets (quick): they fill the decimated surface's volume (the cavities are holes).
    P, T = proheart.tetrahedralize(V2, F2, facet_size_mm=8, facet_distance_mm=1, cell_size_mm=8)
    q = proheart.tet_quality(P, T)
    assert q["inverted"] == 0 and q["tets"] == len(T) > 500
    vol2 = np.einsum("ij,ij->i", V2[F2[:, 0]], np.cross(V2[F2[:, 1]], V2[F2[:, 2]])).sum() / 6
    assert q["volume_mm3"] == pytest.approx(vol2, rel=0.03)


def test_mesh_from_image_errors(tmp_path):
    with pytest.raises(proheart.InputError) as e:
        proheart.mesh_from_image(SAMPLE_LABELS)
    assert e.value.field == "labels/threshold"
    with pytest.raises(proheart.InputError) as e:
        proheart.mesh_from_image(SAMPLE_LABELS, labels=[42])
    assert e.value.field == "labels" and e.value.file == str(SAMPLE_LABELS)
    with pytest.raises(proheart.InputError) as e:
        proheart.mesh_from_image(SAMPLE_LABELS, labels=[1], cell_size_mm=-1)
    assert e.value.field == "cell_size_mm"


def test_build_anatomy_equals_the_tools_anatomy(coarse_mesh):
    # The anatomy stage alone on the tool's tets: the same tags, AHA segments and LDRB fibres.
    with h5py.File(coarse_mesh) as f:
        mesh = {"points": f["mesh/points"][...], "tets": f["mesh/tets"][...]}
        ref = {k: f[k][...] for k in ("cells/aha", "cells/fibres", "cells/sheets")}
        surfaces = {k: f["surfaces"][k][...] for k in f["surfaces"]}
        meta = json.loads(f.attrs["metadata"])
    a = proheart.build_anatomy(mesh, labels_image=SAMPLE_LABELS)
    np.testing.assert_array_equal(a["aha"], ref["cells/aha"])
    np.testing.assert_allclose(a["fibres"], ref["cells/fibres"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a["sheets"], ref["cells/sheets"], rtol=0, atol=1e-12)
    assert sorted(a["surfaces"]) == sorted(surfaces)
    for k, tri in surfaces.items():
        np.testing.assert_array_equal(a["surfaces"][k], tri)
    assert a["metadata"]["anatomy"] == meta["anatomy"]
    # Without the label image the surfaces come from geometry: still the four of a heart.
    g = proheart.build_anatomy(mesh, fibres=False)
    assert {"lv_endo", "rv_endo", "epi"} <= set(g["surfaces"]) and len(g["fibres"]) == 0
    assert set(np.unique(g["aha"])) <= set(range(18)) and (g["aha"] > 0).mean() > 0.5
