/// \file
/// A small, strict JSON reader (RFC 8259) for scene files: every value knows the line and
/// column where it starts, so schema errors can point at the offending text.
///
/// Strict: no comments, no trailing commas, no NaN/Infinity literals, no duplicate keys in an
/// object, nothing but whitespace after the top-level value, strings must be valid UTF-8
/// without raw control characters. Numbers are read as doubles; one that overflows a double is
/// an error (never an Inf). Nesting is limited (JsonLimits) so hostile input cannot exhaust
/// the stack, and so are the number of values kept (JsonLimits::max_values); duplicate keys are
/// found in O(n log n). Errors are vbd::InvalidInput("NAME:LINE:COL: what was expected, what was found").
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <type_traits>
#include <variant>
#include <vector>

namespace vbd {

/// Where a value (or an object key) starts: 1-based line and column (columns count bytes).
struct JsonLocation {
  int line = 1;    ///< 1-based line
  int column = 1;  ///< 1-based byte offset within the line
};

/// The type of a JSON value (`true` and `false` are both boolean).
enum class JsonType { null, boolean, number, string, array, object };

/// "null", "a boolean", "a number", ... for messages.
const char* json_type_name(JsonType t);

struct JsonMember;

/// 24 bytes: the location, a tag and one word (a bool, a double or a pointer to the string,
/// array or object on the heap), so a document of many small values costs little more than
/// its text (a std::variant of the five would take 48).
class JsonValue {
 public:
  using Array = std::vector<JsonValue>;   ///< in file order
  using Object = std::vector<JsonMember>;  ///< in file order, keys unique

  JsonValue() = default;
  /// Deep copy: the string, array or object is duplicated on the heap.
  JsonValue(const JsonValue& o);
  /// Takes over `o`'s heap data; `o` is left null.
  JsonValue(JsonValue&& o) noexcept : m_location(o.m_location), m_type(o.m_type), m_u(o.m_u) {
    o.m_type = JsonType::null;
  }
  /// Deep copy; this value's old data is released (unchanged if the copy throws).
  JsonValue& operator=(const JsonValue& o) {
    if (this != &o) *this = JsonValue(o);
    return *this;
  }
  /// Releases this value's data and takes over `o`'s; `o` is left null.
  JsonValue& operator=(JsonValue&& o) noexcept {
    if (this != &o) {
      release();
      m_location = o.m_location;
      m_type = o.m_type;
      m_u = o.m_u;
      o.m_type = JsonType::null;
    }
    return *this;
  }
  ~JsonValue() { release(); }

  /// The type of this value (null for a default-constructed or moved-from value).
  JsonType type() const { return m_type; }
  /// Where the value starts in the document (its first character).
  JsonLocation location() const { return m_location; }

  /// True when type() is the type in the name.
  ///@{
  bool is_null() const { return type() == JsonType::null; }
  bool is_bool() const { return type() == JsonType::boolean; }
  bool is_number() const { return type() == JsonType::number; }
  bool is_string() const { return type() == JsonType::string; }
  bool is_array() const { return type() == JsonType::array; }
  bool is_object() const { return type() == JsonType::object; }
  ///@}

  /// Accessors; the caller checks the type first (a wrong type throws std::bad_variant_access).
  /// The references returned stay valid while this value is neither assigned nor destroyed.
  ///@{
  bool as_bool() const { return check(JsonType::boolean).m_u.b; }
  double as_number() const { return check(JsonType::number).m_u.d; }
  const std::string& as_string() const { return *check(JsonType::string).m_u.s; }
  const Array& as_array() const { return *check(JsonType::array).m_u.a; }
  const Object& as_object() const { return *check(JsonType::object).m_u.o; }
  ///@}
  /// The member with this key, or nullptr (objects only; nullptr for other types).
  const JsonValue* find(std::string_view key) const;

  /// Construction (used by the parser and by tests): T is std::monostate (null), bool,
  /// double, std::string, Array or Object.
  template <typename T>
  static JsonValue make(JsonLocation at, T value);

 private:
  const JsonValue& check(JsonType t) const {
    if (m_type != t) throw std::bad_variant_access();
    return *this;
  }
  void release() noexcept;

  JsonLocation m_location;
  JsonType m_type = JsonType::null;
  union {
    bool b;
    double d;
    std::string* s;
    Array* a;
    Object* o;
  } m_u{};
};

/// One key and its value in a JSON object.
struct JsonMember {
  std::string key;            ///< unescaped, UTF-8
  JsonLocation key_location;  ///< the key's opening quote
  JsonValue value;            ///< the value after the ':'
};

inline void JsonValue::release() noexcept {
  switch (m_type) {
    case JsonType::string: delete m_u.s; break;
    case JsonType::array: delete m_u.a; break;
    case JsonType::object: delete m_u.o; break;
    default: break;
  }
  m_type = JsonType::null;
}

inline JsonValue::JsonValue(const JsonValue& o) : m_location(o.m_location), m_type(o.m_type) {
  switch (o.m_type) {
    case JsonType::string: m_u.s = new std::string(*o.m_u.s); break;
    case JsonType::array: m_u.a = new Array(*o.m_u.a); break;
    case JsonType::object: m_u.o = new Object(*o.m_u.o); break;
    default: m_u = o.m_u; break;
  }
}

template <typename T>
JsonValue JsonValue::make(JsonLocation at, T value) {
  JsonValue v;
  v.m_location = at;
  if constexpr (std::is_same_v<T, std::monostate>) {
    v.m_type = JsonType::null;
  } else if constexpr (std::is_same_v<T, bool>) {
    v.m_type = JsonType::boolean;
    v.m_u.b = value;
  } else if constexpr (std::is_same_v<T, double>) {
    v.m_type = JsonType::number;
    v.m_u.d = value;
  } else if constexpr (std::is_same_v<T, std::string>) {
    v.m_u.s = new std::string(std::move(value));
    v.m_type = JsonType::string;
  } else if constexpr (std::is_same_v<T, Array>) {
    v.m_u.a = new Array(std::move(value));
    v.m_type = JsonType::array;
  } else {
    static_assert(std::is_same_v<T, Object>, "JsonValue::make: not a JSON type");
    v.m_u.o = new Object(std::move(value));
    v.m_type = JsonType::object;
  }
  return v;
}

/// Caps parse_json enforces, so hostile input cannot exhaust the stack or memory; exceeding
/// one is an InvalidInput.
struct JsonLimits {
  int max_depth = 128;                      ///< nested arrays/objects
  std::size_t max_size = 64u << 20;         ///< bytes of input
  /// Values in the whole document (numbers, strings, ... and the arrays and objects holding
  /// them). A scene file holds settings, not mesh data, so this stays far below what
  /// max_size bytes could spell (about 24 bytes are kept per value).
  std::size_t max_values = 1u << 20;
};

/// Parses a whole document. `name` prefixes every error message (a file name).
JsonValue parse_json(std::string_view text, std::string_view name = "json",
                     const JsonLimits& limits = {});

/// "NAME:LINE:COL: " for messages about a value found in a document called NAME.
std::string json_where(std::string_view name, JsonLocation at);

}  // namespace vbd
