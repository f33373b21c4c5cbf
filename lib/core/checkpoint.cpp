#include "core/checkpoint.h"

#include <cstdio>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {
constexpr const char* kFormat = "proheart-checkpoint";
constexpr int kVersion = 1;
}  // namespace

Fingerprint& Fingerprint::add(const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    h_ ^= p[i];
    h_ *= 1099511628211ull;
  }
  return *this;
}

std::string Fingerprint::hex() const {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h_));
  return buf;
}

std::string file_fingerprint(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  PROHEART_REQUIRE(in, path.string(), "", "cannot read the file");
  Fingerprint fp;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    fp.add(buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  return fp.hex();
}

std::string json_first_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& prefix) {
  if (a == b) return "";
  if (a.is_object() && b.is_object()) {
    for (const auto& [k, v] : a.items()) {
      const std::string p = prefix.empty() ? k : prefix + "." + k;
      if (!b.contains(k)) return p;
      const std::string d = json_first_difference(v, b.at(k), p);
      if (!d.empty()) return d;
    }
    for (const auto& [k, v] : b.items())
      if (!a.contains(k)) return prefix.empty() ? k : prefix + "." + k;
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string d = json_first_difference(a[i], b[i], prefix + "[" + std::to_string(i) + "]");
      if (!d.empty()) return d;
    }
  }
  return prefix.empty() ? std::string("(the whole value)") : prefix;
}

CheckpointFile::CheckpointFile(fs::path path, std::string kind, nlohmann::json inputs)
    : path_(std::move(path)), kind_(std::move(kind)), inputs_(std::move(inputs)) {}

bool CheckpointFile::exists() const {
  std::error_code ec;
  return fs::is_regular_file(path_, ec);
}

void CheckpointFile::write(const std::function<void(h5::File&)>& body, const nlohmann::json& info) const {
  AtomicFile out(path_);
  {
    h5::File f = h5::File::create(out.temp_path(), path_);
    f.write_attribute("/", "format", std::string(kFormat));
    f.write_attribute("/", "format_version", kVersion);
    f.write_attribute("/", "kind", kind_);
    f.write_attribute("/", "inputs", inputs_.dump());
    f.write_attribute("/", "info", info.dump());
    f.write_attribute("/", "proheart_version", version());
    body(f);
    f.close();
  }
  out.commit();
  PROHEART_DEBUG("checkpoint: wrote " << path_.string() << " (" << info.dump() << ")");
}

nlohmann::json CheckpointFile::read(const std::function<void(const h5::File&)>& read) const {
  const std::string file = path_.string();
  PROHEART_REQUIRE(exists(), file, "",
                   "no checkpoint to resume from (the run finished, or wrote none: it needs --checkpoint-interval-ms); "
                   "run without --resume to start from the beginning");
  nlohmann::json info;
  auto body = [&] {
    const h5::File f = h5::File::open(path_);
    PROHEART_REQUIRE(f.has_attribute("/", "format") && f.read_string_attribute("/", "format") == kFormat, file,
                     "/@format", "not a proheart checkpoint (expected format \"" << kFormat << "\")");
    const std::int64_t ver = f.read_int_attribute("/", "format_version");
    PROHEART_REQUIRE(ver == kVersion, file, "/@format_version", "version " << ver << " is not supported");
    const std::string kind = f.read_string_attribute("/", "kind");
    PROHEART_REQUIRE(kind == kind_, file, "/@kind", "the checkpoint was written by " << kind << ", not " << kind_);
    nlohmann::json stored, inf;
    try {
      stored = nlohmann::json::parse(f.read_string_attribute("/", "inputs"));
      inf = nlohmann::json::parse(f.read_string_attribute("/", "info"));
    } catch (const nlohmann::json::exception& e) {
      throw InputError(file, "/@inputs", std::string("invalid JSON: ") + e.what());
    }
    const std::string diff = json_first_difference(stored, inputs_);
    if (!diff.empty()) {
      auto at = [&](const nlohmann::json& j) {
        const nlohmann::json::json_pointer ptr = [&] {
          std::string p = "/";
          for (char c : diff) p += c == '.' ? '/' : c;
          // "[i]" -> "/i"
          std::string q;
          for (char c : p) {
            if (c == '[') q += '/';
            else if (c != ']') q += c;
          }
          return nlohmann::json::json_pointer(q);
        }();
        try {
          return j.contains(ptr) ? j.at(ptr).dump() : std::string("(absent)");
        } catch (const nlohmann::json::exception&) {
          return std::string("(absent)");
        }
      };
      std::string a = at(stored), b = at(inputs_);
      if (a.size() > 200) a = a.substr(0, 200) + "...";
      if (b.size() > 200) b = b.substr(0, 200) + "...";
      throw InputError(file, "inputs." + diff,
                       "the checkpoint belongs to other inputs: it has " + a + ", this run has " + b +
                           "; resume with the same model and scene/parameters, or run without --resume");
    }
    read(f);
    info = inf;
  };
  h5::check_in_child(path_, body);
  body();
  return info;
}

void CheckpointFile::remove() const {
  std::error_code ec;
  fs::remove(path_, ec);
}

namespace ckpt {
namespace {
template <class T>
void write_any(h5::File& f, const std::string& path, const T* data, std::size_t n) {
  static const T zero{};
  f.write(path, n ? data : &zero, {static_cast<std::uint64_t>(n)});
}
template <class T>
std::vector<T> read_any(const h5::File& f, const std::string& path, long n) {
  const h5::DatasetInfo inf = f.info(path);
  PROHEART_REQUIRE(inf.dims.size() == 1, f.name(), path, "expected a 1-D dataset");
  PROHEART_REQUIRE(n < 0 || inf.dims[0] == static_cast<std::uint64_t>(n), f.name(), path,
                   "expected " << n << " values, got " << inf.dims[0]);
  if (inf.dims[0] == 0) return {};
  return f.read_vector<T>(path);
}
}  // namespace

void write(h5::File& f, const std::string& path, const Eigen::VectorXd& v) {
  write_any(f, path, v.data(), static_cast<std::size_t>(v.size()));
}
void write(h5::File& f, const std::string& path, const std::vector<double>& v) { write_any(f, path, v.data(), v.size()); }
void write(h5::File& f, const std::string& path, const std::vector<float>& v) { write_any(f, path, v.data(), v.size()); }
void write(h5::File& f, const std::string& path, const std::vector<int>& v) {
  std::vector<std::int32_t> w(v.begin(), v.end());
  write_any(f, path, w.data(), w.size());
}
Eigen::VectorXd read_eigen(const h5::File& f, const std::string& path, Eigen::Index n) {
  const std::vector<double> v = read_any<double>(f, path, static_cast<long>(n));
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}
std::vector<double> read_doubles(const h5::File& f, const std::string& path, long n) {
  return read_any<double>(f, path, n);
}
std::vector<float> read_floats(const h5::File& f, const std::string& path, long n) {
  return read_any<float>(f, path, n);
}
std::vector<int> read_ints(const h5::File& f, const std::string& path, long n) {
  const std::vector<std::int32_t> v = read_any<std::int32_t>(f, path, n);
  return {v.begin(), v.end()};
}
}  // namespace ckpt

}  // namespace proheart
