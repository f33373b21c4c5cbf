#include "core/output_set.h"

#include <signal.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"

namespace proheart {
namespace fs = std::filesystem;

// ---- XXH64: Debian's libxxhash ---------------------------------------------------------------

namespace {

std::string hex16(std::uint64_t h) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

}  // namespace

std::uint64_t xxh64(const void* data, std::size_t size, std::uint64_t seed) { return XXH64(data, size, seed); }

std::string xxh64_file(const fs::path& file) {
  std::ifstream f(file, std::ios::binary);
  if (!f) throw InputError(file.string(), "output set", "cannot open the file to hash it");
  std::unique_ptr<XXH64_state_t, decltype(&XXH64_freeState)> state(XXH64_createState(), &XXH64_freeState);
  PROHEART_ASSERT(state && XXH64_reset(state.get(), 0) == XXH_OK, "XXH64_createState / XXH64_reset failed");
  std::vector<char> buf(1 << 20);
  while (f) {
    f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    PROHEART_ASSERT(XXH64_update(state.get(), buf.data(), static_cast<std::size_t>(f.gcount())) == XXH_OK,
                    "XXH64_update failed");
  }
  if (f.bad()) throw InputError(file.string(), "output set", "cannot read the file to hash it");
  return hex16(XXH64_digest(state.get()));
}

// ---- helpers -----------------------------------------------------------------------------

namespace {

constexpr const char* kJournal = ".commit";
constexpr const char* kFormat = "proheart-output-set";
constexpr std::uintmax_t kMaxMarkerBytes = 64u << 20;

/// A name from a marker or a journal (which a hostile or damaged file could fill with anything):
/// relative, no "." or ".." parts, nothing empty. Only such names are ever opened or removed.
bool safe_relative(const std::string& name) {
  if (name.empty() || name.front() == '/' || name.find('\\') != std::string::npos || name.find('\0') != std::string::npos)
    return false;
  std::stringstream ss(name);
  std::string part;
  while (std::getline(ss, part, '/'))
    if (part.empty() || part == "." || part == "..") return false;
  return name.back() != '/';
}

nlohmann::json read_json(const fs::path& p, bool* ok) {
  *ok = false;
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  if (ec || size > kMaxMarkerBytes) return nullptr;
  std::ifstream f(p, std::ios::binary);
  if (!f) return nullptr;
  nlohmann::json j = nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return nullptr;
  *ok = true;
  return j;
}

void rename_into_place(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  if (to.has_parent_path()) fs::create_directories(to.parent_path(), ec);
  ec.clear();
  fs::rename(from, to, ec);
  if (ec) throw InputError(to.string(), "output", "cannot rename the finished file into place: " + ec.message());
}

/// The test hook: PROHEART_OUTPUT_SET_KILL_AT=staged kills the process as commit() starts
/// (everything staged, nothing journaled); =K kills it after K files of the set were renamed
/// into place (0: just after the previous marker was removed). Only tests set it.
void maybe_killed_at(const char* point, long renamed) {
  const char* at = std::getenv("PROHEART_OUTPUT_SET_KILL_AT");
  if (!at || !*at) return;
  const bool hit = std::strcmp(point, "staged") == 0 ? std::strcmp(at, "staged") == 0
                                                     : std::strcmp(at, "staged") != 0 && std::atol(at) == renamed;
  if (hit) ::raise(SIGKILL);
}

/// Carries out a journaled commit (or what is left of it): the old marker removed, the staged
/// files renamed, the old set's leftovers removed, the marker renamed, the staging removed.
/// Each step is skipped once done, so a commit killed anywhere is finished by running it again.
void apply_journal(const fs::path& dir, const fs::path& staging, const nlohmann::json& journal, bool hook) {
  const std::string marker = journal.at("marker").get<std::string>();
  if (!safe_relative(marker)) throw InputError((staging / kJournal).string(), "marker", "not a relative file name");
  const fs::path staged_marker = staging / marker;
  std::error_code ec;
  if (fs::exists(staged_marker, ec)) {
    fs::remove(dir / marker, ec);  // never an old marker beside new files
    long renamed = 0;
    if (hook) maybe_killed_at("renamed", renamed);
    for (const auto& f : journal.at("files")) {
      const std::string name = f.get<std::string>();
      if (!safe_relative(name)) continue;
      if (fs::exists(staging / name, ec)) rename_into_place(staging / name, dir / name);
      ++renamed;
      if (hook) maybe_killed_at("renamed", renamed);
    }
    for (const auto& f : journal.value("remove", nlohmann::json::array())) {
      const std::string name = f.get<std::string>();
      if (!safe_relative(name)) continue;
      if (fs::is_regular_file(fs::symlink_status(dir / name, ec))) fs::remove(dir / name, ec);
    }
    rename_into_place(staged_marker, dir / marker);
  }
  fs::remove_all(staging, ec);
}

std::atomic<unsigned> staging_counter{0};

}  // namespace

// ---- OutputSet ---------------------------------------------------------------------------

OutputSet::OutputSet(fs::path dir, std::string marker) : dir_(std::move(dir)), marker_(std::move(marker)) {
  PROHEART_REQUIRE(safe_relative(marker_) && marker_.find('/') == std::string::npos, dir_.string(), "output",
                   "internal: bad marker name \"" << marker_ << "\"");
  create_output_folder(dir_);
  staging_ = dir_ / (".staging-" + std::to_string(::getpid()) + "-" + std::to_string(staging_counter++));
  std::error_code ec;
  fs::remove_all(staging_, ec);
  fs::create_directory(staging_, ec);
  if (ec) throw InputError(staging_.string(), "output", "cannot create the staging folder: " + ec.message());
}

OutputSet::~OutputSet() {
  // A journaled commit that failed is left for the next run to finish; anything else goes.
  if (!committed_ && !journaled_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

fs::path OutputSet::staged(const fs::path& name) {
  const std::string n = name.generic_string();
  PROHEART_REQUIRE(safe_relative(n) && n != kJournal, dir_.string(), "output",
                   "internal: an output set's file needs a relative name without \"..\", got \"" << n << "\"");
  const fs::path p = staging_ / name;
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  if (ec) throw InputError(p.parent_path().string(), "output", "cannot create the folder: " + ec.message());
  return p;
}

void OutputSet::commit() {
  PROHEART_REQUIRE(!committed_, dir_.string(), "output", "internal: the output set is already committed");
  maybe_killed_at("staged", 0);
  // 1. The listing of every staged file (AtomicFile temporaries left by a failed writer excluded).
  std::vector<OutputSetEntry> files;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(staging_, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const std::string name = fs::relative(it->path(), staging_).generic_string();
    if (name == kJournal || name == marker_ || atomic_temp_pid(it->path().filename().string()) >= 0) continue;
    files.push_back({name, fs::file_size(it->path()), xxh64_file(it->path())});
  }
  if (ec) throw InputError(staging_.string(), "output", "cannot list the staging folder: " + ec.message());
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.name < b.name; });

  // The marker: the staged one (a JSON object) with the listing added, or a new one.
  const fs::path staged_marker = staging_ / marker_;
  nlohmann::json m = nlohmann::json::object();
  if (fs::exists(staged_marker, ec)) {
    bool ok = false;
    m = read_json(staged_marker, &ok);
    PROHEART_REQUIRE(ok && m.is_object(), (dir_ / marker_).string(), "output",
                     "internal: an output set's marker must be a JSON object");
  }
  nlohmann::json listing = nlohmann::json::array();
  std::set<std::string> names;
  for (const auto& f : files) {
    listing.push_back({{"name", f.name}, {"bytes", f.bytes}, {"xxh64", f.xxh64}});
    names.insert(f.name);
  }
  m["output_set"] = {{"format", kFormat},
                     {"version", 1},
                     {"hash", "xxh64 (seed 0, as xxhsum -H64 prints it)"},
                     {"files", listing}};

  // The previous run's files of this marker that the new set does not hold, removed with the
  // commit when the same tool made both (a rerun with fewer frames or plots leaves no strays).
  nlohmann::json remove = nlohmann::json::array();
  bool ok = false;
  const nlohmann::json old = fs::exists(dir_ / marker_, ec) ? read_json(dir_ / marker_, &ok) : nlohmann::json();
  auto tool_of = [](const nlohmann::json& j) -> std::string {
    if (!j.is_object() || !j.contains("made_by") || !j["made_by"].is_object()) return "";
    const auto& t = j["made_by"].value("tool", nlohmann::json());
    return t.is_string() ? t.get<std::string>() : "";
  };
  if (ok && old.is_object() && old.contains("output_set") && old["output_set"].is_object() && !tool_of(m).empty() &&
      tool_of(m) == tool_of(old))
    for (const auto& f : old["output_set"].value("files", nlohmann::json::array()))
      if (f.is_object() && f.contains("name") && f["name"].is_string()) {
        const std::string n = f["name"].get<std::string>();
        if (safe_relative(n) && n != marker_ && !names.count(n)) remove.push_back(n);
      }

  write_text_file(staged_marker, m.dump(2) + "\n");
  // 2. The journal: from here on the commit goes forward, even after a kill.
  nlohmann::json names_json = nlohmann::json::array();
  for (const auto& f : files) names_json.push_back(f.name);
  const nlohmann::json journal = {{"format", kFormat}, {"marker", marker_}, {"files", names_json}, {"remove", remove}};
  write_text_file(staging_ / kJournal, journal.dump(1) + "\n");
  journaled_ = true;
  // 3-4.
  apply_journal(dir_, staging_, journal, /*hook=*/true);
  files_ = std::move(files);
  committed_ = true;
}

// ---- stale staging -----------------------------------------------------------------------

long output_staging_pid(const std::string& name) {
  static const std::string prefix = ".staging-";
  if (name.rfind(prefix, 0) != 0) return -1;
  std::size_t i = prefix.size(), j = i;
  while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j]))) ++j;
  if (j == i || j - i > 9 || j >= name.size() || name[j] != '-') return -1;
  std::size_t k = j + 1, l = k;
  while (l < name.size() && std::isdigit(static_cast<unsigned char>(name[l]))) ++l;
  if (l == k || l != name.size()) return -1;
  return std::stol(name.substr(i, j - i));
}

