#include "core/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <fstream>

#include "core/error.h"
#include "core/log.h"
#include "core/output_set.h"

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

fs::path hdf5_path_for(const fs::path& p) {
  const std::string ext = file_extension(p);
  if (ext != ".xdmf" && ext != ".xmf") return p;
  fs::path h5 = p;
  return h5.replace_extension(".h5");
}

namespace {

// The files a path stands for: itself, and for X.h5 / X.xdmf / X.xmf the whole pair.
std::vector<fs::path> same_files(const fs::path& p) {
  const std::string ext = file_extension(p);
  if (ext != ".h5" && ext != ".xdmf" && ext != ".xmf") return {p};
  fs::path stem = p;
  stem.replace_extension();
  return {p, fs::path(stem).concat(".h5"), fs::path(stem).concat(".xdmf"), fs::path(stem).concat(".xmf")};
}

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec, ea, eb;
  if (fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec)) return true;
  const fs::path ca = fs::weakly_canonical(a, ea), cb = fs::weakly_canonical(b, eb);
  return !ea && !eb && ca == cb;
}

}  // namespace

void require_not_an_input(const fs::path& output, const std::vector<fs::path>& inputs) {
  for (const auto& in : inputs) {
    if (in.empty()) continue;
    for (const auto& o : same_files(output))
      for (const auto& i : same_files(in))
        if (same_file(o, i)) {
          std::string what = "refusing to overwrite the input " + in.string();
          if (o != output || i != in) what += " (" + o.string() + " and " + i.string() + " are one model or series)";
          throw InputError(output.string(), "output", what);
        }
  }
}

void create_output_folder(const fs::path& dir) {
  check_output_folder(dir);
  std::error_code ec;
  if (fs::is_directory(dir, ec)) {
    remove_stale_temporaries(dir);
    return;
  }
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir.string(), "output", "cannot create the folder: " + ec.message());
}

long atomic_temp_pid(const std::string& name) {
  // "." + stem + ".tmp" + pid + "-" + counter + ext, ext empty or starting with '.'.
  if (name.size() < 8 || name[0] != '.') return -1;
  for (std::size_t at = name.rfind(".tmp"); at != std::string::npos && at > 0; at = name.rfind(".tmp", at - 1)) {
    std::size_t i = at + 4, j = i;
    while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j]))) ++j;
    if (j == i || j - i > 9 || j >= name.size() || name[j] != '-') continue;
    std::size_t k = j + 1, l = k;
    while (l < name.size() && std::isdigit(static_cast<unsigned char>(name[l]))) ++l;
    if (l == k || (l < name.size() && name[l] != '.')) continue;
    return std::stol(name.substr(i, j - i));
  }
  return -1;
}

int remove_stale_temporaries(const fs::path& dir) {
  std::error_code ec;
  int removed = 0;
  std::vector<fs::path> stagings;  // dealt with after the listing: finishing a commit adds files
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code dec;
    if (output_staging_pid(name) > 0 && it->is_directory(dec)) {  // an OutputSet's staging folder
      stagings.push_back(it->path());
      continue;
    }
    const long pid = atomic_temp_pid(name);
    if (pid <= 0 || !it->is_regular_file(ec)) continue;
    if (!process_gone(pid)) continue;  // running (or not ours to ask)
    std::error_code rec;
    if (fs::remove(it->path(), rec)) {
      ++removed;
      PROHEART_INFO("removed " << it->path().string() << ", a temporary of process " << pid << " that is gone");
    }
  }
  for (const auto& s : stagings)
    if (finish_or_remove_stale_staging(s)) ++removed;
  return removed;
}

void check_output_folder(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return;
  // The nearest part of the path that exists must be a folder.
  for (fs::path p = dir; !p.empty(); p = p.parent_path()) {
    const fs::file_status st = fs::status(p, ec);
    if (fs::exists(st)) {
      if (!fs::is_directory(st))
        throw InputError(dir.string(), "output",
                         p == dir ? "exists and is not a folder" : "cannot create the folder: " + p.string() + " is a file, not a folder");
      break;
    }
    if (p == p.parent_path()) break;
  }
}

void write_text_file(const std::filesystem::path& path, const std::string& text) {
  AtomicFile out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    f << text;
    f.close();
    PROHEART_REQUIRE(f.good(), path.string(), "output", "write failed (disk full?)");
  }
  out.commit();
}

bool process_gone(long pid) { return pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH; }

}  // namespace proheart
