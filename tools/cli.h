#pragma once
// The one command-line convention of proheart's tools, held in one place (README "Tools" says it
// for users):
//   - inputs are positional, in the order data flows (image, model, series);
//   - the output is -o/--out: the file of a tool that writes one file, the folder of the others;
//   - the same thing has the same name, default and check in every tool: the option groups below
//     (--frame, the mask cleanup, the Mesh_3 criteria, the atlas alignment) are declared here once;
//   - --help shows every default and every range that is checked; --version, -q/--quiet and
//     -v/--verbose everywhere;
//   - the effective options are echoed at info level and returned by record() as JSON
//     ({"tool", "version", "command", "inputs", "output", "options"}) for the outputs' metadata,
//     so every output says how it was made;
//   - exit status 2 on bad input (the message names the file and the field), 3 on a numerical
//     failure, 1 on an internal error; every message is prefixed by the tool's name.
//
//   int main(int argc, char** argv) {
//     cli::Tool tool{"mesh-from-image", "what it does"};
//     tool.input("image", in, "3D image ...");
//     tool.output(out_dir, "Output folder (created)");
//     tool.option("--smooth", smooth, "Taubin iterations")->check(CLI::NonNegativeNumber);
//     return tool.run(argc, argv, [&] { ...; write(..., tool.record()); return 0; });
//   }

#include <CLI/CLI.hpp>

#include <cctype>
#include <exception>
#include <functional>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/log.h"
#include "tetmesh/mesh_from_image.h"
#include "tetmesh/tetrahedralize.h"

namespace proheart::cli {

/// The component cleanup of a mask, the same in image-threshold, image-morphology and
/// mesh-from-image: keep the largest component (on by default), its connectivity, hole filling.
struct MaskCleanup {
  bool keep_largest = true;
  int connectivity = 6;  ///< foreground connectivity (6, 18 or 26); the background uses the complement
  bool fill_holes = false;
};

class Tool {
 public:
  Tool(std::string name, std::string description) : app_{std::move(description), std::move(name)} {
    app_.option_defaults()->always_capture_default();
    app_.set_version_flag("--version", app_.get_name() + " (proheart " + version() + ")", "Print the version and exit");
    app_.add_flag("-q,--quiet", quiet_, "Only errors on stderr");
    app_.add_flag("-v,--verbose", verbose_, "Debug messages on stderr");
  }
  Tool(const Tool&) = delete;
  Tool& operator=(const Tool&) = delete;

  const std::string& name() const { return app_.get_name(); }
  CLI::App& app() { return app_; }

  /// An option bound to `value`, recorded under its first long name (without dashes).
  template <class T>
  CLI::Option* option(const std::string& names, T& value, const std::string& help) {
    CLI::Option* o = app_.add_option(names, value, help);
    record_as(o, [&value] { return nlohmann::json(value); });
    return o;
  }
  /// A flag bound to `value`. "--x,!--no-x" or "!--no-x" (value true by default) is recorded as "x".
  CLI::Option* flag(const std::string& names, bool& value, const std::string& help) {
    CLI::Option* o = app_.add_flag(names, value, help);
    record_as(o, [&value] { return nlohmann::json(value); });
    return o;
  }
  /// A required positional input (a file or folder path).
  CLI::Option* input(const std::string& name, std::string& path, const std::string& help) {
    return option(name, path, help)->required();
  }
  /// The output: -o/--out, required (a file or a folder, as `help` says).
  CLI::Option* output(std::string& path, const std::string& help) {
    return option("-o,--out", path, help)->required();
  }

  // Option groups, the same in every tool that has them.

  /// --frame N: one frame of a 4D image or DICOM cine folder; -1 (the default) needs a 3D image.
  CLI::Option* frame(int& frame, const std::string& of = "the input image") {
    return option("--frame", frame,
                  "Frame (0-based) of " + of + " when it is 4D or a DICOM cine folder (-1: it must be 3D)")
        ->check(CLI::Range(-1, 1 << 20));
  }
  /// --keep-largest/--keep-all, --connectivity and (when `with_fill`) --fill-holes.
  void mask_cleanup(MaskCleanup& c, bool with_fill = true) {
    flag("--keep-largest,!--keep-all", c.keep_largest,
         "Keep only the largest connected component (default), or every component");
    option("--connectivity", c.connectivity,
           "Foreground connectivity of the components and holes (the background uses the complement: 6 <-> 26, "
           "18 -> 6)")
        ->check(CLI::IsMember({6, 18, 26}));
    if (with_fill) flag("--fill-holes", c.fill_holes, "Fill background regions not connected to the grid border");
  }
  /// The CGAL Mesh_3 criteria (tetmesh/tetrahedralize.h), defaults those of a heart model
  /// (MeshFromImageParams::default_criteria: 3 mm sizes, 0.5 mm facet distance, ~35k tets on the
  /// sample): sizes in mm, 0 = automatic from the surface's mean edge (TetCriteria says how),
  /// sliver optimisers, seed. Overwrites `c` with those defaults before the options are parsed.
  void mesh_criteria(TetCriteria& c) {
    c = MeshFromImageParams::default_criteria();
    option("--facet-angle", c.facet_angle_deg, "Min angle of the boundary triangles (degrees)")
        ->check(CLI::Range(1e-6, 30.0));
    option("--facet-size", c.facet_size_mm, "Max boundary triangle Delaunay-ball radius (mm; 0 = automatic)")
        ->check(CLI::NonNegativeNumber);
    option("--facet-distance", c.facet_distance_mm, "Max surface approximation error (mm; 0 = automatic)")
        ->check(CLI::NonNegativeNumber);
    option("--radius-edge", c.cell_radius_edge_ratio, "Max tet circumradius / shortest edge")
        ->check(CLI::Range(2.0, 1e6));
    option("--cell-size", c.cell_size_mm, "Max tet circumradius (mm; 0 = automatic)")->check(CLI::NonNegativeNumber);
    flag("!--no-perturb", c.perturb, "Skip the sliver perturbation");
    flag("!--no-exude", c.exude, "Skip the sliver exudation");
    option("--seed", c.seed, "Random seed of the mesher (equal seeds give equal meshes)");
  }
  /// --align: how an atlas (zones or fibre vectors) is aligned to the mesh.
  CLI::Option* atlas_align(std::string& align) {
    return option("--align", align,
                  "Atlas alignment: auto (the alignment stored in the model by an earlier atlas step, else "
                  "rigid+scale), rigid+scale, affine, or none (the atlas is in the mesh's frame)")
        ->check(CLI::IsMember({"auto", "rigid+scale", "affine", "none"}));
  }