bool finish_or_remove_stale_staging(const fs::path& staging) {
  const long pid = output_staging_pid(staging.filename().string());
  std::error_code ec;
  if (!process_gone(pid) || !fs::is_directory(fs::symlink_status(staging, ec))) return false;
  const fs::path jpath = staging / kJournal;
  bool ok = false;
  const nlohmann::json journal = fs::exists(jpath, ec) ? read_json(jpath, &ok) : nlohmann::json();
  if (ok && journal.is_object() && journal.value("format", "") == kFormat && journal.contains("marker") &&
      journal["marker"].is_string() && journal.contains("files") && journal["files"].is_array()) {
    try {
      apply_journal(staging.parent_path(), staging, journal, /*hook=*/false);
      PROHEART_INFO("finished the commit of the outputs of process " << pid << " (killed during it) in "
                                                                    << staging.parent_path().string());
      return true;
    } catch (const std::exception& e) {
      PROHEART_WARN("cannot finish the interrupted commit in " << staging.string() << ": " << e.what());
      return false;
    }
  }
  fs::remove_all(staging, ec);
  PROHEART_INFO("removed " << staging.string() << ", the unfinished outputs of process " << pid << " that is gone");
  return !ec;
}

// ---- readers -----------------------------------------------------------------------------

namespace {

struct Marker {
  std::string name;
  std::vector<OutputSetEntry> files;
};

std::vector<Marker> markers_in(const fs::path& dir) {
  std::vector<Marker> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const bool candidate = name == OutputSet::kDefaultMarker || (name.size() > 5 && name.substr(name.size() - 5) == ".json");
    std::error_code fec;
    if (!candidate || !it->is_regular_file(fec)) continue;
    bool ok = false;
    const nlohmann::json j = read_json(it->path(), &ok);
    if (!ok || !j.is_object() || !j.contains("output_set") || !j["output_set"].is_object()) continue;
    const auto& s = j["output_set"];
    if (s.value("format", "") != kFormat || !s.contains("files") || !s["files"].is_array()) continue;
    Marker m{name, {}};
    for (const auto& f : s["files"]) {
      if (!f.is_object() || !f.contains("name") || !f["name"].is_string()) continue;
      OutputSetEntry e;
      e.name = f["name"].get<std::string>();
      if (!safe_relative(e.name)) continue;
      e.bytes = f.contains("bytes") && f["bytes"].is_number_unsigned() ? f["bytes"].get<std::uintmax_t>() : 0;
      e.xxh64 = f.contains("xxh64") && f["xxh64"].is_string() ? f["xxh64"].get<std::string>() : "";
      m.files.push_back(std::move(e));
    }
    out.push_back(std::move(m));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return out;
}

/// The journaled (committing or interrupted) staging folders of `dir`: name -> files it renames.
std::map<std::string, std::vector<std::string>> commits_in(const fs::path& dir) {
  std::map<std::string, std::vector<std::string>> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code fec;
    if (output_staging_pid(name) < 0 || !it->is_directory(fec) || !fs::exists(it->path() / kJournal, fec)) continue;
    bool ok = false;
    const nlohmann::json j = read_json(it->path() / kJournal, &ok);
    std::vector<std::string> files;
    if (ok && j.is_object() && j.contains("files") && j["files"].is_array())
      for (const auto& f : j["files"])
        if (f.is_string()) files.push_back(f.get<std::string>());
    if (ok && j.is_object() && j.contains("marker") && j["marker"].is_string()) files.push_back(j["marker"].get<std::string>());
    out[name] = files;
  }
  return out;
}

