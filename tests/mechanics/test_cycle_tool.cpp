// A whole heartbeat on the sample heart (sample_data's label image through mesh-from-image, as
// scripts/run_sample.sh makes it: ~35k tets) with simulate-heart's mechanics defaults, read
// back by an independent reader (h5py) and by heart-report: the four phases in order for each
// ventricle, the volume held within 0.5% through each isovolumetric phase, an ejection fraction
// (see below), base and apex turning in opposite senses, heart-report's volumes
// agreeing with the simulation's own; a calibrated sigma0 hitting a target EF; and the clear
// errors of a scene with mechanics but a model without fibres.

#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <string>
#include <vector>
#include <sstream>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

/// The sample heart (35k tets, the atlas's zones), meshed once per build tree and shared by the
/// test processes (test::shared_case).
const fs::path& sample_heart() {
  static const fs::path model = test::shared_case("cycle-sample-heart", {"mesh-from-image"}, [](const fs::path& d) {
    const auto r = test::run_tool("mesh-from-image", "'" + std::string(PROHEART_SOURCE_DIR) +
                                                         "/sample_data/static/labels.nii.gz' --labels 1 --atlas '" +
                                                         std::string(PROHEART_SOURCE_DIR) +
                                                         "/sample_data/atlas/atlas_zones.nii.gz' -q -o '" +
                                                         (d / "sample").string() + "'");
    ASSERT_EQ(r.status, 0) << r.output;
  }) / "sample" / "heart.h5";
  return model;
}

/// The sample heart meshed coarser (4 mm cells, 16k tets), for the calibration tests: searches
/// of several beats whose properties (the target EF reached; a beat that inverts a tet at the
/// default sigma0 searched below, as on the 35k-tet heart) hold at this resolution too.
const fs::path& coarse_sample_heart() {
  static const fs::path model = test::shared_case("cycle-heart-4mm", {"mesh-from-image"}, [](const fs::path& d) {
    const auto r = test::run_tool("mesh-from-image", "'" + std::string(PROHEART_SOURCE_DIR) +
                                                         "/sample_data/static/labels.nii.gz' --labels 1 --cell-size 4 "
                                                         "--facet-size 4 --decimate-faces 6000 -q -o '" +
                                                         (d / "coarse").string() + "'");
    ASSERT_EQ(r.status, 0) << r.output;
  }) / "coarse" / "heart.h5";
  return model;
}

using test::read_json;

