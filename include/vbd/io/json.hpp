// A small, strict JSON reader (RFC 8259) for scene files: every value knows the line and
// column where it starts, so schema errors can point at the offending text.
//
// Strict: no comments, no trailing commas, no NaN/Infinity literals, no duplicate keys in an
// object, nothing but whitespace after the top-level value, strings must be valid UTF-8
// without raw control characters. Numbers are read as doubles; one that overflows a double is
// an error (never an Inf). Nesting is limited (JsonLimits) so hostile input cannot exhaust
// the stack. Errors are vbd::InvalidInput("NAME:LINE:COL: what was expected, what was found").
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace vbd {

// Where a value (or an object key) starts: 1-based line and column (columns count bytes).
struct JsonLocation {
  int line = 1;
  int column = 1;
};

enum class JsonType { null, boolean, number, string, array, object };

// "null", "a boolean", "a number", ... for messages.
const char* json_type_name(JsonType t);

struct JsonMember;

class JsonValue {
 public:
  using Array = std::vector<JsonValue>;
  using Object = std::vector<JsonMember>;  // in file order, keys unique

  JsonValue() = default;
  JsonType type() const { return JsonType(m_data.index()); }
  JsonLocation location() const { return m_location; }

  bool is_null() const { return type() == JsonType::null; }
  bool is_bool() const { return type() == JsonType::boolean; }
  bool is_number() const { return type() == JsonType::number; }
  bool is_string() const { return type() == JsonType::string; }
  bool is_array() const { return type() == JsonType::array; }
  bool is_object() const { return type() == JsonType::object; }

  // Accessors; the caller checks the type first (a wrong type throws std::bad_variant_access).
  bool as_bool() const { return std::get<bool>(m_data); }
  double as_number() const { return std::get<double>(m_data); }
  const std::string& as_string() const { return std::get<std::string>(m_data); }
  const Array& as_array() const { return std::get<Array>(m_data); }
  const Object& as_object() const { return std::get<Object>(m_data); }
  // The member with this key, or nullptr (objects only; nullptr for other types).
  const JsonValue* find(std::string_view key) const;

  // Construction (used by the parser and by tests).
  // (Defined below JsonMember: the variant needs it complete.)
  template <typename T>
  static JsonValue make(JsonLocation at, T value);

 private:
  using Data = std::variant<std::monostate, bool, double, std::string, Array, Object>;
  Data m_data;
  JsonLocation m_location;
};

struct JsonMember {
  std::string key;
  JsonLocation key_location;
  JsonValue value;
};

template <typename T>
JsonValue JsonValue::make(JsonLocation at, T value) {
  JsonValue v;
  v.m_data.template emplace<T>(std::move(value));
  v.m_location = at;
  return v;
}

struct JsonLimits {
  int max_depth = 128;                      // nested arrays/objects
  std::size_t max_size = 64u << 20;         // bytes of input
};

// Parses a whole document. `name` prefixes every error message (a file name).
JsonValue parse_json(std::string_view text, std::string_view name = "json",
                     const JsonLimits& limits = {});

// "NAME:LINE:COL: " for messages about a value found in a document called NAME.
std::string json_where(std::string_view name, JsonLocation at);

}  // namespace vbd
