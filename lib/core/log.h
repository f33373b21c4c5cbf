#pragma once
// Logging and progress on stderr. No global configuration beyond the verbosity level.

#include <chrono>
#include <cstddef>
#include <sstream>
#include <string>
#include <string_view>

namespace proheart {

enum class LogLevel { debug = 0, info = 1, warn = 2, error = 3, quiet = 4 };

/// Messages below this level are dropped (default: info). Thread-safe.
void set_log_level(LogLevel level);
LogLevel log_level();

/// Writes one line "proheart: <level>: <message>" to stderr if `level` is enabled.
void log_message(LogLevel level, std::string_view message);

}  // namespace proheart

#define PROHEART_LOG_(level, msg)                               \
  do {                                                          \
    if (static_cast<int>(level) >= static_cast<int>(::proheart::log_level())) { \
      std::ostringstream proheart_log_os_;                      \
      proheart_log_os_ << msg;                                  \
      ::proheart::log_message(level, proheart_log_os_.str());   \
    }                                                           \
  } while (0)
#define PROHEART_DEBUG(msg) PROHEART_LOG_(::proheart::LogLevel::debug, msg)
#define PROHEART_INFO(msg) PROHEART_LOG_(::proheart::LogLevel::info, msg)
#define PROHEART_WARN(msg) PROHEART_LOG_(::proheart::LogLevel::warn, msg)

namespace proheart {

/// A progress line for a long stage: "label: 42% (4200/10000)" rewritten in place on a
/// terminal, or printed every 10% otherwise. Silent when the log level is above info.
class Progress {
 public:
  Progress(std::string label, std::size_t total);
  ~Progress();
  void update(std::size_t done);
  void finish();

 private:
  std::string label_;
  std::size_t total_;
  int last_percent_ = -1;
  bool tty_ = false;
  bool finished_ = false;
};

/// Wall-clock stopwatch (ms).
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  void reset() { start_ = std::chrono::steady_clock::now(); }
  double elapsed_ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

/// The proheart version string (from CMake's project version).
std::string version();

}  // namespace proheart
