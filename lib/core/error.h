#pragma once
// Errors. A library that tools link throws, never aborts.
//
// InputError is the one exception type for user-facing mistakes (bad files, bad fields,
// impossible parameters): it names the file and the field, and tools map it to exit status 2.
// Anything else that escapes is an internal error (exit status 1).

#include <sstream>
#include <stdexcept>
#include <string>

namespace proheart {

class InputError : public std::runtime_error {
 public:
  /// `file`: the path (or scene/parameter source) at fault, may be empty; `field`: the header
  /// field, dataset, key or option at fault, may be empty; `what`: what was wrong and what was
  /// expected.
  InputError(std::string file, std::string field, const std::string& what)
      : std::runtime_error(compose(file, field, what)),
        file_(std::move(file)),
        field_(std::move(field)) {}

  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }

 private:
  static std::string compose(const std::string& file, const std::string& field,
                             const std::string& what) {
    std::string s;
    if (!file.empty()) s += file + ": ";
    if (!field.empty()) s += field + ": ";
    return s + what;
  }
  std::string file_, field_;
};

/// Numerical failure of an integrator or solver (NaN, blow-up, inverted elements) that the user
/// can act on (smaller step, other parameters). Tools map it to exit status 3.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
[[noreturn]] inline void throw_input(const std::string& file, const std::string& field,
                                     const std::string& msg) {
  throw InputError(file, field, msg);
}
}  // namespace detail

}  // namespace proheart

/// Always-on check of a user-facing condition: PROHEART_REQUIRE(n > 0, file, "dim[1]", "must be > 0, got " << n);
#define PROHEART_REQUIRE(cond, file, field, msg)                                        \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::ostringstream proheart_require_os_;                                          \
      proheart_require_os_ << msg;                                                      \
      ::proheart::detail::throw_input((file), (field), proheart_require_os_.str());    \
    }                                                                                   \
  } while (0)

/// Internal invariant (a bug if it fails): throws std::logic_error with the location.
#define PROHEART_ASSERT(cond, msg)                                                          \
  do {                                                                                      \
    if (!(cond)) {                                                                          \
      std::ostringstream proheart_assert_os_;                                               \
      proheart_assert_os_ << __FILE__ << ":" << __LINE__ << ": internal error: " << msg;   \
      throw std::logic_error(proheart_assert_os_.str());                                    \
    }                                                                                       \
  } while (0)
