#include "core/log.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <iostream>
#include <mutex>

namespace proheart {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::info)};
std::mutex g_mutex;

const char* level_name(LogLevel l) {
  switch (l) {
    case LogLevel::debug: return "debug";
    case LogLevel::info: return "info";
    case LogLevel::warn: return "warning";
    case LogLevel::error: return "error";
    default: return "";
  }
}
}  // namespace

void set_log_level(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel log_level() { return static_cast<LogLevel>(g_level.load()); }

void log_message(LogLevel level, std::string_view message) {
  if (static_cast<int>(level) < g_level.load()) return;
  std::lock_guard lock(g_mutex);
  std::cerr << "proheart: " << level_name(level) << ": " << message << '\n';
}

Progress::Progress(std::string label, std::size_t total)
    : label_(std::move(label)), total_(total == 0 ? 1 : total), tty_(isatty(STDERR_FILENO) != 0) {}

Progress::~Progress() { finish(); }

void Progress::update(std::size_t done) {
  if (finished_ || log_level() > LogLevel::info) return;
  const int percent = static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(total_));
  if (percent == last_percent_) return;
  if (!tty_ && percent / 10 == last_percent_ / 10 && last_percent_ >= 0) return;
  last_percent_ = percent;
  std::lock_guard lock(g_mutex);
  std::fprintf(stderr, tty_ ? "\r%s: %3d%% (%zu/%zu)" : "%s: %3d%% (%zu/%zu)\n", label_.c_str(),
               percent, done, total_);
  std::fflush(stderr);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (tty_ && last_percent_ >= 0 && log_level() <= LogLevel::info) std::fputc('\n', stderr);
}

std::string version() { return PROHEART_VERSION; }

}  // namespace proheart
