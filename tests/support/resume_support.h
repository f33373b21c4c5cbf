#pragma once
// Helpers of the kill-and-resume tests: start a tool as a child process, SIGKILL it once a file
// (its first checkpoint) appears, and compare two HDF5 files dataset by dataset with an
// independent reader (h5py).

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "test_support.h"

namespace proheart::test {

/// What happened to a child that was to be killed.
struct KillResult {
  bool killed = false;     ///< SIGKILLed after `file` appeared
  int exit_status = -1;    ///< when it ended on its own first (a run too fast to kill), else -1
  std::string log;         ///< its stdout and stderr
};

/// Starts tools_dir()/tool with `args`, waits (polling every 2 ms, at most `timeout_s`) for
/// `file` to exist, then `delay_s` more, then sends SIGKILL and reaps the child.
inline KillResult run_tool_and_kill_when(const std::string& tool, const std::vector<std::string>& args,
                                         const std::filesystem::path& file, double timeout_s = 120,
                                         double delay_s = 0) {
  namespace fs = std::filesystem;
  KillResult r;
  const fs::path log = file.parent_path().parent_path() / (tool + "-killed.log");
  const std::string exe = (tools_dir() / tool).string();
  std::vector<std::string> argv_s{exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    std::vector<char*> argv;
    for (auto& s : argv_s) argv.push_back(s.data());
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  for (;;) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {  // ended before the file appeared, or right after
      r.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      break;
    }
    std::error_code ec;
    if (fs::exists(file, ec)) {
      if (delay_s > 0) {
        const auto t1 = std::chrono::steady_clock::now();
        bool ended = false;
        while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count() < delay_s)
          if (::waitpid(pid, &status, WNOHANG) == pid) {
            ended = true;
            break;
          } else {
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
          }
        if (ended) {
          r.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
          break;
        }
      }
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      r.killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
      if (!r.killed) r.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      break;
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.log = ss.str();
  return r;
}

/// Compares every dataset of two HDF5 files (h5py, numpy.array_equal: bit for bit, NaN never
/// equal) except those whose path contains one of `skip`. Returns "identical N" or the
/// differences, one per line ("DIFF path max|a-b|", "ONLY path").
inline std::string compare_h5(const std::filesystem::path& a, const std::filesystem::path& b,
                              const std::vector<std::string>& skip = {}) {
  std::string skips = "[";
  for (const auto& s : skip) skips += "'" + s + "',";
  skips += "]";
  const auto r = run_python("import h5py, numpy as np\nskip = " + skips + "\na = h5py.File('" + a.string() +
                            "', 'r')\nb = h5py.File('" + b.string() + "', 'r')\n" + R"(
def paths(f):
    out = []
    f.visititems(lambda n, o: out.append(n) if isinstance(o, h5py.Dataset) else None)
    return set(p for p in out if not any(s in p for s in skip))
pa, pb = paths(a), paths(b)
bad = ['ONLY ' + p for p in sorted(pa ^ pb)]
for p in sorted(pa & pb):
    x, y = a[p][()], b[p][()]
    if x.shape != y.shape or not np.array_equal(x, y):
        d = float(np.max(np.abs(x - y))) if x.shape == y.shape and x.dtype.kind in 'fi' else -1
        bad.append('DIFF %s %g' % (p, d))
print('\n'.join(bad) if bad else 'identical %d' % len(pa))
)");
  return r.status == 0 ? r.output : "python failed: " + r.output;
}

/// A coarse phantom heart for the resume tests (the 3 mm ED labels meshed at cell size 7: 3,220
/// nodes, 8,944 tets, the mesh a heartbeat runs on in ~5 s), made once per build tree.
inline std::filesystem::path resume_heart() {
  const auto dir = shared_case("resume-heart-v1", {"make-phantom", "mesh-from-image"}, [](const std::filesystem::path& d) {
    const auto r = mesh_phantom_ed(d, "3 3 3", "--cell-size 7 --facet-size 6 --facet-distance 1 --decimate-faces 3000");
    EXPECT_EQ(r.status, 0) << r.output;
  });
  return dir / "m" / "heart.h5";
}

/// A coarser heart (cell size 9: 1,703 nodes) and a 6-frame MRI-like phantom cine (2 x 2 x 8 mm,
/// SNR 25) for the segmentation's resume test, made once per build tree.
struct ResumeSequenceCase {
  std::filesystem::path model, sequence;
};
inline ResumeSequenceCase resume_sequence_case() {
  const auto dir = shared_case("resume-sequence-v1", {"make-phantom", "mesh-from-image"}, [](const std::filesystem::path& d) {
    const auto r = mesh_phantom_ed(d, "3 3 3", "--cell-size 9 --facet-size 8 --facet-distance 1.5 --decimate-faces 2000");
    EXPECT_EQ(r.status, 0) << r.output;
    const auto c = run_tool("make-phantom", "--out '" + (d / "cine").string() +
                                                "' --modality mri --spacing 2 2 8 --frames 6 --snr 25 --seed 3 --no-surfaces -q");
    EXPECT_EQ(c.status, 0) << c.output;
  });
  return {dir / "m" / "heart.h5", dir / "cine" / "image.nii.gz"};
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace proheart::test
