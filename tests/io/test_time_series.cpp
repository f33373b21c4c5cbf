// Time series: streaming writer, reader, whole-series round trip, meshio's TimeSeriesReader and
// h5py as independent readers, and the errors for inconsistent steps, NaN and damaged files.

#include "io/time_series.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "io/xdmf.h"
#include "mesh_fixtures.h"
#include "test_support.h"

namespace proheart {
namespace {

using test::expect_input_error;

namespace fs = std::filesystem;

// One cube split into 6 positive tets (8 points).
TetMesh cube(double h) {
  TetMesh m;
  m.points.resize(8, 3);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) m.points.row(i + 2 * j + 4 * k) << i * h, j * h, k * h;
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  m.tets.resize(6, 4);
  for (int t = 0; t < 6; ++t) {
    int c[3] = {0, 0, 0};
    int v[4] = {0, 0, 0, 0};
    for (int s = 0; s < 3; ++s) {
      ++c[perms[t][s]];
      v[s + 1] = c[0] + 2 * c[1] + 4 * c[2];
    }
    const Vec3 a = m.points.row(v[0]), b = m.points.row(v[1]), cc = m.points.row(v[2]), d = m.points.row(v[3]);
    if ((b - a).cross(cc - a).dot(d - a) < 0) std::swap(v[2], v[3]);
    m.tets.row(t) << v[0], v[1], v[2], v[3];
  }
  return m;
}

// Step k: displacement u_i = (0.1 k x_i, 0, -0.05 k), field u = sin(k + i), sigma_c per tet = k·t.
TimeStep make_step(const TetMesh& m, int k) {
  TimeStep s;
  s.time_ms = 2.5 * k;
  s.displacement.resize(m.points.rows(), 3);
  Eigen::VectorXd u(m.points.rows()), sc(m.tets.rows());
  for (Eigen::Index i = 0; i < m.points.rows(); ++i) {
    s.displacement.row(i) << 0.1 * k * m.points(i, 0), 0.0, -0.05 * k;
    u(i) = std::sin(k + static_cast<double>(i));
  }
  for (Eigen::Index t = 0; t < m.tets.rows(); ++t) sc(t) = static_cast<double>(k * t);
  s.point_fields["u"] = u;
  s.cell_fields["sigma_c"] = sc;
  return s;
}


TEST(TimeSeries, StreamingWriterAndReader) {
  const TetMesh m = cube(10.0);
  const fs::path p = test::temp_dir() / "series.h5";
  Eigen::VectorXd act(8);
  for (int i = 0; i < 8; ++i) act(i) = 3.0 * i;
  {
    TimeSeriesWriter w(p, m, {{"scene", "test"}});
    w.set_static_field("activation_time_ms", act);
    for (int k = 0; k < 5; ++k) w.append(make_step(m, k));
    EXPECT_EQ(w.step_count(), 5u);
    EXPECT_FALSE(fs::exists(p));  // only the temporary exists until close()
    w.close();
  }
  ASSERT_TRUE(fs::exists(p));
  ASSERT_TRUE(fs::exists(xdmf_path_for(p)));
  TimeSeriesReader r(xdmf_path_for(p));
  EXPECT_EQ(r.mesh().points, m.points);
  EXPECT_EQ(r.mesh().tets, m.tets);
  EXPECT_EQ(r.times_ms(), (std::vector<double>{0, 2.5, 5, 7.5, 10}));
  EXPECT_TRUE(r.has_displacement());
  EXPECT_EQ(r.point_field_names(), std::vector<std::string>{"u"});
  EXPECT_EQ(r.cell_field_names(), std::vector<std::string>{"sigma_c"});
  EXPECT_EQ(r.metadata().at("scene"), "test");
  EXPECT_EQ(r.metadata().at("units").at("time"), "ms");
  EXPECT_EQ(r.static_point_fields().at("activation_time_ms"), act);
  for (int k = 0; k < 5; ++k) {
    const TimeStep want = make_step(m, k), got = r.step(static_cast<std::size_t>(k));
    EXPECT_EQ(got.time_ms, want.time_ms);
    EXPECT_EQ(got.displacement, want.displacement);
    EXPECT_EQ(got.point_fields.at("u"), want.point_fields.at("u"));
    EXPECT_EQ(got.cell_fields.at("sigma_c"), want.cell_fields.at("sigma_c"));
  }
  expect_input_error([&] { r.step(5); }, p, "step 5 out of range");
}

TEST(TimeSeries, WholeSeriesRoundTripWithoutDisplacement) {
  TimeSeries ts;
  ts.mesh = cube(1.0);
  ts.times_ms = {1.0, 2.0, 4.0};
  for (int k = 0; k < 3; ++k) ts.point_fields["u"].push_back(Eigen::VectorXd::Constant(8, k * 0.25));
  ts.static_point_fields["activation_time_ms"] = Eigen::VectorXd::LinSpaced(8, 0, 7);
  const fs::path p = test::temp_dir() / "ep.h5";
  write_time_series(ts, p, {.gzip_level = 4});
  const TimeSeries r = read_time_series(p);
  EXPECT_EQ(r.times_ms, ts.times_ms);
  EXPECT_TRUE(r.displacement.empty());
  ASSERT_EQ(r.point_fields.at("u").size(), 3u);
  EXPECT_EQ(r.point_fields.at("u")[2], ts.point_fields.at("u")[2]);
  EXPECT_EQ(r.static_point_fields.at("activation_time_ms"), ts.static_point_fields.at("activation_time_ms"));
  EXPECT_TRUE(r.cell_fields.empty());
}

TEST(TimeSeries, MeshioTimeSeriesReaderAndH5pyAgree) {
  const TetMesh m = cube(10.0);
  const fs::path d = test::temp_dir();
  {
    TimeSeriesWriter w(d / "series.h5", m);
    w.set_static_field("activation_time_ms", Eigen::VectorXd::LinSpaced(8, 0, 70));
    for (int k = 0; k < 4; ++k) w.append(make_step(m, k));
    w.close();
  }
  // The Python side recomputes the truth from the formulas of make_step.
  const auto r = test::run_python(R"(
import meshio, h5py, numpy as np
d = ')" + d.string() + R"('
with meshio.xdmf.TimeSeriesReader(d + '/series.xdmf') as reader:
    points, cells = reader.read_points_cells()
    assert points.shape == (8, 3) and cells[0].type == 'tetra' and cells[0].data.shape == (6, 4)
    X = np.array([[i * 10.0, j * 10.0, k * 10.0] for k in range(2) for j in range(2) for i in range(2)])
    assert np.array_equal(points, X)
    vol = [np.linalg.det(np.array([points[c[1]] - points[c[0]], points[c[2]] - points[c[0]], points[c[3]] - points[c[0]]]))
           for c in cells[0].data]
    assert min(vol) > 0 and abs(sum(vol) / 6 - 1000) < 1e-9, vol
    assert reader.num_steps == 4
    for k in range(4):
        t, pd, cd = reader.read_data(k)
        assert t == 2.5 * k, t
        want = np.stack([0.1 * k * X[:, 0], np.zeros(8), np.full(8, -0.05 * k)], axis=1)
        assert np.allclose(pd['displacement'], want, rtol=0, atol=1e-15)
        assert np.allclose(pd['u'], np.sin(k + np.arange(8)), rtol=0, atol=1e-15)
        assert np.array_equal(cd['sigma_c'][0], k * np.arange(6.0))
        assert np.allclose(pd['activation_time_ms'], np.linspace(0, 70, 8))
with h5py.File(d + '/series.h5', 'r') as f:
    assert f.attrs['format'] == 'proheart-time-series'
    assert np.array_equal(f['times_ms'][...], [0, 2.5, 5, 7.5])
    assert f['steps/000003/displacement'].shape == (8, 3)
    assert f['steps/000002'].attrs['time_ms'] == 5.0
print('ok')
)");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ok"), std::string::npos) << r.output;
}

