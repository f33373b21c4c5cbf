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

/// Throws InputError (field "output") if `output` names the same file as any of `inputs`.
void require_not_an_input(const std::filesystem::path& output,
                          const std::vector<std::filesystem::path>& inputs);

/// Lower-case extension with a trailing ".gz" kept: "a/b.nii.gz" -> ".nii.gz", "x.VTU" -> ".vtu".
std::string file_extension(const std::filesystem::path& p);

}  // namespace proheart
