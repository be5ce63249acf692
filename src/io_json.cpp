// Strict recursive-descent JSON reader (RFC 8259), see vbd/io/json.hpp.
#include "vbd/io/json.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <map>
#include <system_error>

#include "vbd/core/error.hpp"

namespace vbd {

const char* json_type_name(JsonType t) {
  switch (t) {
    case JsonType::null: return "null";
    case JsonType::boolean: return "a boolean";
    case JsonType::number: return "a number";
    case JsonType::string: return "a string";
    case JsonType::array: return "an array";
    case JsonType::object: return "an object";
  }
  return "a value";
}

const JsonValue* JsonValue::find(std::string_view key) const {
  if (!is_object()) return nullptr;
  for (const auto& m : as_object())
    if (m.key == key) return &m.value;
  return nullptr;
}

std::string json_where(std::string_view name, JsonLocation at) {
  return std::string(name) + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) + ": ";
}

namespace {

class Parser {
 public:
  Parser(std::string_view text, std::string_view name, const JsonLimits& limits)
      : m_text(text), m_name(name), m_limits(limits) {}

  JsonValue document() {
    if (m_text.size() > m_limits.max_size)
      throw InvalidInput(std::string(m_name) + ": " + std::to_string(m_text.size()) +
                         " bytes, more than the limit of " + std::to_string(m_limits.max_size));
    // A UTF-8 byte order mark is tolerated (editors write it).
    if (m_text.substr(0, 3) == "\xEF\xBB\xBF") m_pos = 3;
    skip_ws();
    if (at_end()) fail(here(), "empty document, expected a JSON value");
    JsonValue v = value(0);
    skip_ws();
    if (!at_end()) fail(here(), "unexpected " + describe_here() + " after the end of the document");
    return v;
  }

 private:
  [[noreturn]] void fail(JsonLocation at, const std::string& what) const {
    throw InvalidInput(json_where(m_name, at) + what);
  }
  bool at_end() const { return m_pos >= m_text.size(); }
  char peek() const { return m_text[m_pos]; }
  JsonLocation here() const { return {m_line, int(m_pos - m_line_start) + 1}; }

  // The next character, for messages.
  std::string describe_here() const {
    if (at_end()) return "end of file";
    const unsigned char c = static_cast<unsigned char>(peek());
    if (c >= 0x20 && c < 0x7f) return std::string("'") + char(c) + "'";
    char buf[16];
    std::snprintf(buf, sizeof buf, "byte 0x%02x", unsigned(c));
    return buf;
  }

  void advance() {
    if (peek() == '\n') {
      ++m_line;
      m_line_start = m_pos + 1;
    }
    ++m_pos;
  }

  void skip_ws() {
    while (!at_end()) {
      const char c = peek();
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r') advance();
      else break;
    }
  }

  void expect_literal(std::string_view word) {
    const JsonLocation at = here();
    if (m_text.substr(m_pos, word.size()) != word)
      fail(at, "invalid literal, expected '" + std::string(word) + "'");
    for (std::size_t k = 0; k < word.size(); ++k) advance();
  }

  JsonValue value(int depth) {
    if (at_end()) fail(here(), "unexpected end of file, expected a value");
    const JsonLocation at = here();
    if (++m_values > m_limits.max_values)
      fail(at, "more than " + std::to_string(m_limits.max_values) +
                   " values in the document, the limit (a scene file holds settings; mesh data "
                   "belongs in mesh files)");
    const char c = peek();
    switch (c) {
      case '{': return object(depth + 1);
      case '[': return array(depth + 1);
      case '"': return JsonValue::make(at, string());
      case 't': expect_literal("true"); return JsonValue::make(at, true);
      case 'f': expect_literal("false"); return JsonValue::make(at, false);
      case 'n': expect_literal("null"); return JsonValue::make(at, std::monostate{});
      default:
        if (c == '-' || (c >= '0' && c <= '9')) return JsonValue::make(at, number());
        if (c == 'N' || c == 'I')
          fail(at, "NaN and Infinity are not JSON numbers");
        fail(at, "unexpected " + describe_here() + ", expected a value");
    }
  }

  void check_depth(int depth, JsonLocation at) const {
    if (depth > m_limits.max_depth)
      fail(at, "nesting deeper than " + std::to_string(m_limits.max_depth) + " levels");
  }

