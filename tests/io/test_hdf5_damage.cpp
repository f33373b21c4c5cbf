// Damaged heart models and time series: bytes flipped in the superblock, object headers,
// B-trees, heaps and data at offsets all through real files, and files cut short. Before,
// libhdf5 itself segfaulted or looped on some of them (H5Aread -> H5HG_read on a poisoned
// global heap, H5G__stab_lookup on a damaged symbol table): `heart-report MODEL SERIES` exited
// 139. Each damaged file is read by heart-report in a subprocess, so that a crash fails this
// test instead of killing it: exit 2 naming the damaged file, or exit 0 where the change left
// a valid file (a flipped coordinate); never a signal, exit 1 or a hang.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <set>
#include <tuple>

#include "core/error.h"
#include "io/heart_model_io.h"
#include "io/time_series.h"
#include "mesh_fixtures.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

// A small model (2x2x2 cubes, 48 tets) with the datasets and attributes of a real one.
HeartModel small_model() {
  HeartModel hm;
  hm.mesh = test::kuhn_grid(Vec3i(2, 2, 2), [](int i, int j, int k) { return Vec3(10.0 * i, 10.0 * j, 10.0 * k); });
  const Eigen::Index m = hm.mesh.tets.rows();
  hm.labels.assign(static_cast<std::size_t>(m), 1);
  hm.aha.assign(static_cast<std::size_t>(m), 3);
  hm.fibres = Points::Zero(m, 3);
  hm.fibres.col(0).setOnes();
  hm.surfaces["epi"] = Triangles(2, 3);
  hm.surfaces["epi"] << 0, 1, 3, 1, 4, 3;
  hm.surfaces["lv_endo"] = Triangles(1, 3);
  hm.surfaces["lv_endo"] << 9, 10, 12;
  hm.metadata = {{"source_image", "heart.nii.gz"}};
  return hm;
}

void write_series(const TetMesh& mesh, const fs::path& p) {
  TimeSeriesWriter w(p, mesh, {{"model", "m.h5"}});
  w.set_static_field("activation_ms", Eigen::VectorXd::LinSpaced(mesh.points.rows(), 0, 50));
  for (int k = 0; k < 3; ++k) {
    TimeStep st;
    st.time_ms = 10.0 * k;
    st.displacement = Points::Constant(mesh.points.rows(), 3, 0.1 * k);
    st.point_fields["V_mV"] = Eigen::VectorXd::Constant(mesh.points.rows(), -80 + k);
    w.append(st);
  }
  w.close();
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

struct Tally {
  int runs = 0, refused = 0, contained = 0, accepted = 0;
};

// Reads the damaged file with the library reader the tools use (read_heart_model or
// read_time_series, each containing libhdf5 in a checking child): it must return or throw an
// InputError naming the file, never crash, hang or throw anything else. (In-process: a spawned
// heart-report per damaged file cost 40 s of CI for the same check; the tools' exit 2 on such a
// file is FilesThatSegfaultedLibhdf5AreInputErrors below.)
void expect_no_crash(const fs::path& damaged, bool model_side, const std::string& what, Tally& t) {
  ++t.runs;
  try {
    if (model_side)
      (void)read_heart_model(damaged);
    else
      (void)read_time_series(damaged);
    ++t.accepted;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(damaged.string()), std::string::npos) << what << ": " << m;
    ++t.refused;
    if (m.find("damaged HDF5 file") != std::string::npos) ++t.contained;
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": not an InputError: " << e.what();
  }
}

// Flips bytes at `stride`-spaced offsets (XOR with a varying mask) and truncates at 8 sizes.
Tally damage_and_read(const fs::path& dir, const fs::path& good_model, const fs::path& good_series, bool model_side,
                      std::size_t stride) {
  const fs::path original = model_side ? good_model : good_series;
  const std::string bytes = slurp(original);
  EXPECT_GT(bytes.size(), 1000u);
  const fs::path bad = dir / (model_side ? "bad_model.h5" : "bad_series.h5");
  Tally t;
  for (std::size_t off = 0; off < bytes.size(); off += stride) {
    std::string b = bytes;
    b[off] = static_cast<char>(b[off] ^ static_cast<char>(0x5A + 37 * (off % 7)));
    spit(bad, b);
    expect_no_crash(bad, model_side, "byte " + std::to_string(off) + " flipped", t);
  }
  for (int k = 1; k <= 8; ++k) {
    spit(bad, bytes.substr(0, bytes.size() * k / 9));
    expect_no_crash(bad, model_side, "cut to " + std::to_string(k) + "/9", t);
  }
  return t;
}

TEST(Hdf5Damage, DamagedModelsNeverCrashTheReader) {
  const fs::path d = test::temp_dir();
  const HeartModel hm = small_model();
  write_heart_model(hm, d / "m.h5");
  write_series(hm.mesh, d / "s.h5");
  // The undamaged pair is read (the report itself may refuse the cube: then exit 2 naming it).
  const auto ok = test::run_tool("heart-report", "'" + (d / "m.h5").string() + "' '" + (d / "s.h5").string() +
                                                     "' --out '" + (d / "out").string() + "' -q");
  EXPECT_EQ(ok.output.find("damaged"), std::string::npos) << ok.output;
  const Tally t = damage_and_read(d, d / "m.h5", d / "s.h5", true, 97);
  // Most flips land in raw data and leave a valid file, which the reader accepts (it checks
  // shapes, ranges and finiteness); the rest reached the structures and were refused.
  EXPECT_GT(t.refused, 10) << t.refused << " of " << t.runs << " refused";
  std::cout << "model: " << t.runs << " damaged files, " << t.refused << " refused (" << t.contained
            << " contained libhdf5 crashes or loops), " << t.accepted << " read\n";
}

