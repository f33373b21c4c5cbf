"""proheart.simulate and proheart.analyse_motion against simulate-heart's and heart-report's
outputs on the same coarse sample heart and the same scenes, read back by h5py."""

import json

import h5py
import numpy as np
import pytest

import proheart
from conftest import run_tool

# One heartbeat with eikonal activation, saved every 20 ms (the mechanics at its default dt 2 ms).
BEAT = {"ep_model": "eikonal", "mechanics": "active", "outputs": {"save_interval_ms": 20}}


def test_eikonal_activation_equals_simulate_heart(eikonal_run, coarse_mesh):
    scene, out = eikonal_run
    r = proheart.simulate(coarse_mesh, scene)
    with h5py.File(out / "ep.h5") as f:
        ref = f["static/activation_time_ms"][...]
        rep = f["static/repolarisation_time_ms"][...]
    assert r["activation_time_ms"].shape == ref.shape and (ref >= 0).all()
    np.testing.assert_allclose(r["activation_time_ms"], ref, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(r["repolarisation_time_ms"], rep)  # -1: not computed by the eikonal
    summary = json.loads((out / "summary.json").read_text())
    assert r["summary"]["total_activation_time_ms"] == pytest.approx(summary["total_activation_time_ms"], abs=1e-9)
    assert r["summary"]["activated_nodes"] == summary["activated_nodes"] == len(ref)
    assert r["summary"]["built"] == summary["built"]
    assert r["ep_model"] == "eikonal" and r["mechanics"] == "none"


def test_simulate_takes_a_model_dict(eikonal_run, coarse_mesh):
    scene, out = eikonal_run
    model = proheart.read_heart_model(coarse_mesh)
    r = proheart.simulate(model, scene)
    with h5py.File(out / "ep.h5") as f:
        np.testing.assert_allclose(r["activation_time_ms"], f["static/activation_time_ms"][...], rtol=0, atol=1e-9)
    # An LBBB delays the LV: the total activation time grows (the library's pathology, same model).
    lbbb = proheart.simulate(model, {"ep_model": "eikonal", "pathologies": [{"type": "lbbb"}]})
    assert lbbb["summary"]["total_activation_time_ms"] > r["summary"]["total_activation_time_ms"] + 10


def test_aliev_panfilov_equals_simulate_heart(coarse_mesh, tmp_path):
    # The first 80 ms of the default beat (Strang, calibrated conductivity), u saved every 20 ms.
    scene = {"duration_ms": 80, "outputs": {"save_interval_ms": 20}}
    (tmp_path / "s.json").write_text(json.dumps(scene))
    run_tool("simulate-heart", coarse_mesh, "--scene", tmp_path / "s.json", "--out", tmp_path / "o", "-q")
    r = proheart.simulate(coarse_mesh, scene)
    with h5py.File(tmp_path / "o" / "ep.h5") as f:
        act = f["static/activation_time_ms"][...]
        times = f["times_ms"][...]
        u = np.stack([f["steps"][k]["u"][...] for k in sorted(f["steps"])])
    assert 0 < (act >= 0).sum() < len(act)  # the front is under way at 80 ms
    np.testing.assert_allclose(r["activation_time_ms"], act, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r["u_times_ms"], times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["u"].astype(np.float64), u, rtol=0, atol=1e-7)
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert r["summary"]["d0_mm2_per_unit"] == pytest.approx(summary["d0_mm2_per_unit"], abs=1e-12)
    assert r["summary"]["scheme"] == summary["scheme"] == "strang"
    # A step above the explicit bound is refused naming dt_ms, as the tool does.
    with pytest.raises(proheart.InputError) as e:
        proheart.simulate(coarse_mesh, {"scheme": "forward_euler", "dt_ms": 5, "duration_ms": 10, "calibrate": False,
                                        "d0": 50}, scene_source="fe")
    assert e.value.field == "dt_ms"


@pytest.mark.parametrize(
    "scene, field",
    [
        ({"ep_model": "eikonal", "stimuli": [{"center": [0, 0, 0], "onset_ms": -1}]}, "stimuli[0].onset_ms"),
        ({"ep_model": "eikonal", "dt_ms": "fast"}, "dt_ms"),
        ({"ep_modle": "eikonal"}, "ep_modle"),
        ({"ep_model": "eikonal", "mechanics": {"model": "active", "sigma0_kPa": -5}}, "mechanics.sigma0_kPa"),
    ],
)
def test_bad_scene_names_the_key_as_the_tool_does(coarse_mesh, tmp_path, scene, field):
    with pytest.raises(proheart.InputError) as e:
        proheart.simulate(coarse_mesh, scene, scene_source="my-scene")
    assert isinstance(e.value, ValueError)
    assert e.value.field == field and e.value.file == "my-scene"
    assert field in str(e.value)
    # simulate-heart on the same scene file: exit 2 naming the same key.
    (tmp_path / "s.json").write_text(json.dumps(scene))
    r = run_tool("simulate-heart", coarse_mesh, "--scene", tmp_path / "s.json", "--out", tmp_path / "o", expect=2)
    assert field in r.stderr


def test_scene_path_and_model_errors(coarse_mesh, tmp_path):
    (tmp_path / "s.json").write_text('{"ep_model": "eikonal", "scheme": 3}')
    with pytest.raises(proheart.InputError) as e:
        proheart.simulate(coarse_mesh, tmp_path / "s.json")
    assert e.value.file == str(tmp_path / "s.json") and e.value.field == "scheme"
    model = proheart.read_heart_model(coarse_mesh)
    model["fibres"] = model["fibres"][:10]
    with pytest.raises(proheart.InputError) as e:
        proheart.simulate(model, {"ep_model": "eikonal"})
    assert e.value.field == "fibres" and e.value.file == "model"


def test_numerical_failure_is_a_numerical_error(coarse_mesh, tmp_path):
    # A contractility far beyond the heart's (1e5 kPa) inverts tets at the first steps of the
    # contraction: the mechanics stops with a NumericalError (simulate-heart: exit 3).
    scene = {"ep_model": "eikonal", "mechanics": {"model": "active", "sigma0_kPa": 1e5}, "cycle": False,
             "duration_ms": 200, "outputs": {"save_interval_ms": 0}}
    with pytest.raises(proheart.NumericalError) as e:
        proheart.simulate(coarse_mesh, scene)
    assert isinstance(e.value, RuntimeError) and "mechanics step" in str(e.value)
    (tmp_path / "s.json").write_text(json.dumps(scene))
    run_tool("simulate-heart", coarse_mesh, "--scene", tmp_path / "s.json", "--out", tmp_path / "o", expect=3)


@pytest.fixture(scope="module")
def beat(tmp_path_factory, coarse_mesh):
    d = tmp_path_factory.mktemp("beat")
    (d / "beat.json").write_text(json.dumps(BEAT))
    run_tool("simulate-heart", coarse_mesh, "--scene", d / "beat.json", "--out", d / "out", "-q")
    return proheart.simulate(coarse_mesh, BEAT), d / "out"


def test_beat_equals_simulate_heart(beat):
    r, out = beat
    with h5py.File(out / "beat.h5") as f:
        meta = json.loads(f.attrs["metadata"])
        times = f["times_ms"][...]
        steps = sorted(f["steps"])
        disp = np.stack([f["steps"][k]["displacement"][...] for k in steps])
        act = f["static/activation_time_ms"][...]
    np.testing.assert_allclose(r["activation_time_ms"], act, rtol=0, atol=1e-9)
    cycle = meta["cycle"]
    for k in ("times_ms", "lv_volume_mL", "lv_pressure_mmHg", "rv_volume_mL", "rv_pressure_mmHg"):
        np.testing.assert_allclose(r["beat"][k], cycle[k], rtol=1e-12, atol=1e-12, err_msg=k)
    assert list(r["beat"]["lv_phase"]) == cycle["lv_phase"]
    np.testing.assert_allclose(r["times_ms"], times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["displacement"], disp, rtol=0, atol=1e-9)
    summary = json.loads((out / "summary.json").read_text())
    assert r["beat"]["lv_ef_percent"] == pytest.approx(summary["mechanics"]["lv"]["ef_percent"], abs=1e-9)
    assert r["summary"]["mechanics"]["lv"] == pytest.approx(summary["mechanics"]["lv"])
    # A beat that ejects: volumes fall from end-diastole, the LV pressure rises above the atrial.
    v = r["beat"]["lv_volume_mL"]
    assert 20 < r["beat"]["lv_ef_percent"] < 90 and v.min() < 0.9 * v.max()
    assert r["beat"]["lv_pressure_mmHg"].max() > 60


def test_analyse_motion_equals_heart_report(beat, coarse_mesh, tmp_path):
    r, out = beat
    run_tool("heart-report", coarse_mesh, out / "beat.h5", "--out", tmp_path / "report", "-q")
    rep = json.loads((tmp_path / "report" / "report.json").read_text())
    with h5py.File(out / "beat.h5") as f:  # the series as h5py reads it
        times = f["times_ms"][...]
        disp = np.stack([f["steps"][k]["displacement"][...] for k in sorted(f["steps"])])
    a = proheart.analyse_motion(coarse_mesh, times, disp)
    s = rep["summary"]
    assert a["lv_ef_percent"] == pytest.approx(s["lv_ef_percent"], abs=1e-9)
    assert a["lv_edv_ml"] == pytest.approx(s["lv_edv_ml"], abs=1e-9)
    assert a["lv_esv_ml"] == pytest.approx(s["lv_esv_ml"], abs=1e-9)
    assert a["rv_ef_percent"] == pytest.approx(s["rv_ef_percent"], abs=1e-9)
    assert a["peak_twist_deg"] == pytest.approx(s["peak_twist_deg"], abs=1e-9)
    assert a["summary"] == pytest.approx(s)
    assert a["ed_frame"] == rep["ed_frame"] and a["es_frame"] == rep["es_frame"]
    # The EF of the frames agrees with the beat's own record (sampled every 20 ms, not every step).
    assert a["lv_ef_percent"] == pytest.approx(r["beat"]["lv_ef_percent"], abs=3)
    # The same from the Python beat's own frames.
    b = proheart.analyse_motion(proheart.read_heart_model(coarse_mesh), r["times_ms"], r["displacement"])
    assert b["lv_ef_percent"] == pytest.approx(s["lv_ef_percent"], abs=1e-9)


def test_analyse_motion_refuses_mismatched_frames(coarse_mesh):
    n = len(proheart.read_heart_model(coarse_mesh)["points"])
    with pytest.raises(proheart.InputError) as e:
        proheart.analyse_motion(coarse_mesh, [0.0, 10.0], np.zeros((3, n, 3)))
    assert e.value.field == "displacements"
    with pytest.raises(proheart.InputError):
        proheart.analyse_motion(coarse_mesh, [0.0, 10.0], np.zeros((2, n + 1, 3)))
