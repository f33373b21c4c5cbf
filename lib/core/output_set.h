#pragma once
// The outputs of one run appear in their folder as a set, or not at all.
//
// A tool that writes several files into a folder (a model's X.h5 + X.xdmf, a .vtu, a summary
// JSON...) writes each of them into a staging folder inside the output folder
// (DIR/.staging-PID-N/, so every writer's own AtomicFile rename happens there and the base names
// an XDMF refers to stay right) and then commits the set:
//   1. every staged file is listed (name, size, XXH64 hash) into the set's marker: the JSON the
//      tool writes last (summary.json, NAME_quality.json, truth.json, contours.json,
//      report.json), which gains an "output_set" member, or a ".proheart-complete" file;
//   2. a journal (.staging-PID-N/.commit) is written: from here on the commit goes forward;
//   3. the previous run's marker of the same name is removed, so an interrupted commit never
//      leaves an old marker that vouches for new files;
//   4. every staged file is renamed into place, the files the previous marker listed and the
//      new set does not hold are removed, and the marker is renamed into place last.
// Killed before step 2, the folder holds the previous run's complete set and a staging folder
// that the next run removes; killed during steps 3-4, the next run in the folder finishes the
// commit from the journal (remove_stale_temporaries, called by create_output_folder), and
// check_output_set() says "incomplete" until then. Destroyed without commit (an exception),
// the staging folder is removed.
//
// Readers: check_output_set(dir) says whether a folder's sets are complete. The model and series
// readers (lib/io) warn when they read a file that a marker in its folder lists with another
// size or hash, or that an interrupted commit in its folder was about to replace: the file is
// still read (it is whole, each file is written atomically), but it may belong to another run
// than the files beside it. Files no marker lists (written by the Python module, by users, by
// older versions) are read silently.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace proheart {

/// One file of a committed set, as its marker lists it.
struct OutputSetEntry {
  std::string name;         ///< path relative to the folder, '/'-separated ("heart.h5", "surfaces/epi_000.vtp")
  std::uintmax_t bytes = 0;
  std::string xxh64;        ///< 16 hex digits, as `xxhsum -H64` prints them
};

class OutputSet {
 public:
  static constexpr const char* kDefaultMarker = ".proheart-complete";

  /// Creates `dir` (create_output_folder: also finishes or removes what killed runs left) and
  /// the staging folder in it. `marker`: the file name (in `dir`) of the set's marker.
  explicit OutputSet(std::filesystem::path dir, std::string marker = kDefaultMarker);
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  const std::filesystem::path& staging() const { return staging_; }
  const std::string& marker() const { return marker_; }
  /// Where the output `name` (relative, may hold subfolders: "surfaces/epi_000.vtp") is written
  /// before the commit; its folder in the staging folder is created. The marker may be staged
  /// too (a JSON object: the listing is added to it). InputError for an absolute name or "..".
  std::filesystem::path staged(const std::filesystem::path& name);
  /// The final path of `name` in the output folder (for messages).
  std::filesystem::path final_path(const std::filesystem::path& name) const { return dir_ / name; }
  /// Lists, journals and renames the staged files into place, the marker last (see the top of
  /// this file). Throws InputError if a staged marker is not a JSON object or a rename fails.
  void commit();
  bool committed() const { return committed_; }
  /// The files of the committed set (not the marker), sorted by name.
  const std::vector<OutputSetEntry>& files() const { return files_; }

 private:
  std::filesystem::path dir_, staging_;
  std::string marker_;
  bool committed_ = false, journaled_ = false;
  std::vector<OutputSetEntry> files_;
};

enum class OutputSetState {
  none,        ///< no marker and no commit in progress: not written as a set
  complete,    ///< every marker's files are there with their listed size and hash
  incomplete,  ///< a listed file is missing or differs, or a commit was interrupted
};

struct OutputSetCheck {
  OutputSetState state = OutputSetState::none;
  std::vector<std::string> markers;   ///< the markers found (file names in the folder)
  std::vector<std::string> problems;  ///< one sentence each, naming the file
};

/// The sets of folder `dir` (its top-level markers and staging folders), checked file by file.
/// Reads and hashes every listed file; changes nothing.
OutputSetCheck check_output_set(const std::filesystem::path& dir);

/// What a reader of `file` should know about it (empty: no marker in its folder lists it, or
/// one lists it with its size and hash, and no interrupted commit in the folder names it).
std::vector<std::string> output_set_problems(const std::filesystem::path& file);
/// output_set_problems(file), each logged as a warning. Never throws.
void warn_if_not_in_its_set(const std::filesystem::path& file);

/// The process id in a staging folder's name (".staging-PID-N"), or -1.
long output_staging_pid(const std::string& name);
/// A staging folder of a process that is gone: finishes its commit from its journal if it has
/// one, else removes it. Returns true if it did either.
bool finish_or_remove_stale_staging(const std::filesystem::path& staging);

/// XXH64 (seed 0) of a file's bytes, as 16 hex digits (what `xxhsum -H64 FILE` prints).
std::string xxh64_file(const std::filesystem::path& file);
std::uint64_t xxh64(const void* data, std::size_t size, std::uint64_t seed = 0);

}  // namespace proheart