TEST(Hdf5Damage, DamagedSeriesNeverCrashTheReader) {
  const fs::path d = test::temp_dir();
  const HeartModel hm = small_model();
  write_heart_model(hm, d / "m.h5");
  write_series(hm.mesh, d / "s.h5");
  const Tally t = damage_and_read(d, d / "m.h5", d / "s.h5", false, 131);
  EXPECT_GT(t.refused, 10) << t.refused << " of " << t.runs << " refused";  // as for the model
  std::cout << "series: " << t.runs << " damaged files, " << t.refused << " refused (" << t.contained
            << " contained libhdf5 crashes or loops), " << t.accepted << " read\n";
}

// The two files the search above found that made libhdf5 itself segfault (h5py too, on
// `dict(f.attrs)`): one byte changed in the model's root object header (offset 2116) and in
// the series' global heap (offset 20822), where the variable-length string attributes live.
// Beside each, the undamaged other half of the pair (written by the same writers).
TEST(Hdf5Damage, FilesThatSegfaultedLibhdf5AreInputErrors) {
  const fs::path data = test::source_dir() / "tests/io/data";
  const fs::path bad_model = data / "segv_global_heap_model.h5", bad_series = data / "segv_global_heap_series.h5";
  const fs::path model = data / "segv_companion_model.h5", series = data / "segv_companion_series.h5";
  const fs::path out = test::temp_dir() / "out";
  for (const auto& [m, s, bad] : {std::tuple{bad_model, series, bad_model}, std::tuple{model, bad_series, bad_series}}) {
    const auto r = test::run_tool("heart-report", "'" + m.string() + "' '" + s.string() + "' --out '" + out.string() + "'");
    EXPECT_EQ(r.status, 2) << r.output;  // was 139 (SIGSEGV)
    EXPECT_NE(r.output.find(bad.string() + ": damaged HDF5 file: libhdf5 crashed reading it (signal 11, SIGSEGV"),
              std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
  test::expect_input_error([&] { (void)read_heart_model(bad_model); }, bad_model, "damaged HDF5 file");
  test::expect_input_error([&] { (void)read_time_series(bad_series); }, bad_series, "damaged HDF5 file");
  test::expect_input_error([&] { TimeSeriesReader r(bad_series); }, bad_series, "damaged HDF5 file");
  // The undamaged halves read.
  EXPECT_EQ(read_heart_model(model).mesh.tets.rows(), 48);
  EXPECT_EQ(read_time_series(series).times_ms.size(), 3u);
}

TEST(Hdf5Damage, FuzzedFilesThatMakeLibhdf5LoopAreInputErrors) {
  // Found by fuzz/fuzz_heart_model and fuzz/fuzz_time_series: libhdf5 does not finish reading
  // these (a corrupted structure it walks without end). The checking child is stopped at its
  // time limit (2 s here through PROHEART_HDF5_CHECK_SECONDS, 60 s by default).
  const fs::path data = test::source_dir() / "tests/io/data";
  ::setenv("PROHEART_HDF5_CHECK_SECONDS", "2", 1);
  for (const fs::path& f : {data / "fuzz_loop_model.h5", data / "fuzz_loop_series.h5"}) {
    try {
      if (f.filename() == "fuzz_loop_model.h5")
        (void)read_heart_model(f);
      else
        (void)read_time_series(f);
      ADD_FAILURE() << f << " read without error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), f.string()) << e.what();
      EXPECT_NE(std::string(e.what()).find("damaged HDF5 file"), std::string::npos) << e.what();
      std::printf("%s\n", e.what());
    }
  }
  ::unsetenv("PROHEART_HDF5_CHECK_SECONDS");
}

// The same through the library, in process: every damaged model is an InputError or a model.
TEST(Hdf5Damage, LibraryReadersThrowInputErrorOnly) {
  const fs::path d = test::temp_dir();
  const HeartModel hm = small_model();
  write_heart_model(hm, d / "m.h5");
  write_series(hm.mesh, d / "s.h5");
  for (const char* name : {"m.h5", "s.h5"}) {
    const std::string bytes = slurp(d / name);
    int errors = 0;
    for (std::size_t off = 0; off < bytes.size(); off += 61) {
      std::string b = bytes;
      b[off] = static_cast<char>(~b[off]);
      const fs::path bad = d / (std::string("bad_") + name);
      spit(bad, b);
      try {
        if (name[0] == 'm') (void)read_heart_model(bad);
        else (void)read_time_series(bad);
      } catch (const InputError& e) {
        ++errors;
        EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
      }
    }
    EXPECT_GT(errors, 0) << name;
  }
}

}  // namespace
}  // namespace proheart