TEST(TimeSeries, BadStepsAndFiles) {
  const TetMesh m = cube(1.0);
  const fs::path d = test::temp_dir();
  const fs::path p = d / "s.h5";
  {
    TimeSeriesWriter w(p, m);
    w.append(make_step(m, 1));
    expect_input_error([&] { w.append(make_step(m, 1)); }, p, "times must increase");
    TimeStep s = make_step(m, 2);
    s.point_fields["extra"] = Eigen::VectorXd::Zero(8);
    expect_input_error([&] { w.append(s); }, p, "the fields differ");
    s = make_step(m, 2);
    s.displacement.resize(0, 3);
    expect_input_error([&] { w.append(s); }, p, "/steps/000001/displacement: missing");
    s = make_step(m, 2);
    s.point_fields["u"] = Eigen::VectorXd::Zero(7);
    expect_input_error([&] { w.append(s); }, p, "/steps/000001/u: expected 8 values");
    s = make_step(m, 2);
    s.cell_fields["sigma_c"](3) = std::nan("");
    try {
      w.append(s);
      ADD_FAILURE() << "NaN accepted";
    } catch (const NumericalError& e) {
      EXPECT_NE(std::string(e.what()).find("step 1 (t = 5 ms): sigma_c"), std::string::npos) << e.what();
    }
    expect_input_error([&] { w.set_static_field("act", Eigen::VectorXd::Zero(3)); }, p, "/static/act: expected 8");
    // Destroyed without close(): nothing is left.
  }
  EXPECT_TRUE(fs::is_empty(d));

  // Damaged files.
  {
    TimeSeriesWriter w(p, m);
    for (int k = 0; k < 3; ++k) w.append(make_step(m, k));
    w.close();
  }
  auto edit = [&](const std::string& code) {
    const auto r = test::run_python("import h5py, numpy as np\nf = h5py.File('" + p.string() + "', 'r+')\n" + code +
                                    "\nf.close()\n");
    EXPECT_EQ(r.status, 0) << r.output;
  };
  edit("del f['steps/000002/u']");
  {
    TimeSeriesReader r(p);
    expect_input_error([&] { r.step(2); }, p, "/steps/000002/u: missing dataset");
  }
  edit("del f['steps/000001/displacement']\nf['steps/000001/displacement'] = np.zeros((8, 2))");
  {
    TimeSeriesReader r(p);
    expect_input_error([&] { r.step(1); }, p, "/steps/000001/displacement: expected a 2-D float64 dataset 8×3");
  }
  edit("f['times_ms'][...] = [0, 5, 5]");
  expect_input_error([&] { TimeSeriesReader r(p); }, p, "/times_ms: times must be finite and increase (entry 2");
  edit("f.attrs['format'] = 'proheart-heart-model'");
  expect_input_error([&] { TimeSeriesReader r(p); }, p, "/@format: expected \"proheart-time-series\"");
  expect_input_error([&] { TimeSeriesReader r(d / "absent.h5"); }, d / "absent.h5", "cannot open");
}

}  // namespace
}  // namespace proheart