  /// --checkpoint-interval-ms T and --resume of the long runs (simulate-heart, segment-sequence):
  /// the state saved to OUT/checkpoint.h5 every T ms of `time` time, and a run resumed from it.
  void checkpointing(double& interval_ms, bool& resume, const std::string& time, const std::string& same) {
    option("--checkpoint-interval-ms", interval_ms,
           "Save the run's state to OUT/checkpoint.h5 every this much " + time + " time (ms; 0: never)")
        ->check(CLI::Range(0.0, 1e9));
    flag("--resume", resume, "Go on from OUT/checkpoint.h5 after a kill (" + same + ")");
  }

  /// The effective options: every declared option's value after parsing (defaults included),
  /// the positional inputs and the output left out.
  nlohmann::json options() const { return recorded(Kind::option); }
  /// How an output was made: {"tool", "version", "command", "inputs" (the positional
  /// arguments by name), "output", "options"}.
  nlohmann::json record() const {
    const nlohmann::json out = recorded(Kind::output);
    return {{"tool", name()},
            {"version", version()},
            {"command", command_},
            {"inputs", recorded(Kind::input)},
            {"output", out.contains("out") ? out["out"] : nlohmann::json()},
            {"options", options()}};
  }

  /// One line for the log: "<tool> (proheart X.Y.Z): in=... out=...; key=value ..." with every
  /// option's effective value (strings unquoted).
  std::string echo() const {
    auto text = [](const nlohmann::json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); };
    std::string line = name() + " (proheart " + version() + "):";
    const nlohmann::json inputs = recorded(Kind::input), output = recorded(Kind::output), opts = options();
    for (const auto& [k, v] : inputs.items()) line += " " + k + "=" + text(v);
    for (const auto& [k, v] : output.items()) line += " " + k + "=" + text(v);
    line += ";";
    for (const auto& [k, v] : opts.items()) line += " " + k + "=" + text(v);
    return line;
  }

  /// Parses the command line, echoes the options (info), runs `body` and maps its errors to the
  /// exit statuses of the convention.
  template <class Body>
  int run(int argc, char** argv, Body&& body) {
    for (int i = 0; i < argc; ++i) command_ += (i ? " " : "") + quoted(i ? argv[i] : name());
    try {
      app_.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app_.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
      return app_.exit(e);
    } catch (const CLI::CallForVersion& e) {
      return app_.exit(e);
    } catch (const CLI::ParseError& e) {
      std::cerr << name() << ": error: " << e.what() << "\nRun with --help for more information.\n";
      return 2;
    }
    if (quiet_) set_log_level(LogLevel::error);
    if (verbose_) set_log_level(LogLevel::debug);
    PROHEART_INFO(echo());
    try {
      return body();
    } catch (const InputError& e) {
      std::cerr << name() << ": error: " << e.what() << '\n';
      return 2;
    } catch (const NumericalError& e) {
      std::cerr << name() << ": numerical failure: " << e.what() << '\n';
      return 3;
    } catch (const std::exception& e) {
      std::cerr << name() << ": internal error: " << e.what() << '\n';
      return 1;
    }
  }

 private:
  enum class Kind { input, output, option };
  struct Recorder {
    Kind kind;
    std::string key;
    std::function<nlohmann::json()> value;
  };
  void record_as(CLI::Option* o, std::function<nlohmann::json()> value) {
    const bool positional = o->get_lnames().empty() && o->get_snames().empty();
    std::string key = positional ? o->get_name() : o->get_lnames().empty() ? o->get_snames().front()
                                                                          : o->get_lnames().front();
    const Kind kind = positional ? Kind::input : key == "out" ? Kind::output : Kind::option;
    if (key.rfind("no-", 0) == 0) key = key.substr(3);  // "!--no-x" records x
    for (char& ch : key) ch = ch == '-' ? '_' : static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    recorders_.push_back({kind, std::move(key), std::move(value)});
  }
  nlohmann::json recorded(Kind kind) const {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& r : recorders_)
      if (r.kind == kind) j[r.key] = r.value();
    return j;
  }
  static std::string quoted(const std::string& s) {
    if (!s.empty() && s.find_first_of(" \t'\"\\$") == std::string::npos) return s;
    std::string q = "'";
    for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    return q + "'";
  }

  CLI::App app_;
  bool quiet_ = false, verbose_ = false;
  std::vector<Recorder> recorders_;
  std::string command_;
};

}  // namespace proheart::cli
