#pragma once
// Small text helpers: field names for error messages, and escaping for the writers of
// XML-based formats (VTK XML, XDMF, HTML).

#include <string>

namespace proheart {

/// The name of element `i` of a field, "name[i]", for the field an InputError names.
inline std::string indexed(const char* name, long long i) { return std::string(name) + "[" + std::to_string(i) + "]"; }

/// `s` with the five XML special characters escaped (& < > " '), for attribute values and text.
inline std::string xml_escape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&apos;"; break;
      default: o += c;
    }
  }
  return o;
}

}  // namespace proheart
