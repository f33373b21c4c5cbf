#pragma once
// What every fuzz target shares: the input bytes written to a file of the reader's extension in
// a per-process scratch folder, and the one rule of the readers under attack — bad bytes end in
// proheart::InputError (a clear message, exit 2 in the tools). Anything else escaping the reader
// (another exception, a crash, a hang, an out-of-bounds access seen by ASan/UBSan, more memory
// than libFuzzer's -rss_limit_mb) is a finding.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace proheart::fuzz {

/// The scratch folder of this process (created on first use).
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("proheart-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// Writes the bytes to scratch()/`name` and returns its path.
inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size, const std::string& name) {
  const auto p = scratch() / name;
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

/// Runs `read` and accepts only a normal return or an InputError.
template <class F>
int expect_input_error_only(F&& read) {
  try {
    read();
  } catch (const InputError&) {
  }
  return 0;
}

}  // namespace proheart::fuzz

/// One fuzz target reading a file of extension EXT with the expression READ(path).
#define PROHEART_FUZZ_FILE_READER(EXT, READ)                                                   \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {          \
    const auto path = ::proheart::fuzz::write_input(data, size, std::string("input") + (EXT)); \
    return ::proheart::fuzz::expect_input_error_only([&] { (void)(READ(path)); });              \
  }
