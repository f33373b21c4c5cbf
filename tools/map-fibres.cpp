// map-fibres: assigns a fibre (and sheet) direction to every tet of a heart model with the
// rule-based LDRB method (Bayer et al. 2012): Laplace coordinates, helix angle from alpha_endo
// at the endocardium to alpha_epi at the epicardium.
//   1. read the model (.h5); it needs the lv_endo and epi surfaces (label-mesh makes them)
//   2. LDRB Laplace solves (P1, CHOLMOD), frames, helix and sheet angles
//   3. write OUT.h5 + OUT.xdmf with fibres and sheets as cell data
//
// Sample runs:
//   map-fibres heart_labelled.h5 heart_fibres.h5
//   map-fibres heart_labelled.h5 heart_fibres.h5 --alpha-endo 70 --alpha-epi -50

#include <CLI/CLI.hpp>

#include <iostream>

#include "anatomy/fibres.h"
#include "core/atomic_file.h"
#include "io/heart_model_io.h"
#include "tool_main.h"

int main(int argc, char** argv) {
  using namespace proheart;
  CLI::App app{"Rule-based (LDRB) fibre directions for a heart model"};
  std::string in, out;
  LdrbParams p;
  app.add_option("MODEL", in, "Heart model with tagged surfaces (.h5)")->required();
  app.add_option("OUT", out, "Output heart model (.h5; an .xdmf is written beside it)")->required();
  app.add_option("--alpha-endo", p.alpha_endo_deg, "Helix angle at the endocardium (degrees)")->capture_default_str();
  app.add_option("--alpha-epi", p.alpha_epi_deg, "Helix angle at the epicardium (degrees)")->capture_default_str();
  app.add_option("--beta-endo", p.beta_endo_deg, "Sheet angle at the endocardium (degrees)")->capture_default_str();
  app.add_option("--beta-epi", p.beta_epi_deg, "Sheet angle at the epicardium (degrees)")->capture_default_str();

  return tool_main(app, argc, argv, [&] {
    for (auto [name, v] : {std::pair{"--alpha-endo", p.alpha_endo_deg}, {"--alpha-epi", p.alpha_epi_deg},
                           {"--beta-endo", p.beta_endo_deg}, {"--beta-epi", p.beta_epi_deg}})
      PROHEART_REQUIRE(std::abs(v) <= 90, "", name, "must be within [-90, 90] degrees, got " << v);
    require_not_an_input(out, {in});
    HeartModel model = read_heart_model(in);
    PROHEART_REQUIRE(model.surfaces.count("lv_endo") && model.surfaces.count("epi"), in, "/surfaces",
                     "the model has no lv_endo/epi surfaces: run label-mesh first");
    const FibreField ff = ldrb_fibres(model.mesh, model.surfaces, p);
    model.fibres = ff.fibres;
    model.sheets = ff.sheets;
    model.metadata["fibres"] = {{"method", "LDRB (Bayer et al. 2012)"}, {"alpha_endo_deg", p.alpha_endo_deg},
                                {"alpha_epi_deg", p.alpha_epi_deg}, {"beta_endo_deg", p.beta_endo_deg},
                                {"beta_epi_deg", p.beta_epi_deg}, {"model", in}};
    write_heart_model(model, out);
    std::cout << "map-fibres: LDRB fibres for " << model.mesh.tet_count() << " tets (helix " << p.alpha_endo_deg
              << " deg endo -> " << p.alpha_epi_deg << " deg epi) -> " << out << '\n';
    return 0;
  });
}
