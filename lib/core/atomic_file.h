#pragma once
// Outputs are written to a temporary name beside the target and renamed into place only when
// complete, so a failed run never leaves a half-written file, and a tool never overwrites one
// of its inputs.

#include <filesystem>
#include <string>
#include <vector>

namespace proheart {

/// A file being written: write to `temp_path()`, then `commit()` renames it to `path()`.
/// If destroyed without commit (an exception), the temporary file is removed.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& path() const { return target_; }
  const std::filesystem::path& temp_path() const { return temp_; }
  void commit();

 private:
  std::filesystem::path target_, temp_;
  bool committed_ = false;
};

/// Writes `text` to `path` atomically (AtomicFile), the write checked: InputError (file `path`,
/// field "output") when it fails (disk full).
void write_text_file(const std::filesystem::path& path, const std::string& text);

/// Whether process `pid` no longer exists (kill(pid, 0) fails with ESRCH): its temporaries are
/// stale. False for a running process or one we may not signal.
bool process_gone(long pid);

/// Throws InputError (field "output") if `output` names the same file as any of `inputs`.
/// A heart model or time series is a pair X.h5 + X.xdmf (writing either writes both, and
/// readers given X.xdmf read X.h5), so X.h5, X.xdmf and X.xmf count as the same file here.
void require_not_an_input(const std::filesystem::path& output,
                          const std::vector<std::filesystem::path>& inputs);

/// The HDF5 file a path names: X.xdmf or X.xmf -> X.h5, anything else unchanged.
std::filesystem::path hdf5_path_for(const std::filesystem::path& p);

/// Creates the output folder `dir` and its parents (no-op if it exists). InputError (field
/// "output", naming the path) if it or a parent is a regular file, or it cannot be created.
/// Removes the stale temporaries in it (remove_stale_temporaries).
void create_output_folder(const std::filesystem::path& dir);

/// The process id in an AtomicFile temporary's name (".NAME.tmpPID-N.ext"), or -1 if `name` is
/// not one.
long atomic_temp_pid(const std::string& name);

/// Removes the AtomicFile temporaries in `dir` (not below it) whose writing process is gone
/// (kill(pid, 0) fails with ESRCH): what a killed run left. A temporary of a running process
/// (or of a process that reuses a dead one's id) is left alone. A dead process's OutputSet
/// staging folder (".staging-PID-N/") is removed, or its commit finished when it was journaled
/// (core/output_set.h). Returns how many temporaries and staging folders were dealt with.
int remove_stale_temporaries(const std::filesystem::path& dir);

/// The checks of create_output_folder without creating anything, for tools to fail before
/// their work rather than after it.
void check_output_folder(const std::filesystem::path& dir);

/// Lower-case extension with a trailing ".gz" kept: "a/b.nii.gz" -> ".nii.gz", "x.VTU" -> ".vtu".
std::string file_extension(const std::filesystem::path& p);

}  // namespace proheart
