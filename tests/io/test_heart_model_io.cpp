// Heart-model file: round trip, h5py reads the documented layout, meshio reads the XDMF+HDF5
// with the same points, cells and cell data, and damaged or inconsistent files are InputErrors
// naming the file and the dataset (and no output is left when writing fails).

#include "io/heart_model_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "core/error.h"
#include "core/hdf5.h"
#include "core/log.h"
#include "io/xdmf.h"
#include "mesh_fixtures.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

// An n×n×n grid of cubes (edge h mm) split into 6 positive tets each, with labels, AHA,
// unit fibres (zero on one tet), sheets and two surfaces.
using test::expect_input_error;
using test::write_txt;

HeartModel sample_model(int n = 3, double h = 4.0) {
  HeartModel hm;
  hm.mesh = test::kuhn_grid(Vec3i::Constant(n), [h](int i, int j, int k) {
    return Vec3(i * h - 7.5, j * h + 0.2 * k, k * h * 1.1);
  });
  const TetMesh& m = hm.mesh;
  const Eigen::Index M = m.tets.rows();
  hm.labels.resize(M);
  hm.aha.resize(M);
  hm.fibres.resize(M, 3);
  hm.sheets.resize(M, 3);
  for (Eigen::Index e = 0; e < M; ++e) {
    hm.labels[e] = static_cast<int>(e % 5);
    hm.aha[e] = static_cast<int>(e % 18);
    const double a = 0.1 * e;
    hm.fibres.row(e) << std::cos(a), std::sin(a), 0.0;
    hm.sheets.row(e) << 0.0, 0.0, 1.0;
  }
  hm.fibres.row(5).setZero();
  hm.surfaces["epi"] = Triangles(2, 3);
  hm.surfaces["epi"] << 0, 1, 2, 2, 1, 3;
  hm.surfaces["lv_endo"] = Triangles(1, 3);
  hm.surfaces["lv_endo"] << 4, 5, 6;
  hm.metadata = {{"source_image", "heart.nii.gz"}, {"parameters", {{"cell_size_mm", 4.0}}}};
  return hm;
}



TEST(HeartModelIo, RoundTrip) {
  const HeartModel hm = sample_model();
  const fs::path p = test::temp_dir() / "model.h5";
  for (int gz : {0, 5}) {
    write_heart_model(hm, p, {.gzip_level = gz});
    EXPECT_TRUE(fs::exists(xdmf_path_for(p)));
    for (const fs::path& in : {p, xdmf_path_for(p)}) {
      const HeartModel r = read_heart_model(in);
      EXPECT_EQ(r.mesh.points, hm.mesh.points);
      EXPECT_EQ(r.mesh.tets, hm.mesh.tets);
      EXPECT_EQ(r.labels, hm.labels);
      EXPECT_EQ(r.aha, hm.aha);
      EXPECT_EQ(r.fibres, hm.fibres);
      EXPECT_EQ(r.sheets, hm.sheets);
      ASSERT_EQ(r.surfaces.size(), 2u);
      EXPECT_EQ(r.surfaces.at("epi"), hm.surfaces.at("epi"));
      EXPECT_EQ(r.surfaces.at("lv_endo"), hm.surfaces.at("lv_endo"));
      EXPECT_EQ(r.metadata.at("source_image"), "heart.nii.gz");
      EXPECT_EQ(r.metadata.at("parameters").at("cell_size_mm"), 4.0);
      EXPECT_EQ(r.metadata.at("proheart_version"), version());
      EXPECT_EQ(r.metadata.at("units").at("length"), "mm");
    }
  }
  // Only the mesh: optional parts stay empty.
  HeartModel bare;
  bare.mesh = hm.mesh;
  write_heart_model(bare, p);
  const HeartModel r = read_heart_model(p);
  EXPECT_TRUE(r.labels.empty() && r.aha.empty() && r.fibres.rows() == 0 && r.surfaces.empty());
  // No temporary files left beside the outputs.
  int files = 0;
  for (const auto& e : fs::directory_iterator(p.parent_path())) {
    ++files;
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
  EXPECT_EQ(files, 2);
}

TEST(HeartModelIo, H5pyAndMeshioReadTheFiles) {
  const HeartModel hm = sample_model();
  const fs::path d = test::temp_dir();
  const fs::path p = d / "model.h5";
  write_heart_model(hm, p);
  write_txt(d / "points.txt", hm.mesh.points);
  write_txt(d / "tets.txt", hm.mesh.tets);
  write_txt(d / "fibres.txt", hm.fibres);
  Eigen::MatrixXi la(hm.labels.size(), 2);
  for (std::size_t i = 0; i < hm.labels.size(); ++i) la.row(i) << hm.labels[i], hm.aha[i];
  write_txt(d / "labels_aha.txt", la);
  const auto r = test::run_python(R"(
import h5py, json, meshio, numpy as np
d = ')" + d.string() + R"('
P = np.loadtxt(d + '/points.txt'); T = np.loadtxt(d + '/tets.txt').astype(int)
F = np.loadtxt(d + '/fibres.txt'); LA = np.loadtxt(d + '/labels_aha.txt').astype(int)
with h5py.File(d + '/model.h5', 'r') as f:
    assert f.attrs['format'] == 'proheart-heart-model' and f.attrs['format_version'] == 1
    meta = json.loads(f.attrs['metadata'])
    assert meta['source_image'] == 'heart.nii.gz' and meta['units']['length'] == 'mm' and 'proheart_version' in meta
    assert f['mesh/points'].dtype == np.float64 and f['mesh/points'].shape == P.shape
    assert f['mesh/tets'].dtype == np.int32 and f['mesh/tets'].shape == T.shape
    assert f['mesh/points'].attrs['units'] == 'mm'
    assert np.array_equal(f['mesh/points'][...], P) and np.array_equal(f['mesh/tets'][...], T)
    assert np.array_equal(f['cells/labels'][...], LA[:, 0]) and f['cells/labels'].dtype == np.int32
    assert np.array_equal(f['cells/aha'][...], LA[:, 1])
    assert np.array_equal(f['cells/fibres'][...], F)
    assert f['cells/sheets'].shape == F.shape
    assert sorted(f['surfaces'].keys()) == ['epi', 'lv_endo']
    assert np.array_equal(f['surfaces/epi'][...], [[0, 1, 2], [2, 1, 3]]) and f['surfaces/epi'].dtype == np.int32
m = meshio.read(d + '/model.xdmf')
assert np.array_equal(m.points, P)
assert np.array_equal(m.cells_dict['tetra'], T)
assert np.array_equal(m.cell_data['labels'][0], LA[:, 0])
assert np.array_equal(m.cell_data['aha'][0], LA[:, 1])
assert np.array_equal(m.cell_data['fibres'][0], F)
assert m.cell_data['sheets'][0].shape == F.shape
print('ok')
)");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ok"), std::string::npos) << r.output;
}

