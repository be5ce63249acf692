/// \file
/// Text from a file or a command line, made safe to echo on a terminal: control characters
/// (C0, DEL, and the C1 range U+0080..U+009F, which terminals also obey) and bytes that are
/// not valid UTF-8 are written as `\xHH`, and a backslash as `\x5c`, so an ESC in a scene name, a
/// key or a file name cannot move the cursor or change colours. Printable ASCII and valid
/// UTF-8 (other than C1) pass through unchanged.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace vbd {

/// Appends byte c to out as the four characters `\xHH` (lowercase hex digits).
inline void append_escaped_byte(std::string& out, unsigned char c) {
  static constexpr char HEX[] = "0123456789abcdef";
  out += "\\x";
  out += HEX[c >> 4];
  out += HEX[c & 15];
}

/// Length of the valid UTF-8 sequence at s[i] that is not a C1 control, or 0.
inline std::size_t printable_utf8_length(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) {
    return i + k < s.size() ? static_cast<unsigned char>(s[i + k]) : 0u;
  };
  const auto cont = [&](std::size_t k) { return (b(k) & 0xC0u) == 0x80u; };
  const unsigned c = b(0);
  if (c >= 0xC2 && c <= 0xDF) return cont(1) && !(c == 0xC2 && b(1) < 0xA0) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {
    if (!cont(1) || !cont(2)) return 0;
    if (c == 0xE0 && b(1) < 0xA0) return 0;   // overlong
    if (c == 0xED && b(1) >= 0xA0) return 0;  // surrogate
    return 3;
  }
  if (c >= 0xF0 && c <= 0xF4) {
    if (!cont(1) || !cont(2) || !cont(3)) return 0;
    if (c == 0xF0 && b(1) < 0x90) return 0;
    if (c == 0xF4 && b(1) >= 0x90) return 0;
    return 4;
  }
  return 0;
}

/// A copy of s that is safe to echo on a terminal: printable ASCII and valid UTF-8 other than
/// C1 kept, every other byte and each backslash written as `\xHH` (see the top of this file).
inline std::string printable(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
      ++i;
    } else if (const std::size_t n = c >= 0x80 ? printable_utf8_length(s, i) : 0; n > 0) {
      out.append(s.substr(i, n));
      i += n;
    } else {
      append_escaped_byte(out, c);
      ++i;
    }
  }
  return out;
}

}  // namespace vbd
