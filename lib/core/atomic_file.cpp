#include "core/atomic_file.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>

#include "core/error.h"

namespace proheart {
namespace fs = std::filesystem;

std::string file_extension(const fs::path& p) {
  std::string name = p.filename().string();
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  auto ext_of = [](const std::string& s) -> std::string {
    const auto dot = s.rfind('.');
    return dot == std::string::npos || dot == 0 ? std::string() : s.substr(dot);
  };
  std::string ext = ext_of(name);
  if (ext == ".gz") ext = ext_of(name.substr(0, name.size() - 3)) + ext;
  return ext;
}

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  static std::atomic<unsigned> counter{0};
  // Keep the full extension at the end of the temporary name: some writers (nifticlib) choose
  // the format and compression from it.
  const std::string ext = file_extension(target_);
  std::string stem = target_.filename().string();
  stem = stem.substr(0, stem.size() - ext.size());
  temp_ = target_.parent_path() /
          ("." + stem + ".tmp" + std::to_string(getpid()) + "-" + std::to_string(counter++) + ext);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  fs::rename(temp_, target_, ec);
  if (ec) throw InputError(target_.string(), "output", "cannot rename the finished file into place: " + ec.message());
  committed_ = true;
}

void require_not_an_input(const fs::path& output, const std::vector<fs::path>& inputs) {
  for (const auto& in : inputs) {
    std::error_code ec;
    const bool same = fs::exists(output, ec) && fs::exists(in, ec) && fs::equivalent(output, in, ec);
    if (same || fs::weakly_canonical(output, ec) == fs::weakly_canonical(in, ec))
      throw InputError(output.string(), "output", "refusing to overwrite the input " + in.string());
  }
}

}  // namespace proheart