struct BadCase {
  std::string name, edit, needle;  // file stem, h5py code editing `f`, expected message part
};

TEST(HeartModelIo, BadFilesAreInputErrors) {
  const fs::path d = test::temp_dir();
  const std::vector<BadCase> cases = {
      {"notets", "del f['mesh/tets']", "/mesh/tets: missing dataset"},
      {"shape", "del f['mesh/points']\nf['mesh/points'] = np.zeros((27, 2))",
       "/mesh/points: expected a 2-D float64 dataset N×3, got 27×2"},
      {"range", "t = f['mesh/tets'][...]\nt[3, 1] = 27\nf['mesh/tets'][...] = t", "/mesh/tets: tet 3 refers to point 27"},
      {"inverted", "t = f['mesh/tets'][...]\nt[4, [0, 1]] = t[4, [1, 0]]\nf['mesh/tets'][...] = t",
       "/mesh/tets: tet 4 is inverted"},
      {"fibre", "a = f['cells/fibres'][...]\na[7] = [0.5, 0, 0]\nf['cells/fibres'][...] = a",
       "/cells/fibres: tet 7: expected a unit vector or zero, got length 0.5"},
      {"labels", "del f['cells/labels']\nf['cells/labels'] = np.zeros(5, dtype='i4')", "/cells/labels: expected 48 values, got 5"},
      {"floatlabels", "del f['cells/labels']\nf['cells/labels'] = np.zeros(48)", "/cells/labels: expected an integer dataset"},
      {"aha", "a = f['cells/aha'][...]\na[0] = 18\nf['cells/aha'][...] = a", "/cells/aha: tet 0: AHA segment 18"},
      {"surface", "f['surfaces/rv_endo'] = np.array([[0, 1, 99]], dtype='i4')", "/surfaces/rv_endo: triangle 0 refers to point 99"},
      {"nan", "a = f['mesh/points'][...]\na[2, 1] = np.nan\nf['mesh/points'][...] = a", "/mesh/points: point 2 is not finite"},
      {"format", "f.attrs['format'] = 'something-else'", "/@format: expected \"proheart-heart-model\""},
      {"noformat", "del f.attrs['format']", "/@format: missing"},
      {"meta", "f.attrs['metadata'] = '{not json'", "/@metadata: invalid JSON"},
  };
  // Write every file, edit them all in one Python run (h5py), then read each.
  std::string py = "import h5py, numpy as np\n";
  for (const auto& c : cases) {
    const fs::path p = d / (c.name + ".h5");
    write_heart_model(sample_model(2, 3.0), p);
    py += "f = h5py.File('" + p.string() + "', 'r+')\n" + c.edit + "\nf.close()\n";
  }
  const auto r = test::run_python(py);
  ASSERT_EQ(r.status, 0) << r.output;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path p = d / (c.name + ".h5");
    expect_input_error([&] { read_heart_model(p); }, p, c.needle);
  }
  // A file cut short, and a file that is not HDF5 at all.
  const fs::path cut = d / "cut.h5";
  write_heart_model(sample_model(2, 3.0), cut);
  fs::resize_file(cut, fs::file_size(cut) / 2);
  EXPECT_THROW(read_heart_model(cut), InputError);
  { std::ofstream(d / "text.h5") << "hello"; }
  expect_input_error([&] { read_heart_model(d / "text.h5"); }, d / "text.h5", "not an HDF5 file");
  expect_input_error([&] { read_heart_model(d / "absent.h5"); }, d / "absent.h5", "cannot open");
}

TEST(HeartModelIo, InvalidModelIsNotWritten) {
  const fs::path d = test::temp_dir();
  HeartModel hm = sample_model(2, 3.0);
  hm.fibres.row(3) << 2, 0, 0;
  expect_input_error([&] { write_heart_model(hm, d / "bad.h5"); }, d / "bad.h5", "/cells/fibres: tet 3");
  hm = sample_model(2, 3.0);
  hm.labels.pop_back();
  expect_input_error([&] { write_heart_model(hm, d / "bad.h5"); }, d / "bad.h5", "/cells/labels");
  EXPECT_TRUE(fs::is_empty(d));
}

}  // namespace
}  // namespace proheart
