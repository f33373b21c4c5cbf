#include "surface/vtk_xml.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/atomic_file.h"
#include "core/bounds.h"
#include "core/error.h"
#include "core/text.h"
#include "core/log.h"

namespace proheart {
namespace fs = std::filesystem;
static_assert(std::endian::native == std::endian::little, "the VTK writer assumes a little-endian host");

namespace {

// ---- a minimal XML reader, enough for VTK files --------------------------------------------
//
// VTK files are plain XML except for raw appended data, which follows an "_" inside
// <AppendedData encoding="raw"> and may contain any byte: parsing stops there.

struct XmlNode {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attrs;
  std::string text;
  std::vector<XmlNode> kids;

  const std::string* attr(const std::string& key) const {
    for (const auto& [k, v] : attrs)
      if (k == key) return &v;
    return nullptr;
  }
  const XmlNode* kid(const std::string& n) const {
    for (const auto& k : kids)
      if (k.name == n) return &k;
    return nullptr;
  }
};

class XmlParser {
 public:
  XmlParser(const std::string& s, const std::string& file) : s_(s), file_(file) {}

  XmlNode parse_document() {
    skip_misc();
    if (p_ >= s_.size() || s_[p_] != '<') fail("expected the root element");
    XmlNode root = parse_element();
    return root;
  }
  std::size_t appended_raw_start = std::string::npos;  // first byte after '_'
  std::string appended_base64;                          // the text after '_'
  bool has_appended = false;

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(file_, "XML", "malformed at byte " + std::to_string(p_) + ": " + what);
  }
  bool starts(const char* lit) const { return s_.compare(p_, std::strlen(lit), lit) == 0; }
  void skip_ws() {
    while (p_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[p_]))) ++p_;
  }
  void skip_past(const char* lit) {
    const std::size_t q = s_.find(lit, p_);
    if (q == std::string::npos) fail(std::string("unterminated, expected '") + lit + "'");
    p_ = q + std::strlen(lit);
  }
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (starts("<?")) skip_past("?>");
      else if (starts("<!--")) skip_past("-->");
      else if (starts("<!")) skip_past(">");
      else return;
    }
  }
  static bool name_char(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':' || c == '-' || c == '.';
  }
  std::string parse_name() {
    const std::size_t b = p_;
    while (p_ < s_.size() && name_char(s_[p_])) ++p_;
    if (p_ == b) fail("expected a name");
    return s_.substr(b, p_ - b);
  }
  std::string unescape(const std::string& v) const {
    if (v.find('&') == std::string::npos) return v;
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] != '&') {
        out += v[i];
        continue;
      }
      const std::size_t semi = v.find(';', i);
      if (semi == std::string::npos) fail("bad entity in '" + v + "'");
      const std::string ent = v.substr(i + 1, semi - i - 1);
      if (ent == "amp") out += '&';
      else if (ent == "lt") out += '<';
      else if (ent == "gt") out += '>';
      else if (ent == "quot") out += '"';
      else if (ent == "apos") out += '\'';
      else if (!ent.empty() && ent[0] == '#') {
        const long code = ent.size() > 1 && (ent[1] == 'x' || ent[1] == 'X') ? std::strtol(ent.c_str() + 2, nullptr, 16)
                                                                              : std::strtol(ent.c_str() + 1, nullptr, 10);
        if (code < 0x80) out += static_cast<char>(code);
        else if (code < 0x800) {
          out += static_cast<char>(0xC0 | (code >> 6));
          out += static_cast<char>(0x80 | (code & 0x3F));
        } else {
          out += static_cast<char>(0xE0 | (code >> 12));
          out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
          out += static_cast<char>(0x80 | (code & 0x3F));
        }
      } else {
        fail("unknown entity &" + ent + ";");
      }
      i = semi;
    }
    return out;
  }

  XmlNode parse_element() {
    struct Depth {
      int& d;
      explicit Depth(int& x) : d(++x) {}
      ~Depth() { --d; }
    } depth(depth_);
    if (depth_ > 64) fail("elements nested deeper than 64 levels");
    XmlNode n;
    ++p_;  // '<'
    n.name = parse_name();
    for (;;) {
      skip_ws();
      if (p_ >= s_.size()) fail("unterminated start tag <" + n.name);
      if (s_[p_] == '/') {
        if (!starts("/>")) fail("expected '/>'");
        p_ += 2;
        return n;
      }
      if (s_[p_] == '>') {
        ++p_;
        break;
      }
      std::string key = parse_name();
      skip_ws();
      if (p_ >= s_.size() || s_[p_] != '=') fail("expected '=' after attribute " + key);
      ++p_;
      skip_ws();
      if (p_ >= s_.size() || (s_[p_] != '"' && s_[p_] != '\'')) fail("expected a quoted value for " + key);
      const char q = s_[p_++];
      const std::size_t e = s_.find(q, p_);
      if (e == std::string::npos) fail("unterminated attribute value");
      n.attrs.emplace_back(std::move(key), unescape(s_.substr(p_, e - p_)));
      p_ = e + 1;
    }
    if (n.name == "AppendedData") {
      has_appended = true;
      const std::string* enc = n.attr("encoding");
      const std::size_t u = s_.find('_', p_);
      if (u == std::string::npos) fail("AppendedData without the '_' marker");
      if (enc && *enc == "raw") {
        appended_raw_start = u + 1;
        stop_ = true;  // binary from here on
        return n;
      }
      const std::size_t e = s_.find('<', u);
      if (e == std::string::npos) fail("unterminated AppendedData");
      appended_base64 = s_.substr(u + 1, e - u - 1);
      p_ = e;
    }
    // content
    for (;;) {
      if (stop_) return n;
      if (p_ >= s_.size()) fail("unterminated element <" + n.name + ">");
      if (starts("</")) {
        p_ += 2;
        const std::string close = parse_name();
        if (close != n.name) fail("</" + close + "> closes <" + n.name + ">");
        skip_ws();
        if (p_ >= s_.size() || s_[p_] != '>') fail("expected '>'");
        ++p_;
        return n;
      }
      if (starts("<!--")) {
        skip_past("-->");
      } else if (starts("<![CDATA[")) {
        const std::size_t b = p_ + 9;
        skip_past("]]>");
        n.text.append(s_, b, p_ - 3 - b);
      } else if (starts("<?")) {
        skip_past("?>");
      } else if (s_[p_] == '<') {
        n.kids.push_back(parse_element());
      } else {
        const std::size_t e = s_.find('<', p_);
        if (e == std::string::npos) fail("unterminated element <" + n.name + ">");
        n.text += unescape(s_.substr(p_, e - p_));
        p_ = e;
      }
    }
  }

  const std::string& s_;
  const std::string& file_;
  std::size_t p_ = 0;
  bool stop_ = false;
  int depth_ = 0;
};

