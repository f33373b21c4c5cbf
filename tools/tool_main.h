#pragma once
// The one try/catch every tool's main goes through: user errors -> exit 2, numerical failures
// -> exit 3, anything else -> exit 1, each with a one-line message on stderr prefixed by the
// tool's name (not the path it was run by). Every tool also answers -q/--quiet, -v/--verbose and
// --version ("<tool> (proheart X.Y.Z)").
//
//   int main(int argc, char** argv) {
//     CLI::App app{"what the tool does"};
//     ... declare options ...
//     return proheart::tool_main(app, argc, argv, [&] { ...; return 0; });
//   }

#include <CLI/CLI.hpp>

#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include "core/error.h"
#include "core/log.h"

namespace proheart {

template <class Body>
int tool_main(CLI::App& app, int argc, char** argv, Body&& body) {
  bool quiet = false;
  bool verbose = false;
  if (app.get_name().empty() && argc > 0) app.name(std::filesystem::path(argv[0]).filename().string());
  if (!app.get_option_no_throw("--version"))
    app.set_version_flag("--version", app.get_name() + " (proheart " + version() + ")", "Print the version and exit");
  if (!app.get_option_no_throw("--quiet")) app.add_flag("-q,--quiet", quiet, "Only errors on stderr");
  if (!app.get_option_no_throw("--verbose")) app.add_flag("-v,--verbose", verbose, "Debug messages on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  if (quiet) set_log_level(LogLevel::error);
  if (verbose) set_log_level(LogLevel::debug);
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << app.get_name() << ": error: " << e.what() << '\n';
    return 2;
  } catch (const NumericalError& e) {
    std::cerr << app.get_name() << ": numerical failure: " << e.what() << '\n';
    return 3;
  } catch (const std::exception& e) {
    std::cerr << app.get_name() << ": internal error: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace proheart
