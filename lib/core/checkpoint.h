#pragma once
// Checkpoints of long runs: a run that is killed (a queue's time limit, a reboot, SIGKILL) goes
// on from its last checkpoint with --resume and ends with the same outputs as a run that was
// never stopped.
//
// Each stepper that can be checkpointed (the monodomain, the heartbeat, the segmentation) has a
// plain State struct with everything its loop needs to go on (fields, integrator history,
// counters, what it has recorded so far), and functions that write it into a group of an HDF5
// file and read it back. A run takes a Checkpointing<State>: it calls `save` with its state every
// `interval_ms` of simulated time (at the end of a step), and starts from `resume` instead of its
// initial condition when one is given.
//
// The file (CheckpointFile) is written atomically: to a temporary name beside it, then renamed
// over the previous checkpoint (core/atomic_file.h), so a kill during a write leaves the
// previous checkpoint whole. It carries the inputs it belongs to (a JSON of the model's content
// fingerprint, the scene or parameters, the options that change the result): resuming with
// other inputs is an InputError naming the checkpoint file and the first input that differs.
// Layout:
//   /  attributes format "proheart-checkpoint", format_version 1, kind (the tool and run),
//      inputs (JSON string), info (JSON string: time_ms, interval_ms, ...), proheart_version
//   /<group>/...  the states, as their writers lay them out

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/hdf5.h"

namespace proheart {

/// How a run checkpoints itself (see the file comment). `interval_ms` is simulated time (ms):
/// a state is saved at the end of the first step at least interval_ms after the previous save.
template <class State>
struct Checkpointing {
  double interval_ms = 0;                    ///< 0: no checkpoints
  std::function<void(const State&)> save;    ///< receives the state to save
  const State* resume = nullptr;             ///< start from this state (it came from `save`)
  bool enabled() const { return interval_ms > 0 && save; }
};

/// 64-bit FNV-1a of a byte stream, for content fingerprints (not a cryptographic hash).
class Fingerprint {
 public:
  Fingerprint& add(const void* data, std::size_t bytes);
  template <class T>
  Fingerprint& add(const std::vector<T>& v) {
    add_size(v.size());
    return add(v.data(), v.size() * sizeof(T));
  }
  template <class Derived>
  Fingerprint& add(const Eigen::DenseBase<Derived>& m) {
    const Eigen::Matrix<typename Derived::Scalar, Eigen::Dynamic, Eigen::Dynamic> c = m;
    add_size(static_cast<std::size_t>(c.rows()));
    add_size(static_cast<std::size_t>(c.cols()));
    return add(c.data(), static_cast<std::size_t>(c.size()) * sizeof(typename Derived::Scalar));
  }
  Fingerprint& add(const std::string& s) {
    add_size(s.size());
    return add(s.data(), s.size());
  }
  /// 16 hex digits.
  std::string hex() const;

 private:
  void add_size(std::size_t n) { add(&n, sizeof n); }
  std::uint64_t h_ = 1469598103934665603ull;
};

/// Fingerprint of a file's bytes; InputError naming the file if it cannot be read.
std::string file_fingerprint(const std::filesystem::path& path);

/// The first key path where `a` and `b` differ ("scene.mechanics.dt_ms", "scene.stimuli[1]"),
/// relative to `prefix`; empty if they are equal.
std::string json_first_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& prefix = "");

/// The checkpoint file of a run.
class CheckpointFile {
 public:
  /// `kind`: what wrote it ("simulate-heart", "segment-sequence"); `inputs`: what it belongs to.
  CheckpointFile(std::filesystem::path path, std::string kind, nlohmann::json inputs);
  const std::filesystem::path& path() const { return path_; }
  bool exists() const;
  /// Writes the checkpoint atomically: `body` fills the file's groups; `info` is stored beside
  /// (time_ms, interval_ms, ...). The previous checkpoint is replaced only once this one is whole.
  void write(const std::function<void(h5::File&)>& body, const nlohmann::json& info) const;
  /// Reads the checkpoint: checks its format, its kind and its inputs against this run's
  /// (InputError naming the file and "inputs.<first key that differs>"), then calls `read`
  /// (which reads the states out of the file). libhdf5 is contained as for every reader
  /// (h5::check_in_child): `read` runs first in a checking child, then here. Returns the info.
  /// InputError if there is no checkpoint.
  nlohmann::json read(const std::function<void(const h5::File&)>& read) const;
  /// Removes the checkpoint (at the end of a run whose outputs are complete).
  void remove() const;

 private:
  std::filesystem::path path_;
  std::string kind_;
  nlohmann::json inputs_;
};

// ---- helpers for the states' writers and readers ---------------------------------------------
namespace ckpt {
void write(h5::File& f, const std::string& path, const Eigen::VectorXd& v);
void write(h5::File& f, const std::string& path, const std::vector<double>& v);
void write(h5::File& f, const std::string& path, const std::vector<int>& v);
void write(h5::File& f, const std::string& path, const std::vector<float>& v);
/// A vector of `n` values (n < 0: any length); InputError naming the file and dataset otherwise.
Eigen::VectorXd read_eigen(const h5::File& f, const std::string& path, Eigen::Index n = -1);
std::vector<double> read_doubles(const h5::File& f, const std::string& path, long n = -1);
std::vector<int> read_ints(const h5::File& f, const std::string& path, long n = -1);
std::vector<float> read_floats(const h5::File& f, const std::string& path, long n = -1);
}  // namespace ckpt

}  // namespace proheart