// ---- base64 ------------------------------------------------------------------------------

constexpr char kB64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64_encode(const std::string& in) {
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += kB64[(v >> 18) & 63];
    out += kB64[(v >> 12) & 63];
    out += kB64[(v >> 6) & 63];
    out += kB64[v & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += kB64[(v >> 18) & 63];
    out += kB64[(v >> 12) & 63];
    out += i + 1 < in.size() ? kB64[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// A byte source for binary blocks: raw bytes of the file, or a base64 text decoded quartet by
// quartet (so that separately padded header and data streams, as VTK writes for compressed
// arrays, decode the same as one continuous stream).
class ByteSource {
 public:
  ByteSource(const std::string& file, const char* begin, const char* end, bool base64)
      : file_(file), p_(begin), end_(end), base64_(base64) {}

  std::string read(std::size_t n, const std::string& field) {
    if (!base64_) {
      if (static_cast<std::size_t>(end_ - p_) < n)
        throw InputError(file_, field, "truncated: the data ends " + std::to_string(n - (end_ - p_)) +
                                           " bytes early");
      std::string s(p_, p_ + n);
      p_ += n;
      return s;
    }
    while (buf_.size() - pos_ < n) {
      if (!quartet())
        throw InputError(file_, field, "truncated base64 data: " + std::to_string(n - (buf_.size() - pos_)) +
                                           " bytes missing");
    }
    std::string s = buf_.substr(pos_, n);
    pos_ += n;
    if (pos_ > (1u << 20)) {
      buf_.erase(0, pos_);
      pos_ = 0;
    }
    return s;
  }
  /// Upper bound of the bytes still available (to refuse absurd sizes before allocating).
  std::size_t available() const {
    const std::size_t rest = static_cast<std::size_t>(end_ - p_);
    return (buf_.size() - pos_) + (base64_ ? rest / 4 * 3 + 3 : rest);
  }

 private:
  static int val(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  }
  bool quartet() {
    char q[4];
    int k = 0;
    while (k < 4 && p_ < end_) {
      const char c = *p_++;
      if (std::isspace(static_cast<unsigned char>(c))) continue;
      if (c != '=' && val(c) < 0) throw InputError(file_, "base64", std::string("invalid base64 character '") + c + "'");
      q[k++] = c;
    }
    if (k == 0) return false;
    if (k < 4) throw InputError(file_, "base64", "truncated base64 data");
    const int a = val(q[0]), b = val(q[1]), c = q[2] == '=' ? 0 : val(q[2]), d = q[3] == '=' ? 0 : val(q[3]);
    if (a < 0 || b < 0) throw InputError(file_, "base64", "misplaced '=' padding");
    const unsigned v = (a << 18) | (b << 12) | (c << 6) | d;
    buf_ += static_cast<char>((v >> 16) & 255);
    if (q[2] != '=') buf_ += static_cast<char>((v >> 8) & 255);
    if (q[3] != '=') buf_ += static_cast<char>(v & 255);
    return true;
  }
  const std::string& file_;
  const char* p_;
  const char* end_;
  bool base64_;
  std::string buf_;
  std::size_t pos_ = 0;
};

// ---- DataArray types ---------------------------------------------------------------------

std::size_t type_size(const std::string& t) {
  if (t == "Int8" || t == "UInt8" || t == "Char") return 1;
  if (t == "Int16" || t == "UInt16") return 2;
  if (t == "Int32" || t == "UInt32" || t == "Float32") return 4;
  if (t == "Int64" || t == "UInt64" || t == "Float64") return 8;
  return 0;
}

template <class T>
T load(const char* p, bool swap) {
  char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

std::vector<double> bytes_to_doubles(const std::string& bytes, const std::string& t, bool swap) {
  const std::size_t sz = type_size(t);
  const std::size_t n = bytes.size() / sz;
  std::vector<double> v(n);
  const char* p = bytes.data();
  for (std::size_t i = 0; i < n; ++i, p += sz) {
    if (t == "Float64") v[i] = load<double>(p, swap);
    else if (t == "Float32") v[i] = load<float>(p, swap);
    else if (t == "Int8" || t == "Char") v[i] = load<std::int8_t>(p, swap);
    else if (t == "UInt8") v[i] = load<std::uint8_t>(p, swap);
    else if (t == "Int16") v[i] = load<std::int16_t>(p, swap);
    else if (t == "UInt16") v[i] = load<std::uint16_t>(p, swap);
    else if (t == "Int32") v[i] = load<std::int32_t>(p, swap);
    else if (t == "UInt32") v[i] = load<std::uint32_t>(p, swap);
    else if (t == "Int64") v[i] = static_cast<double>(load<std::int64_t>(p, swap));
    else v[i] = static_cast<double>(load<std::uint64_t>(p, swap));
  }
  return v;
}

// The file-wide settings of the VTKFile element plus the appended data.
struct VtkFileContext {
  std::string file;
  const std::string* content = nullptr;
  bool swap = false;
  std::size_t header_size = 4;  // UInt32 (the default) or UInt64
  bool zlib = false;
  std::size_t appended_raw_start = std::string::npos;
  const std::string* appended_base64 = nullptr;
};

std::uint64_t read_header_word(ByteSource& src, const VtkFileContext& c, const std::string& field) {
  const std::string b = src.read(c.header_size, field);
  return c.header_size == 8 ? load<std::uint64_t>(b.data(), c.swap) : load<std::uint32_t>(b.data(), c.swap);
}

// One binary block: header then data, uncompressed or zlib. `expected` bytes.
std::string read_block(ByteSource& src, const VtkFileContext& c, const std::string& field, std::size_t expected) {
  if (!c.zlib) {
    const std::uint64_t n = read_header_word(src, c, field);
    if (n != expected)
      throw InputError(c.file, field, "the data block holds " + std::to_string(n) + " bytes, expected " +
                                          std::to_string(expected));
    return src.read(n, field);
  }
  const std::uint64_t nb = read_header_word(src, c, field);
  const std::uint64_t bs = read_header_word(src, c, field);
  const std::uint64_t last = read_header_word(src, c, field);
  // The header is forged if its sizes do not add up exactly (computed without wrapping: a
  // block count and size whose product wraps to `expected` would allocate 2^63-byte blocks),
  // or declares more block sizes than the file has bytes.
  if (nb > src.available() / c.header_size)
    throw InputError(c.file, field, "truncated or forged compressed header: " + std::to_string(nb) +
                                        " blocks declared, the data has room for at most " +
                                        std::to_string(src.available() / c.header_size));
  const unsigned __int128 total128 =
      nb == 0 ? 0 : static_cast<unsigned __int128>(nb - 1) * bs + (last ? last : bs);
  if (total128 != expected || (nb > 0 && last > bs))
    throw InputError(c.file, field, "the compressed block header declares " + std::to_string(nb) + " blocks of " +
                                        std::to_string(bs) + " bytes (last " + std::to_string(last) +
                                        "), expected " + std::to_string(expected) + " bytes in all");
  const std::uint64_t total = expected;
  std::vector<std::uint64_t> csize(nb);
  for (auto& s : csize) {
    s = read_header_word(src, c, field);
    if (s > src.available())
      throw InputError(c.file, field, "a compressed block of " + std::to_string(s) + " bytes is declared, the data holds at most " +
                                          std::to_string(src.available()));
  }
  std::string out;
  out.reserve(total);
  for (std::uint64_t i = 0; i < nb; ++i) {
    const std::string comp = src.read(csize[i], field);
    const std::uint64_t want = (i + 1 < nb || last == 0) ? bs : last;
    std::string block(want, '\0');
    uLongf got = static_cast<uLongf>(want);
    const int rc = uncompress(reinterpret_cast<Bytef*>(block.data()), &got,
                              reinterpret_cast<const Bytef*>(comp.data()), static_cast<uLong>(comp.size()));
    if (rc != Z_OK || got != want)
      throw InputError(c.file, field, "corrupt zlib block " + std::to_string(i) + " (zlib code " + std::to_string(rc) + ")");
    out += block;
  }
  return out;
}

// Reads a DataArray of `tuples` tuples; `ncomp_expected` < 0 accepts any component count.
struct Array {
  int ncomp = 1;
  std::vector<double> v;
};

Array read_array(const XmlNode& a, const VtkFileContext& c, const std::string& field, std::size_t tuples,
                 int ncomp_expected) {
  Array out;
  const std::string* t = a.attr("type");
  if (!t || type_size(*t) == 0)
    throw InputError(c.file, field, "missing or unsupported DataArray type '" + (t ? *t : std::string()) + "'");
  if (const std::string* nc = a.attr("NumberOfComponents")) {
    char* end = nullptr;
    const long k = std::strtol(nc->c_str(), &end, 10);
    if (*end != '\0' || k < 1 || k > 1000) throw InputError(c.file, field, "bad NumberOfComponents '" + *nc + "'");
    out.ncomp = static_cast<int>(k);
  }
  if (ncomp_expected > 0 && out.ncomp != ncomp_expected)
    throw InputError(c.file, field, "expected " + std::to_string(ncomp_expected) + " components, got " +
                                        std::to_string(out.ncomp));
  const std::size_t count = tuples * static_cast<std::size_t>(out.ncomp);
  const std::size_t bytes = count * type_size(*t);
  // Refuse sizes the file cannot hold before allocating (zlib compresses at most ~1032:1).
  const double room = static_cast<double>(c.content->size()) * (c.zlib ? 1100.0 : 1.0) + 64.0;
  if (static_cast<double>(tuples) * out.ncomp > room)
    throw InputError(c.file, field, "claims " + std::to_string(tuples) + " tuples but the file is only " +
                                        std::to_string(c.content->size()) + " bytes");
  const std::string* fmt = a.attr("format");
  const std::string f = fmt ? *fmt : "ascii";
  if (f == "ascii") {
    out.v.reserve(std::min(count, a.text.size() / 2 + 1));
    const char* p = a.text.c_str();
    for (;;) {
      while (*p && std::isspace(static_cast<unsigned char>(*p))) ++p;
      if (!*p) break;
      char* end = nullptr;
      const double x = std::strtod(p, &end);
      if (end == p) throw InputError(c.file, field, "bad number in ascii data near '" + std::string(p, std::min<std::size_t>(20, std::strlen(p))) + "'");
      out.v.push_back(x);
      p = end;
    }
    if (out.v.size() != count)
      throw InputError(c.file, field, "expected " + std::to_string(tuples) + " tuples of " + std::to_string(out.ncomp) +
                                          " components (" + std::to_string(count) + " values), got " +
                                          std::to_string(out.v.size()) + " values");
    return out;
  }
  std::string raw;
  if (f == "binary") {
    ByteSource src(c.file, a.text.data(), a.text.data() + a.text.size(), true);
    raw = read_block(src, c, field, bytes);
  } else if (f == "appended") {
    const std::string* off = a.attr("offset");
    if (!off) throw InputError(c.file, field, "appended DataArray without an offset");
    char* end = nullptr;
    const unsigned long long o = std::strtoull(off->c_str(), &end, 10);
    if (*end != '\0') throw InputError(c.file, field, "bad offset '" + *off + "'");
    if (c.appended_raw_start != std::string::npos) {
      const std::string& s = *c.content;
      if (c.appended_raw_start + o > s.size()) throw InputError(c.file, field, "truncated: offset " + *off + " is past the end of the file");
      ByteSource src(c.file, s.data() + c.appended_raw_start + o, s.data() + s.size(), false);
      raw = read_block(src, c, field, bytes);
    } else if (c.appended_base64) {
      const std::string& s = *c.appended_base64;
      if (o > s.size()) throw InputError(c.file, field, "truncated: offset " + *off + " is past the appended data");
      ByteSource src(c.file, s.data() + o, s.data() + s.size(), true);
      raw = read_block(src, c, field, bytes);
    } else {
      throw InputError(c.file, field, "appended DataArray but the file has no AppendedData");
    }
  } else {
    throw InputError(c.file, field, "unknown DataArray format '" + f + "'");
  }
  out.v = bytes_to_doubles(raw, *t, c.swap);
  for (double x : out.v)
    if (std::isnan(x)) throw InputError(c.file, field, "NaN value");
  return out;
}

std::string read_whole(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open: no such file or not readable");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Parsed VTKFile, its context, and the single Piece.
struct ParsedVtk {
  std::string content;
  VtkFileContext ctx;
  XmlParser parser;
  XmlNode root;
  const XmlNode* piece = nullptr;
  ParsedVtk(const fs::path& path, const std::string& want_type)
      : content(read_whole(path)), parser(content, ctx.file) {
    ctx.file = path.string();
    ctx.content = &content;
    root = parser.parse_document();
    if (root.name != "VTKFile") throw InputError(ctx.file, "VTKFile", "not a VTK XML file (root <" + root.name + ">)");
    const std::string* type = root.attr("type");
    if (!type || *type != want_type)
      throw InputError(ctx.file, "VTKFile/type", "expected " + want_type + ", got '" + (type ? *type : "") + "'");
    if (const std::string* bo = root.attr("byte_order")) ctx.swap = *bo == "BigEndian";
    if (const std::string* ht = root.attr("header_type")) {
      if (*ht == "UInt64") ctx.header_size = 8;
      else if (*ht == "UInt32") ctx.header_size = 4;
      else throw InputError(ctx.file, "VTKFile/header_type", "expected UInt32 or UInt64, got '" + *ht + "'");
    }
    if (const std::string* comp = root.attr("compressor")) {
      if (*comp == "vtkZLibDataCompressor") ctx.zlib = true;
      else if (!comp->empty())
        throw InputError(ctx.file, "VTKFile/compressor", "unsupported compressor '" + *comp + "' (only vtkZLibDataCompressor)");
    }
    ctx.appended_raw_start = parser.appended_raw_start;
    if (parser.has_appended && parser.appended_raw_start == std::string::npos) ctx.appended_base64 = &parser.appended_base64;
    const XmlNode* ds = root.kid(want_type);
    if (!ds) throw InputError(ctx.file, want_type, "missing <" + want_type + "> element");
    int pieces = 0;
    for (const auto& k : ds->kids)
      if (k.name == "Piece") {
        if (!piece) piece = &k;
        ++pieces;
      }
    if (!piece) throw InputError(ctx.file, "Piece", "no Piece");
    if (pieces > 1) throw InputError(ctx.file, "Piece", "files with " + std::to_string(pieces) + " pieces are not supported (expected 1)");
  }
  ParsedVtk(const ParsedVtk&) = delete;

  std::size_t count_attr(const char* name, bool required) const {
    const std::string* v = piece->attr(name);
    if (!v) {
      if (required) throw InputError(ctx.file, std::string("Piece/") + name, "missing");
      return 0;
    }
    char* end = nullptr;
    const long long n = std::strtoll(v->c_str(), &end, 10);
    if (*end != '\0' || n < 0) throw InputError(ctx.file, std::string("Piece/") + name, "expected a count, got '" + *v + "'");
    return static_cast<std::size_t>(n);
  }

  Points read_points(std::size_t n) const {
    if (n == 0) return Points(0, 3);
    const XmlNode* pts = piece->kid("Points");
    if (!pts || !pts->kid("DataArray")) throw InputError(ctx.file, "Points", "missing");
    const Array a = read_array(*pts->kid("DataArray"), ctx, "Points", n, 3);
    Points P(static_cast<Eigen::Index>(n), 3);
    std::copy(a.v.begin(), a.v.end(), P.data());
    require_plausible_points(P, ctx.file, "Points");
    return P;
  }

  const XmlNode* named(const XmlNode* parent, const std::string& name) const {
    if (!parent) return nullptr;
    for (const auto& k : parent->kids)
      if (k.name == "DataArray" && k.attr("Name") && *k.attr("Name") == name) return &k;
    return nullptr;
  }

  FieldMap read_fields(const char* section, std::size_t tuples) const {
    FieldMap out;
    const XmlNode* s = piece->kid(section);
    if (!s) return out;
    for (const auto& k : s->kids) {
      if (k.name != "DataArray") continue;
      const std::string* nm = k.attr("Name");
      const std::string name = nm ? *nm : "unnamed" + std::to_string(out.size());
      const std::string field = std::string(section) + "/" + name;
      const Array a = read_array(k, ctx, field, tuples, -1);
      Eigen::MatrixXd m(static_cast<Eigen::Index>(tuples), a.ncomp);
      for (std::size_t i = 0; i < tuples; ++i)
        for (int j = 0; j < a.ncomp; ++j) m(static_cast<Eigen::Index>(i), j) = a.v[i * a.ncomp + j];
      out[name] = std::move(m);
    }
    return out;
  }

  // connectivity + offsets of a cell section (Cells, Polys, ...): checks offsets and indices.
  void read_cells(const XmlNode* sec, const std::string& secname, std::size_t ncells, std::size_t npoints,
                  std::vector<std::int64_t>& conn, std::vector<std::int64_t>& offs) const {
    conn.clear();
    offs.clear();
    if (ncells == 0) return;
    if (!sec) throw InputError(ctx.file, secname, "missing, expected " + std::to_string(ncells) + " cells");
    const XmlNode* o = named(sec, "offsets");
    const XmlNode* cn = named(sec, "connectivity");
    if (!o) throw InputError(ctx.file, secname + "/offsets", "missing");
    if (!cn) throw InputError(ctx.file, secname + "/connectivity", "missing");
    const Array oa = read_array(*o, ctx, secname + "/offsets", ncells, 1);
    std::int64_t prev = 0;
    offs.resize(ncells);
    for (std::size_t i = 0; i < ncells; ++i) {
      const double x = oa.v[i];
      if (x != std::floor(x) || x <= static_cast<double>(prev) || x > 1e15)
        throw InputError(ctx.file, secname + "/offsets",
                         "offsets must increase (cell " + std::to_string(i) + " has offset " + std::to_string(x) + ")");
      prev = static_cast<std::int64_t>(x);
      offs[i] = prev;
    }
    const Array ca = read_array(*cn, ctx, secname + "/connectivity", static_cast<std::size_t>(prev), 1);
    conn.resize(ca.v.size());
    for (std::size_t i = 0; i < ca.v.size(); ++i) {
      const double x = ca.v[i];
      if (x < 0 || x >= static_cast<double>(npoints) || x != std::floor(x)) {
        std::size_t cell = static_cast<std::size_t>(std::upper_bound(offs.begin(), offs.end(), static_cast<std::int64_t>(i)) - offs.begin());
        throw InputError(ctx.file, secname + "/connectivity",
                         "cell " + std::to_string(cell) + " refers to point " + std::to_string(x) + ", out of range [0, " +
                             std::to_string(npoints) + ")");
      }
      conn[i] = static_cast<std::int64_t>(x);
    }
  }
};

// ---- writing -----------------------------------------------------------------------------

struct OutArray {
  std::string name;
  std::string type;  // Float64, Int32, Int64, UInt8
  int ncomp = 1;
  std::string bytes;
};

template <class T>
std::string to_bytes(const T* v, std::size_t n) {
  return std::string(reinterpret_cast<const char*>(v), n * sizeof(T));
}

OutArray field_array(const std::string& path, const std::string& section, const std::string& name,
                     const Eigen::MatrixXd& m, const VtkWriteOptions& opts) {
  OutArray a;
  a.name = name;
  a.ncomp = static_cast<int>(m.cols());
  PROHEART_REQUIRE(m.cols() >= 1, path, section + "/" + name, "a field needs at least one component");
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = m;
  if (opts.int32_fields.count(name)) {
    std::vector<std::int32_t> v(static_cast<std::size_t>(rm.size()));
    for (Eigen::Index i = 0; i < rm.size(); ++i) {
      const double x = rm.data()[i];
      PROHEART_REQUIRE(x == std::floor(x) && std::abs(x) <= 2147483647.0, path, section + "/" + name,
                       "Int32 field has a non-integer value " << x);
      v[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(x);
    }
    a.type = "Int32";
    a.bytes = to_bytes(v.data(), v.size());
  } else {
    a.type = "Float64";
    a.bytes = to_bytes(rm.data(), static_cast<std::size_t>(rm.size()));
  }
  return a;
}

void append_ascii(std::string& out, const OutArray& a) {
  const std::size_t sz = type_size(a.type);
  const std::size_t n = a.bytes.size() / sz;
  char buf[40];
  for (std::size_t i = 0; i < n; ++i) {
    const char* p = a.bytes.data() + i * sz;
    if (a.type == "Float64") std::snprintf(buf, sizeof buf, "%.17g", load<double>(p, false));
    else if (a.type == "Int32") std::snprintf(buf, sizeof buf, "%d", load<std::int32_t>(p, false));
    else if (a.type == "Int64") std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(load<std::int64_t>(p, false)));
    else std::snprintf(buf, sizeof buf, "%u", static_cast<unsigned>(load<std::uint8_t>(p, false)));
    out += buf;
    out += (i + 1) % 12 == 0 || i + 1 == n ? '\n' : ' ';
  }
}

class VtkWriter {
 public:
  explicit VtkWriter(VtkEncoding enc) : enc_(enc) {}
  void array(std::string& xml, const OutArray& a, const std::string& indent) {
    // NumberOfComponents only for vectors, as VTK writes it (meshio then reads scalars as 1-D).
    xml += indent + "<DataArray type=\"" + a.type + "\" Name=\"" + xml_escape(a.name) + "\"" +
           (a.ncomp > 1 ? " NumberOfComponents=\"" + std::to_string(a.ncomp) + "\"" : std::string()) + " format=\"";
    const std::uint64_t n = a.bytes.size();
    const std::string header = to_bytes(&n, 1);
    switch (enc_) {
      case VtkEncoding::appended_raw:
        xml += "appended\" offset=\"" + std::to_string(appended_.size()) + "\"/>\n";
        appended_ += header;
        appended_ += a.bytes;
        break;
      case VtkEncoding::base64:
        xml += "binary\">\n" + indent + "  " + base64_encode(header + a.bytes) + "\n" + indent + "</DataArray>\n";
        break;
      case VtkEncoding::ascii:
        xml += "ascii\">\n";
        append_ascii(xml, a);
        xml += indent + "</DataArray>\n";
        break;
    }
  }
  void finish(std::string& xml) {
    if (enc_ == VtkEncoding::appended_raw) {
      xml += "  <AppendedData encoding=\"raw\">\n   _";
      xml += appended_;
      xml += "\n  </AppendedData>\n";
    }
    xml += "</VTKFile>\n";
  }

 private:
  VtkEncoding enc_;
  std::string appended_;
};

void write_file_atomically(const fs::path& path, const std::string& content) {
  AtomicFile out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    if (!f) throw InputError(path.string(), "output", "cannot create the file");
    f.write(content.data(), static_cast<std::streamsize>(content.size()));
    f.close();
    if (!f) throw InputError(path.string(), "output", "cannot write the file (disk full?)");
  }
  out.commit();
}

std::string header_xml(const char* type, const std::string& comment) {
  std::string xml = "<?xml version=\"1.0\"?>\n";
  if (!comment.empty()) {
    std::string c;
    for (std::size_t i = 0; i < comment.size(); ++i) {
      c += comment[i];
      if (comment[i] == '-' && i + 1 < comment.size() && comment[i + 1] == '-') {
        c += "\\u002d";
        ++i;
      }
    }
    if (!c.empty() && c.back() == '-') c += ' ';
    xml += "<!-- " + c + " -->\n";
  }
  return xml + "<VTKFile type=\"" + type +
         "\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
}

void write_fields(std::string& xml, VtkWriter& w, const fs::path& path, const char* section, const FieldMap& fields,
                  Eigen::Index rows, const VtkWriteOptions& opts) {
  if (fields.empty()) return;
  xml += std::string("      <") + section + ">\n";
  for (const auto& [name, m] : fields) {
    PROHEART_REQUIRE(m.rows() == rows, path.string(), std::string(section) + "/" + name,
                     "expected " << rows << " rows, got " << m.rows());
    w.array(xml, field_array(path.string(), section, name, m, opts), "        ");
  }
  xml += std::string("      </") + section + ">\n";
}

OutArray points_array(const Points& P) {
  return {"Points", "Float64", 3, to_bytes(P.data(), static_cast<std::size_t>(P.size()))};
}

}  // namespace

void write_vtu_unstructured(const fs::path& path, const VtkUnstructured& g, const VtkWriteOptions& opts) {
  const std::size_t nc = g.types.size();
  PROHEART_REQUIRE(g.offsets.size() == nc, path.string(), "Cells", "internal: " << g.offsets.size() << " offsets for " << nc << " cell types");
  std::int64_t prev = 0;
  for (auto o : g.offsets) {
    PROHEART_REQUIRE(o > prev, path.string(), "Cells/offsets", "internal: offsets must increase");
    prev = o;
  }
  PROHEART_REQUIRE(static_cast<std::size_t>(prev) == g.connectivity.size(), path.string(), "Cells/connectivity",
                   "internal: last offset " << prev << " but " << g.connectivity.size() << " indices");
  for (auto i : g.connectivity)
    PROHEART_REQUIRE(i >= 0 && i < g.points.rows(), path.string(), "Cells/connectivity", "internal: index " << i << " out of range");
  VtkWriter w(opts.encoding);
  std::string xml = header_xml("UnstructuredGrid", opts.comment);
  xml += "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"" + std::to_string(g.points.rows()) + "\" NumberOfCells=\"" +
         std::to_string(nc) + "\">\n";
  write_fields(xml, w, path, "PointData", g.point_data, g.points.rows(), opts);
  write_fields(xml, w, path, "CellData", g.cell_data, static_cast<Eigen::Index>(nc), opts);
  xml += "      <Points>\n";
  w.array(xml, points_array(g.points), "        ");
  xml += "      </Points>\n      <Cells>\n";
  w.array(xml, {"connectivity", "Int64", 1, to_bytes(g.connectivity.data(), g.connectivity.size())}, "        ");
  w.array(xml, {"offsets", "Int64", 1, to_bytes(g.offsets.data(), g.offsets.size())}, "        ");
  w.array(xml, {"types", "UInt8", 1, to_bytes(g.types.data(), g.types.size())}, "        ");
  xml += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n";
  w.finish(xml);
  write_file_atomically(path, xml);
}

namespace {
int fixed_cell_size(int type) {
  switch (type) {
    case 1: return 1;    // vertex
    case 3: return 2;    // line
    case 5: return 3;    // triangle
    case 8: case 9: case 10: return 4;  // pixel, quad, tetra
    case 11: case 12: return 8;         // voxel, hexahedron
    case 13: return 6;   // wedge
    case 14: return 5;   // pyramid
    case 21: return 3;   // quadratic edge
    case 22: return 6;   // quadratic triangle
    case 24: return 10;  // quadratic tetra
    default: return -1;  // variable (poly-vertex, poly-line, polygon, ...) or unknown
  }
}
}  // namespace

VtkUnstructured read_vtu_unstructured(const fs::path& path) {
  ParsedVtk v(path, "UnstructuredGrid");
  VtkUnstructured g;
  const std::size_t np = v.count_attr("NumberOfPoints", true);
  const std::size_t nc = v.count_attr("NumberOfCells", true);
  g.points = v.read_points(np);
  v.read_cells(v.piece->kid("Cells"), "Cells", nc, np, g.connectivity, g.offsets);
  if (nc > 0) {
    const XmlNode* t = v.named(v.piece->kid("Cells"), "types");
    if (!t) throw InputError(v.ctx.file, "Cells/types", "missing");
    const Array ta = read_array(*t, v.ctx, "Cells/types", nc, 1);
    g.types.resize(nc);
    for (std::size_t i = 0; i < nc; ++i) {
      const double x = ta.v[i];
      if (x < 1 || x > 255 || x != std::floor(x))
        throw InputError(v.ctx.file, "Cells/types", "cell " + std::to_string(i) + " has invalid type " + std::to_string(x));
      g.types[i] = static_cast<std::uint8_t>(x);
      const int want = fixed_cell_size(g.types[i]);
      const std::int64_t have = g.offsets[i] - (i ? g.offsets[i - 1] : 0);
      if (want > 0 && have != want)
        throw InputError(v.ctx.file, "Cells/offsets",
                         "cell " + std::to_string(i) + " of VTK type " + std::to_string(g.types[i]) + " has " +
                             std::to_string(have) + " points, expected " + std::to_string(want));
    }
  }
  g.point_data = v.read_fields("PointData", np);
  g.cell_data = v.read_fields("CellData", nc);
  return g;
}

void write_vtp(const fs::path& path, const TriMesh& mesh, const FieldMap& point_data, const FieldMap& cell_data,
               const VtkWriteOptions& opts) {
  const Eigen::Index nf = mesh.F.rows();
  std::vector<std::int64_t> conn(static_cast<std::size_t>(nf) * 3), offs(static_cast<std::size_t>(nf));
  for (Eigen::Index f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int i = mesh.F(f, k);
      PROHEART_REQUIRE(i >= 0 && i < mesh.V.rows(), path.string(), "Polys/connectivity",
                       "internal: face " << f << " refers to vertex " << i << " of " << mesh.V.rows());
      conn[static_cast<std::size_t>(f * 3 + k)] = i;
    }
    offs[static_cast<std::size_t>(f)] = 3 * (f + 1);
  }
  VtkWriter w(opts.encoding);
  std::string xml = header_xml("PolyData", opts.comment);
  xml += "  <PolyData>\n    <Piece NumberOfPoints=\"" + std::to_string(mesh.V.rows()) +
         "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" + std::to_string(nf) + "\">\n";
  write_fields(xml, w, path, "PointData", point_data, mesh.V.rows(), opts);
  write_fields(xml, w, path, "CellData", cell_data, nf, opts);
  xml += "      <Points>\n";
  w.array(xml, points_array(mesh.V), "        ");
  xml += "      </Points>\n      <Polys>\n";
  w.array(xml, {"connectivity", "Int64", 1, to_bytes(conn.data(), conn.size())}, "        ");
  w.array(xml, {"offsets", "Int64", 1, to_bytes(offs.data(), offs.size())}, "        ");
  xml += "      </Polys>\n    </Piece>\n  </PolyData>\n";
  w.finish(xml);
  write_file_atomically(path, xml);
}

TriMesh read_vtp(const fs::path& path, FieldMap* point_data, FieldMap* cell_data) {
  ParsedVtk v(path, "PolyData");
  const std::size_t np = v.count_attr("NumberOfPoints", true);
  const std::size_t npoly = v.count_attr("NumberOfPolys", false);
  const std::size_t nverts = v.count_attr("NumberOfVerts", false);
  const std::size_t nlines = v.count_attr("NumberOfLines", false);
  const std::size_t nstrips = v.count_attr("NumberOfStrips", false);
  if (nstrips > 0) throw InputError(v.ctx.file, "Strips", "triangle strips are not supported (" + std::to_string(nstrips) + " strips)");
  if (nverts + nlines > 0)
    PROHEART_WARN(v.ctx.file << ": ignoring " << nverts << " vertex and " << nlines << " line cells (only polygons are read)");
  TriMesh mesh;
  mesh.V = v.read_points(np);
  std::vector<std::int64_t> conn, offs;
  v.read_cells(v.piece->kid("Polys"), "Polys", npoly, np, conn, offs);
  // Triangles (fans for larger polygons); `source` maps each triangle to its polygon.
  std::vector<std::size_t> source;
  std::vector<std::array<int, 3>> tris;
  tris.reserve(npoly);
  std::size_t fans = 0;
  for (std::size_t c = 0; c < npoly; ++c) {
    const std::int64_t b = c ? offs[c - 1] : 0, e = offs[c];
    if (e - b < 3)
      throw InputError(v.ctx.file, "Polys/offsets", "polygon " + std::to_string(c) + " has " + std::to_string(e - b) + " vertices");
    if (e - b > 3) ++fans;
    for (std::int64_t k = b + 1; k + 1 < e; ++k) {
      tris.push_back({static_cast<int>(conn[b]), static_cast<int>(conn[k]), static_cast<int>(conn[k + 1])});
      source.push_back(c);
    }
  }
  if (fans) PROHEART_WARN(v.ctx.file << ": split " << fans << " polygons with more than 3 vertices into triangle fans");
  mesh.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k) mesh.F(static_cast<Eigen::Index>(t), k) = tris[t][k];
  if (point_data) *point_data = v.read_fields("PointData", np);
  if (cell_data) {
    // VTK orders cell data verts, lines, polys, strips.
    FieldMap all = v.read_fields("CellData", nverts + nlines + npoly);
    cell_data->clear();
    for (auto& [name, m] : all) {
      Eigen::MatrixXd out(static_cast<Eigen::Index>(tris.size()), m.cols());
      for (std::size_t t = 0; t < tris.size(); ++t)
        out.row(static_cast<Eigen::Index>(t)) = m.row(static_cast<Eigen::Index>(nverts + nlines + source[t]));
      (*cell_data)[name] = std::move(out);
    }
  }
  return mesh;
}

}  // namespace proheart