/// "" if `file` matches `e`, else what differs.
std::string mismatch(const fs::path& file, const OutputSetEntry& e) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return "is missing";
  const auto bytes = fs::file_size(file, ec);
  if (ec) return "cannot be read";
  if (bytes != e.bytes) return "has " + std::to_string(bytes) + " bytes, the set lists " + std::to_string(e.bytes);
  try {
    const std::string h = xxh64_file(file);
    if (h != e.xxh64) return "has XXH64 " + h + ", the set lists " + e.xxh64;
  } catch (const std::exception&) {
    return "cannot be read";
  }
  return "";
}

std::string in_commit(const fs::path& dir, const std::string& staging) {
  const long pid = output_staging_pid(staging);
  return (dir / staging).string() + ": a commit " +
         (process_gone(pid) ? "interrupted (process " + std::to_string(pid) +
                                  " is gone; the next proheart run with this output folder finishes it)"
                            : "in progress (process " + std::to_string(pid) + ")");
}

}  // namespace

OutputSetCheck check_output_set(const fs::path& dir) {
  OutputSetCheck c;
  for (const auto& m : markers_in(dir)) {
    c.markers.push_back(m.name);
    for (const auto& e : m.files) {
      const std::string why = mismatch(dir / e.name, e);
      if (!why.empty()) c.problems.push_back((dir / e.name).string() + " " + why + " (" + m.name + ")");
    }
  }
  for (const auto& [staging, files] : commits_in(dir)) c.problems.push_back(in_commit(dir, staging));
  c.state = !c.problems.empty() ? OutputSetState::incomplete
            : c.markers.empty() ? OutputSetState::none
                                : OutputSetState::complete;
  return c;
}

std::vector<std::string> output_set_problems(const fs::path& file) {
  std::vector<std::string> out;
  const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");
  const std::string name = file.filename().string();
  std::vector<std::string> mismatches;
  bool listed = false, matched = false;
  for (const auto& m : markers_in(dir))
    for (const auto& e : m.files)
      if (e.name == name) {
        listed = true;
        const std::string why = mismatch(file, e);
        if (why.empty()) matched = true;
        else mismatches.push_back(file.string() + " " + why + " (" + (dir / m.name).string() +
                                  "): it is not the file of that run's set, the files beside it may be of another run");
      }
  if (listed && !matched) out = mismatches;
  for (const auto& [staging, files] : commits_in(dir))
    if (std::find(files.begin(), files.end(), name) != files.end())
      out.push_back(in_commit(dir, staging) + " names " + name + ": it and the files beside it may be of two runs");
  return out;
}

void warn_if_not_in_its_set(const fs::path& file) {
  try {
    for (const auto& p : output_set_problems(file)) PROHEART_WARN(p);
  } catch (const std::exception& e) {
    PROHEART_DEBUG("output set check of " << file.string() << ": " << e.what());
  }
}

}  // namespace proheart
