// The integrator's checkpoint (mechanics/dynamics.h DynamicsState): a stepper restored from a
// state written to an HDF5 checkpoint file and read back goes on exactly as the stepper that
// never stopped, bit for bit, also from inside Houbolt's Newmark start (the state's start steps
// left: the restored stepper must factor Newmark's matrix itself), corotational, under a load,
// the active stress and springs.

#include <gtest/gtest.h>

#include "core/checkpoint.h"
#include "mechanics/contraction.h"
#include "mechanics/dynamics.h"
#include "tetmesh/structured.h"
#include "test_support.h"

namespace proheart {
namespace {

TEST(DynamicsState, ARestoredStepperGoesOnBitForBitFromInsideTheNewmarkStart) {
  const TetMesh m = structured_box(Vec3::Zero(), Vec3::Constant(20), 5);
  DynamicsParams p;
  p.elasticity.material = isotropic_material(30.0, 0.45);
  p.elasticity.fibres = Points::Zero(m.tet_count(), 3);
  p.elasticity.fibres.col(0).setOnes();
  p.corotational = true;
  p.length_dependence = 1.45;
  p.dt_ms = 2.0;
  p.spring_stiffness = Eigen::VectorXd::Zero(m.point_count());
  for (Eigen::Index i = 0; i < m.point_count(); ++i)
    if (m.points(i, 2) < 1e-9) p.spring_stiffness[i] = 50;  // the bottom face held
  Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * m.point_count());
  for (Eigen::Index i = 0; i < m.point_count(); ++i)
    if (m.points(i, 2) > 20 - 1e-9) F[3 * i] = 5;  // a sudden shear on the top face
  std::vector<double> act(static_cast<std::size_t>(m.point_count()));
  for (Eigen::Index i = 0; i < m.point_count(); ++i) act[static_cast<std::size_t>(i)] = m.points(i, 0) / 0.5;
  ContractionParams cp;
  cp.sigma0_kPa = 6.0;

  DynamicsStepper a(m, p);
  Contraction ca(m, cp, intervals_from_activation(act, 100.0));
  a.start(0.0, {}, {}, F);  // out of equilibrium: two Newmark steps first
  auto step = [&](DynamicsStepper& s, Contraction& c) {
    c.advance(s.time_ms(), p.dt_ms);
    s.step(F, &c.sigma_kPa(), {});
  };
  step(a, ca);  // one Newmark step done, one left
  const DynamicsState st = a.state();
  ASSERT_EQ(st.start_steps, 1);
  const std::filesystem::path file = test::temp_dir() / "checkpoint.h5";
  const CheckpointFile ck(file, "test", {{"case", "cube"}});
  ck.write([&](h5::File& f) {
    write_dynamics_state(f, "/stepper", st);
    ckpt::write(f, "/sigma", ca.sigma_kPa());
  }, {});
  DynamicsState back;
  std::vector<double> sigma;
  ck.read([&](const h5::File& f) {
    back = read_dynamics_state(f, "/stepper", 3 * m.point_count());
    sigma = ckpt::read_doubles(f, "/sigma", m.tet_count());
  });

  DynamicsStepper b(m, p);  // a new process would build it the same way
  Contraction cb(m, cp, intervals_from_activation(act, 100.0));
  b.restore(back);
  cb.set_sigma(sigma);
  for (int k = 0; k < 40; ++k) {
    step(a, ca);
    step(b, cb);
  }
  EXPECT_EQ(a.time_ms(), b.time_ms());
  EXPECT_EQ(a.steps(), b.steps());
  EXPECT_EQ(a.factorisations(), b.factorisations());
  EXPECT_GT(a.displacement().cwiseAbs().maxCoeff(), 0.1);  // it moved
  EXPECT_EQ((a.displacement() - b.displacement()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((a.velocity() - b.velocity()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(ca.sigma_kPa(), cb.sigma_kPa());
  // A state of another mesh is refused, naming the checkpoint and the dataset.
  const auto e = test::input_error([&] { ck.read([&](const h5::File& f) { read_dynamics_state(f, "/stepper", 3); }); },
                                   "other mesh");
  EXPECT_EQ(e.file(), file.string());
  EXPECT_EQ(e.field(), "/stepper/U");
}

}  // namespace
}  // namespace proheart