TEST(CycleTool, WholeBeatOnTheSampleHeart) {
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  std::ofstream(d / "beat.json") << R"({"ep_model": "eikonal", "mechanics": "active"})";
  auto r = test::run_tool("simulate-heart", "'" + sample_heart().string() + "' --scene " + q + "/beat.json --out " + q + "/run");
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  const nlohmann::json s = read_json(d / "run" / "summary.json");
  const auto& m = s["mechanics"];
  const double ef = m["lv"]["ef_percent"].get<double>();
  // An independent reader: the per-step record (cycle.csv) and the series (h5py).
  const auto py = test::run_python("import csv, h5py, numpy as np\n"
                                   "rows = list(csv.DictReader(open('" + (d / "run" / "cycle.csv").string() + "')))\n"
                                   "f = h5py.File('" + (d / "run" / "beat.h5").string() + "')\n" + R"(
out = []
for side in ['lv', 'rv']:
    ph = np.array([int(float(r[side + '_phase'])) for r in rows])
    V = np.array([float(r[side + '_volume_mL']) for r in rows])
    # the sequence of phases, runs collapsed
    seq = [int(ph[0])] + [int(p) for a, p in zip(ph[:-1], ph[1:]) if p != a]
    # largest relative volume change within one isovolumetric run
    drift = 0.0
    k = 0
    while k < len(ph):
        j = k
        while j + 1 < len(ph) and ph[j + 1] == ph[k]:
            j += 1
        if ph[k] in (1, 3):
            drift = max(drift, float(np.abs(V[k:j + 1] / V[k] - 1).max()))
        k = j + 1
    out.append(''.join(map(str, seq)))
    out.append('%.6f' % drift)
    out.append('%.4f' % (100 * (V.max() - V.min()) / V.max()))
steps = sorted(f['steps'].keys())
d = f['steps'][steps[len(steps) // 3]]['displacement'][...]
sig = f['steps'][steps[len(steps) // 3]]['cell/sigma_c_kPa'][...]
out += [str(len(steps)), '%.4f' % np.abs(d).max(), '%.4f' % sig.max(), str(int(np.isfinite(d).all()))]
# signed tet volumes of the deformed mesh in every frame: the most inverted at once, and in the last
X, T = f['mesh/points'][...], f['mesh/tets'][...]
def inverted(U):
    a, b, c, e = ((X + U)[T[:, i]] for i in range(4))
    return int((np.einsum('ij,ij->i', np.cross(b - a, c - a), e - a) <= 0).sum())
counts = [inverted(f['steps'][s]['displacement'][...]) for s in steps]
out += [str(max(counts)), str(counts[-1]), str(len(T))]
print(' '.join(out))
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream is(py.output);
  std::string lv_seq, rv_seq;
  double lv_drift = 0, rv_drift = 0, lv_ef_csv = 0, rv_ef_csv = 0, umax = 0, smax = 0;
  int frames = 0, finite = 0, most_inverted = 0, inverted_at_end = 0, tets = 0;
  is >> lv_seq >> lv_drift >> lv_ef_csv >> rv_seq >> rv_drift >> rv_ef_csv >> frames >> umax >> smax >> finite >>
      most_inverted >> inverted_at_end >> tets;
  std::printf("LV phases %s (iso drift %.4f %%), RV phases %s (%.4f %%), EF %.2f / %.2f %%, %d frames\n", lv_seq.c_str(),
              100 * lv_drift, rv_seq.c_str(), 100 * rv_drift, lv_ef_csv, rv_ef_csv, frames);
  // Filling -> isovolumetric contraction -> ejection -> isovolumetric relaxation -> filling.
  EXPECT_EQ(lv_seq, "01230");
  EXPECT_EQ(rv_seq, "01230");
  EXPECT_LT(lv_drift, 0.005);
  EXPECT_LT(rv_drift, 0.005);
  EXPECT_NEAR(lv_ef_csv, ef, 1e-3);
  // A normal heart: LV EF 50-65 % with the default sigma0 (the issue's bar).
  EXPECT_GE(ef, 50.0);
  EXPECT_LE(ef, 65.0);
  // Inversions are rare, transient and recovered: at most the tolerated 5e-4 of the tets at once
  // (read back from the series, not from the summary) and none in the last frame.
  std::printf("inverted tets: at most %d at once in a frame, %d in the last\n", most_inverted, inverted_at_end);
  EXPECT_LE(most_inverted, static_cast<int>(5e-4 * tets));
  EXPECT_EQ(inverted_at_end, 0);
  EXPECT_EQ(finite, 1);
  EXPECT_GT(umax, 1.0);   // it moves (mm)
  EXPECT_GT(smax, 10.0);  // and contracts (kPa)
  EXPECT_EQ(frames, 161);  // 0..800 ms every 5 ms

  // heart-report on the series: the same volumes, base and apex turning in opposite senses.
  r = test::run_tool("heart-report", "'" + sample_heart().string() + "' " + q + "/run/beat.h5 --out " + q + "/report -q");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json rep = read_json(d / "report" / "report.json");
  std::printf("heart-report: LV EF %.2f %% (simulation %.2f %%)\n", rep["lv"]["ef_percent"].get<double>(), ef);
  EXPECT_NEAR(rep["lv"]["ef_percent"].get<double>(), ef, 1.0);  // frames every 5 ms against every step
  EXPECT_TRUE(fs::exists(d / "report" / "pv_loop.png"));
  const auto& epi = rep["motion"]["epi"]["levels"];
  const auto es = rep["es_frame"].get<std::size_t>();
  const double base = epi["base"]["rotation_deg"][es].get<double>();
  const double apex = epi["apex"]["rotation_deg"][es].get<double>();
  std::printf("rotation at ES: base %.2f deg, apex %.2f deg\n", base, apex);
  EXPECT_LT(base * apex, 0.0);
}

TEST(CycleTool, AlievPanfilovDrivesTheBeat) {
  // The seed's coupling: the contraction follows the monodomain's threshold crossings, and the
  // series carries u beside the motion.
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  std::ofstream(d / "ap.json") << R"({"mechanics": "active", "outputs": {"save_interval_ms": 20}})";
  auto r = test::run_tool("simulate-heart", "'" + sample_heart().string() + "' --scene " + q + "/ap.json --out " + q + "/run");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json s = read_json(d / "run" / "summary.json");
  EXPECT_NE(s["mechanics"]["activation"].get<std::string>().find("aliev-panfilov"), std::string::npos);
  const auto py = test::run_python("import csv, h5py, numpy as np\n"
                                   "rows = list(csv.DictReader(open('" + (d / "run" / "cycle.csv").string() + "')))\n"
                                   "f = h5py.File('" + (d / "run" / "beat.h5").string() + "')\n" + R"(
ph = [int(float(r['lv_phase'])) for r in rows]
seq = [ph[0]] + [p for a, p in zip(ph[:-1], ph[1:]) if p != a]
k = sorted(f['steps'].keys())
st = f['steps'][k[len(k) // 4]]
print(''.join(map(str, seq)), len(k), '%.4f' % st['u'][...].max(), '%.4f' % np.abs(st['displacement'][...]).max())
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream is(py.output);
  std::string seq;
  int frames = 0;
  double umax = 0, dmax = 0;
  is >> seq >> frames >> umax >> dmax;
  std::printf("Aliev-Panfilov beat: LV EF %.2f %%, LV phases %s, %d frames, u max %.3f, |d| max %.2f mm\n",
              s["mechanics"]["lv"]["ef_percent"].get<double>(), seq.c_str(), frames, umax, dmax);
  EXPECT_EQ(seq, "01230");
  EXPECT_EQ(frames, 41);  // 0..800 ms every 20 ms
  EXPECT_GT(umax, 0.8);   // depolarised tissue at 200 ms
  EXPECT_GT(dmax, 1.0);
  EXPECT_GT(s["mechanics"]["lv"]["ef_percent"].get<double>(), 30.0);
}

TEST(CycleTool, APassiveHeartStaysFilledAtTheAtrialPressures) {
  // No contraction: the cavity pressures never reach the arterial ones, so both ventricles stay
  // in filling at their atrial pressures (10 / 5 mmHg), at the equilibrium of the preload.
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  std::ofstream(d / "passive.json") << R"({"ep_model": "eikonal", "mechanics": "passive", "duration_ms": 300,
                                           "outputs": {"save_interval_ms": 50}})";
  auto r = test::run_tool("simulate-heart", "'" + sample_heart().string() + "' --scene " + q + "/passive.json --out " + q + "/run");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto py = test::run_python("import csv, numpy as np\n"
                                   "rows = list(csv.DictReader(open('" + (d / "run" / "cycle.csv").string() + "')))\n" + R"(
out = []
for side in ['lv', 'rv']:
    V = np.array([float(r[side + '_volume_mL']) for r in rows])
    p = np.array([float(r[side + '_pressure_mmHg']) for r in rows])
    ph = set(int(float(r[side + '_phase'])) for r in rows)
    out += ['%.6f' % ((V.max() - V.min()) / V.max()), '%.4f' % p.min(), '%.4f' % p.max(), str(len(ph)), str(min(ph))]
print(len(rows), ' '.join(out))
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream is(py.output);
  int n = 0;
  is >> n;
  ASSERT_GT(n, 100);
  for (const double atrial : {10.0, 5.0}) {
    double swing = 1, pmin = 0, pmax = 0;
    int phases = 0, phase = -1;
    is >> swing >> pmin >> pmax >> phases >> phase;
    std::printf("passive: volume swing %.4f %%, pressure %.2f..%.2f mmHg, phases %d (first %d)\n", 100 * swing, pmin,
                pmax, phases, phase);
    EXPECT_LT(swing, 0.005);  // at equilibrium: no ejection
    EXPECT_NEAR(pmin, atrial, 1e-6);
    EXPECT_NEAR(pmax, atrial, 1e-6);
    EXPECT_EQ(phases, 1);
    EXPECT_EQ(phase, 0);  // filling throughout
  }
  const nlohmann::json s = read_json(d / "run" / "summary.json");
  EXPECT_EQ(s["mechanics"]["model"].get<std::string>(), "passive");
}

TEST(CycleTool, CalibratedSigma0HitsTheTargetEjectionFraction) {
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  std::ofstream(d / "cal.json") << R"({"ep_model": "eikonal", "mechanics": {"target_ef_percent": 40},
                                       "outputs": {"save_interval_ms": 20}})";
  auto r = test::run_tool("simulate-heart", "'" + coarse_sample_heart().string() + "' --scene " + q + "/cal.json --out " + q + "/run");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json s = read_json(d / "run" / "summary.json");
  const double ef = s["mechanics"]["lv"]["ef_percent"].get<double>();
  std::printf("calibrated sigma0 %.2f kPa in %d runs: LV EF %.2f %%\n", s["mechanics"]["sigma0_kPa"].get<double>(),
              s["mechanics"]["calibration"]["runs"].get<int>(), ef);
  EXPECT_NEAR(ef, 40.0, 1.0);
}

TEST(CycleTool, ACalibrationThatFailsNumericallySearchesBelowTheFailure) {
  // With no inverted tet tolerated, the sample heart's beat fails at the default sigma0 (a tet
  // inverts at 142 ms on this 16k-tet mesh, as the RV cusps do on the 35k-tet one); a low EF
  // target is still reached below the failure, as a dilated, thin-walled patient heart needs (the
  // Sunnybrook LV fails at 61 kPa). (A low target: each trial is a beat; this one takes six.)
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  std::ofstream(d / "cal.json") << R"({"ep_model": "eikonal", "mechanics": {"target_ef_percent": 7.5, "max_inverted_fraction": 0}})";
  auto r = test::run_tool("simulate-heart", "'" + coarse_sample_heart().string() + "' --scene " + q + "/cal.json --out " + q + "/run -v");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("numerical failure, taken as too strong"), std::string::npos) << r.output;
  const nlohmann::json s = read_json(d / "run" / "summary.json");
  const double ef = s["mechanics"]["lv"]["ef_percent"].get<double>(), s0 = s["mechanics"]["sigma0_kPa"].get<double>();
  std::printf("calibrated sigma0 %.2f kPa in %d runs: LV EF %.2f %%\n", s0, s["mechanics"]["calibration"]["runs"].get<int>(), ef);
  EXPECT_NEAR(ef, 7.5, 0.5);  // the calibration's tolerance
  EXPECT_LT(s0, 50.0);
}

TEST(CycleTool, ScheduledPhasesAndARegionThatDoesNotContract) {
  // The seed's first mode: phases at given times; and a scar (AHA segments 7-12, factor 0) whose
  // tets carry no active stress. On the sample heart (a coarse phantom mesh at 3 mm made an
  // rv_endo with a non-manifold edge, which no cavity volume can close: see the README).
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  const std::string model = "'" + sample_heart().string() + "'";
  std::ofstream(d / "s.json") << R"({"ep_model": "eikonal", "duration_ms": 500,
      "mechanics": {"model": "active", "contractility": [{"aha": [7, 8, 9, 10, 11, 12], "factor": 0}]},
      "cycle": {"mode": "schedule", "schedule_ms": [20, 80, 300, 380]}, "outputs": {"save_interval_ms": 20}})";
  auto r = test::run_tool("simulate-heart", model + " --scene " + q + "/s.json --out " + q + "/run");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto py = test::run_python("import csv, h5py, numpy as np\n"
                                   "rows = list(csv.DictReader(open('" + (d / "run" / "cycle.csv").string() + "')))\n"
                                   "f = h5py.File('" + (d / "run" / "beat.h5").string() + "')\n"
                                   "m = h5py.File('" + sample_heart().string() + "')\n" + R"(
t = np.array([float(r['time_ms']) for r in rows])
ph = np.array([int(float(r['lv_phase'])) for r in rows])
V = np.array([float(r['lv_volume_mL']) for r in rows])
starts = [float(t[k]) for k in range(1, len(t)) if ph[k] != ph[k - 1]]
iso = (ph == 1) | (ph == 3)
drift = max(float(np.abs(V[(ph == p) & (t > 0)] / V[(ph == p) & (t > 0)][0] - 1).max()) for p in (1, 3))
aha = m['cells/aha'][...]
scar = np.isin(aha, [7, 8, 9, 10, 11, 12])
steps = sorted(f['steps'].keys())
sig = f['steps'][steps[len(steps) // 2]]['cell/sigma_c_kPa'][...]
print(' '.join('%g' % x for x in starts), '|', '%.6f' % drift, int(scar.sum()), '%.6g' % sig[scar].max(), '%.4g' % sig[~scar].max())
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::printf("%s", py.output.c_str());
  const auto bar = py.output.find('|');
  ASSERT_NE(bar, std::string::npos);
  std::istringstream starts(py.output.substr(0, bar)), rest(py.output.substr(bar + 1));
  std::vector<double> t;
  for (double x; starts >> x;) t.push_back(x);
  // Each phase starts at the first step at or after its scheduled time (dt 2 ms).
  ASSERT_EQ(t.size(), 4u);
  const double sched[4] = {20, 80, 300, 380};
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(t[static_cast<std::size_t>(k)], sched[k], 2.0 + 1e-9);
  double drift = 0, scar_max = 0, other_max = 0;
  int scar_tets = 0;
  rest >> drift >> scar_tets >> scar_max >> other_max;
  EXPECT_LT(drift, 0.005);
  EXPECT_GT(scar_tets, 100);
  EXPECT_EQ(scar_max, 0.0);    // the scar does not contract
  EXPECT_GT(other_max, 10.0);  // the rest does (kPa)
}

TEST(CycleTool, MechanicsWithoutFibresOrWithBadKeysIsAClearError) {
  const fs::path d = test::temp_dir();
  const std::string q = "'" + d.string() + "'";
  auto r = test::mesh_phantom_ed(d, "3 3 3", "--no-fibres --cell-size 7 --facet-size 6 --facet-distance 1.5 --decimate-faces 1500", "m");
  ASSERT_EQ(r.status, 0) << r.output;
  std::ofstream(d / "a.json") << R"({"ep_model": "eikonal", "mechanics": "active"})";
  std::ofstream(d / "b.json") << R"({"ep_model": "eikonal", "mechanics": {"model": "active", "E_along_kPa": "stiff"}})";
  std::ofstream(d / "c.json") << R"({"ep_model": "none", "cycle": true})";
  std::ofstream(d / "e.json") << R"({"ep_model": "none", "mechanics": "active"})";
  std::ofstream(d / "f.json") << R"({"mechanics": {"model": "active", "nu_across": 0.5}})";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"a", "fibres"}, {"b", "mechanics.E_along_kPa"}, {"c", "cycle"}, {"e", "mechanics"}, {"f", "mechanics.nu_across"}};
  for (const auto& [name, field] : cases) {
    r = test::run_tool("simulate-heart", q + "/m/heart.h5 --scene " + q + "/" + name + ".json --out " + q + "/" + name);
    EXPECT_EQ(r.status, 2) << name << ": " << r.output;
    EXPECT_NE(r.output.find(field), std::string::npos) << name << ": " << r.output;
    EXPECT_FALSE(fs::exists(d / name / "beat.h5")) << name;
  }
}

}  // namespace
}  // namespace proheart