  JsonValue array(int depth) {
    const JsonLocation at = here();
    check_depth(depth, at);
    advance();  // [
    skip_ws();
    if (!at_end() && peek() == ']') {
      advance();
      return JsonValue::make(at, JsonValue::Array{});
    }
    // The items go on a stack shared by all arrays of the document and are moved into an
    // array of their exact size at the ']' (no growth slack kept per array).
    const std::size_t base = m_stack.size();
    for (;;) {
      skip_ws();
      JsonValue item = value(depth);
      m_stack.push_back(std::move(item));
      skip_ws();
      if (at_end()) fail(here(), "unexpected end of file in the array opened at line " +
                                     std::to_string(at.line) + ", expected ',' or ']'");
      if (peek() == ',') {
        advance();
        skip_ws();
        if (!at_end() && peek() == ']') fail(here(), "trailing ',' before ']'");
        continue;
      }
      if (peek() == ']') {
        advance();
        JsonValue::Array items(std::make_move_iterator(m_stack.begin() + std::ptrdiff_t(base)),
                               std::make_move_iterator(m_stack.end()));
        m_stack.resize(base);
        return JsonValue::make(at, std::move(items));
      }
      fail(here(), "unexpected " + describe_here() + " in an array, expected ',' or ']'");
    }
  }

  JsonValue object(int depth) {
    const JsonLocation at = here();
    check_depth(depth, at);
    advance();  // {
    JsonValue::Object members;
    std::map<std::string, std::size_t> index;  // key -> member, once the object is large
    skip_ws();
    if (!at_end() && peek() == '}') {
      advance();
      return JsonValue::make(at, std::move(members));
    }
    for (;;) {
      skip_ws();
      if (at_end()) fail(here(), "unexpected end of file in the object opened at line " +
                                     std::to_string(at.line) + ", expected a key");
      if (peek() != '"') fail(here(), "unexpected " + describe_here() + ", expected a key (a string)");
      const JsonLocation key_at = here();
      std::string key = string();
      // Duplicate keys: a scan while the object is small, a sorted index beyond (O(n log n)).
      constexpr std::size_t SCAN = 16;
      const JsonMember* first = nullptr;
      if (members.size() < SCAN) {
        for (const auto& m : members)
          if (m.key == key) first = &m;
      } else {
        if (index.empty())
          for (std::size_t k = 0; k < members.size(); ++k) index.emplace(members[k].key, k);
        const auto [it, inserted] = index.emplace(key, members.size());
        if (!inserted) first = &members[it->second];
      }
      if (first)
        fail(key_at, "duplicate key \"" + key + "\" (first at line " +
                         std::to_string(first->key_location.line) + ")");
      skip_ws();
      if (at_end() || peek() != ':')
        fail(here(), "unexpected " + describe_here() + " after the key \"" + key + "\", expected ':'");
      advance();
      skip_ws();
      JsonValue v = value(depth);
      members.push_back({std::move(key), key_at, std::move(v)});
      skip_ws();
      if (at_end()) fail(here(), "unexpected end of file in the object opened at line " +
                                     std::to_string(at.line) + ", expected ',' or '}'");
      if (peek() == ',') {
        advance();
        skip_ws();
        if (!at_end() && peek() == '}') fail(here(), "trailing ',' before '}'");
        continue;
      }
      if (peek() == '}') {
        advance();
        members.shrink_to_fit();
        return JsonValue::make(at, std::move(members));
      }
      fail(here(), "unexpected " + describe_here() + " in an object, expected ',' or '}'");
    }
  }

  static void put_utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out += char(cp);
    } else if (cp < 0x800) {
      out += char(0xC0 | (cp >> 6));
      out += char(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += char(0xE0 | (cp >> 12));
      out += char(0x80 | ((cp >> 6) & 0x3F));
      out += char(0x80 | (cp & 0x3F));
    } else {
      out += char(0xF0 | (cp >> 18));
      out += char(0x80 | ((cp >> 12) & 0x3F));
      out += char(0x80 | ((cp >> 6) & 0x3F));
      out += char(0x80 | (cp & 0x3F));
    }
  }

  std::uint32_t hex4() {
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) {
      if (at_end()) fail(here(), "unexpected end of file in a \\u escape");
      const char c = peek();
      int d = -1;
      if (c >= '0' && c <= '9') d = c - '0';
      else if (c >= 'a' && c <= 'f') d = c - 'a' + 10;
      else if (c >= 'A' && c <= 'F') d = c - 'A' + 10;
      if (d < 0) fail(here(), "unexpected " + describe_here() + " in a \\u escape, expected a hex digit");
      v = v * 16 + std::uint32_t(d);
      advance();
    }
    return v;
  }

  // Length of the valid UTF-8 sequence starting at m_pos, or 0.
  std::size_t utf8_length() const {
    const auto b = [&](std::size_t k) {
      return m_pos + k < m_text.size() ? static_cast<unsigned char>(m_text[m_pos + k]) : 0u;
    };
    const unsigned c = b(0);
    auto cont = [&](std::size_t k) { return (b(k) & 0xC0u) == 0x80u; };
    if (c >= 0xC2 && c <= 0xDF) return cont(1) ? 2 : 0;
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

  std::string string() {
    const JsonLocation at = here();
    advance();  // "
    std::string out;
    for (;;) {
      if (at_end()) fail(at, "unterminated string");
      const unsigned char c = static_cast<unsigned char>(peek());
      if (c == '"') {
        advance();
        return out;
      }
      if (c < 0x20) fail(here(), "raw control character (byte 0x" + hex_byte(c) +
                                     ") in a string; write it as an escape");
      if (c == '\\') {
        advance();
        if (at_end()) fail(at, "unterminated string");
        const char e = peek();
        const JsonLocation esc_at = here();
        advance();
        switch (e) {
          case '"': out += '"'; break;
          case '\\': out += '\\'; break;
          case '/': out += '/'; break;
          case 'b': out += '\b'; break;
          case 'f': out += '\f'; break;
          case 'n': out += '\n'; break;
          case 'r': out += '\r'; break;
          case 't': out += '\t'; break;
          case 'u': {
            std::uint32_t cp = hex4();
            if (cp >= 0xD800 && cp <= 0xDBFF) {
              if (m_text.substr(m_pos, 2) != "\\u")
                fail(esc_at, "unpaired UTF-16 surrogate in a \\u escape");
              advance();
              advance();
              const std::uint32_t lo = hex4();
              if (lo < 0xDC00 || lo > 0xDFFF) fail(esc_at, "unpaired UTF-16 surrogate in a \\u escape");
              cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
            } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
              fail(esc_at, "unpaired UTF-16 surrogate in a \\u escape");
            }
            put_utf8(out, cp);
            break;
          }
          default:
            fail(esc_at, std::string("invalid escape '\\") +
                             (static_cast<unsigned char>(e) >= 0x20 && static_cast<unsigned char>(e) < 0x7f
                                  ? std::string(1, e)
                                  : "?") +
                             "' in a string");
        }
        continue;
      }
      if (c < 0x80) {
        out += char(c);
        advance();
        continue;
      }
      const std::size_t n = utf8_length();
      if (n == 0) fail(here(), "invalid UTF-8 (byte 0x" + hex_byte(c) + ") in a string");
      out.append(m_text.substr(m_pos, n));
      m_pos += n;  // no newline inside
    }
  }

  static std::string hex_byte(unsigned c) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "%02x", c & 0xFFu);
    return buf;
  }

  double number() {
    const JsonLocation at = here();
    const std::size_t start = m_pos;
    auto digits = [&]() {
      std::size_t n = 0;
      while (!at_end() && peek() >= '0' && peek() <= '9') {
        advance();
        ++n;
      }
      return n;
    };
    if (peek() == '-') advance();
    if (at_end()) fail(at, "invalid number: '-' without digits");
    if (peek() == '0') {
      advance();
      if (!at_end() && peek() >= '0' && peek() <= '9')
        fail(at, "invalid number: leading zeros are not allowed");
    } else if (digits() == 0) {
      fail(at, "invalid number: expected a digit after '-'");
    }
    if (!at_end() && peek() == '.') {
      advance();
      if (digits() == 0) fail(here(), "invalid number: expected a digit after '.'");
    }
    if (!at_end() && (peek() == 'e' || peek() == 'E')) {
      advance();
      if (!at_end() && (peek() == '+' || peek() == '-')) advance();
      if (digits() == 0) fail(here(), "invalid number: expected a digit in the exponent");
    }
    const std::string_view token = m_text.substr(start, m_pos - start);
    double v = 0;
    const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
    if (r.ec == std::errc::result_out_of_range) {
      // Underflow reads as 0 (a harmless loss); overflow is an error, never an Inf.
      bool nonzero_mantissa = false;
      for (char c : token) {
        if (c == 'e' || c == 'E') break;
        if (c >= '1' && c <= '9') nonzero_mantissa = true;
      }
      const auto e = token.find_first_of("eE");
      const bool negative_exponent = e != std::string_view::npos && e + 1 < token.size() && token[e + 1] == '-';
      if (nonzero_mantissa && !negative_exponent)
        fail(at, "number " + std::string(token) + " is out of the range of a double");
      v = 0.0;
    } else if (r.ec != std::errc() || r.ptr != token.data() + token.size() || !std::isfinite(v)) {
      fail(at, "invalid number '" + std::string(token) + "'");
    }
    return v;
  }

  std::string_view m_text;
  std::string_view m_name;
  JsonLimits m_limits;
  std::size_t m_pos = 0;
  std::size_t m_values = 0;
  std::vector<JsonValue> m_stack;  // items of the arrays being read
  int m_line = 1;
  std::size_t m_line_start = 0;
};

}  // namespace

JsonValue parse_json(std::string_view text, std::string_view name, const JsonLimits& limits) {
  return Parser(text, name, limits).document();
}

}  // namespace vbd
