// The strict JSON reader: values, locations, and clear errors for malformed input.
#include <gtest/gtest.h>

#include <string>

#include "vbd/core/error.hpp"
#include "vbd/io/json.hpp"

using namespace vbd;

namespace {

// The message of the InvalidInput that parsing `text` throws ("" when it parses).
std::string error_of(const std::string& text) {
  try {
    parse_json(text, "t.json");
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Json, ParsesEveryValueType) {
  const JsonValue v = parse_json(R"({"a": [1, -2.5e3, 0.125], "b": true, "c": false, "d": null,
                                     "e": "x\"y\\z\n\u00e9\ud83d\ude00", "f": {}})");
  ASSERT_TRUE(v.is_object());
  ASSERT_EQ(v.as_object().size(), 6u);
  const auto& a = v.find("a")->as_array();
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[0].as_number(), 1.0);
  EXPECT_EQ(a[1].as_number(), -2500.0);
  EXPECT_EQ(a[2].as_number(), 0.125);
  EXPECT_TRUE(v.find("b")->as_bool());
  EXPECT_FALSE(v.find("c")->as_bool());
  EXPECT_TRUE(v.find("d")->is_null());
  EXPECT_EQ(v.find("e")->as_string(), "x\"y\\z\n\xC3\xA9\xF0\x9F\x98\x80");
  EXPECT_TRUE(v.find("f")->is_object());
  EXPECT_EQ(v.find("zzz"), nullptr);
  // Members keep file order.
  EXPECT_EQ(v.as_object()[0].key, "a");
  EXPECT_EQ(v.as_object()[5].key, "f");
}

TEST(Json, ValuesKnowTheirLineAndColumn) {
  const JsonValue v = parse_json("{\n  \"k\":  [10,\n\t 20]\n}");
  EXPECT_EQ(v.location().line, 1);
  EXPECT_EQ(v.location().column, 1);
  const JsonMember& m = v.as_object()[0];
  EXPECT_EQ(m.key_location.line, 2);
  EXPECT_EQ(m.key_location.column, 3);
  EXPECT_EQ(m.value.location().line, 2);
  EXPECT_EQ(m.value.location().column, 9);
  EXPECT_EQ(m.value.as_array()[1].location().line, 3);
  EXPECT_EQ(m.value.as_array()[1].location().column, 3);
}

TEST(Json, ErrorsNameTheFileLineAndColumn) {
  EXPECT_EQ(error_of("{\"a\": 1,\n  \"b\": }"), "t.json:2:8: unexpected '}', expected a value");
  EXPECT_NE(error_of("[1, 2").find("t.json:1:6: unexpected end of file in the array"), std::string::npos);
  EXPECT_NE(error_of("{\"a\": 1").find("t.json:1:8: unexpected end of file in the object"), std::string::npos);
  EXPECT_NE(error_of("\"abc").find("t.json:1:1: unterminated string"), std::string::npos);
  EXPECT_NE(error_of("").find("empty document"), std::string::npos);
  EXPECT_NE(error_of("   \n ").find("empty document"), std::string::npos);
}

TEST(Json, RejectsWhatStrictJsonForbids) {
  EXPECT_NE(error_of("[1, 2,]").find("trailing ','"), std::string::npos);
  EXPECT_NE(error_of("{\"a\": 1,}").find("trailing ','"), std::string::npos);
  EXPECT_NE(error_of("{\"a\": 1, \"a\": 2}").find("duplicate key \"a\""), std::string::npos);
  EXPECT_NE(error_of("[NaN]").find("NaN and Infinity are not JSON numbers"), std::string::npos);
  EXPECT_NE(error_of("[Infinity]").find("NaN and Infinity"), std::string::npos);
  EXPECT_NE(error_of("[-Infinity]").find("invalid number"), std::string::npos);
  EXPECT_NE(error_of("[01]").find("leading zeros"), std::string::npos);
  EXPECT_NE(error_of("[1.]").find("expected a digit after '.'"), std::string::npos);
  EXPECT_NE(error_of("[.5]").find("unexpected '.'"), std::string::npos);
  EXPECT_NE(error_of("[1e]").find("exponent"), std::string::npos);
  EXPECT_NE(error_of("[+1]").find("unexpected '+'"), std::string::npos);
  EXPECT_NE(error_of("[1e999]").find("out of the range of a double"), std::string::npos);
  EXPECT_NE(error_of("[-1e999]").find("out of the range of a double"), std::string::npos);
  EXPECT_NE(error_of("[tru]").find("expected 'true'"), std::string::npos);
  EXPECT_NE(error_of("// c\n[]").find("unexpected '/'"), std::string::npos);
  EXPECT_NE(error_of("{a: 1}").find("expected a key (a string)"), std::string::npos);
  EXPECT_NE(error_of("{\"a\" 1}").find("expected ':'"), std::string::npos);
  EXPECT_NE(error_of("[1] [2]").find("after the end of the document"), std::string::npos);
  EXPECT_NE(error_of("[\"a\tb\"]").find("raw control character"), std::string::npos);
  EXPECT_NE(error_of("[\"\\x\"]").find("invalid escape"), std::string::npos);
  EXPECT_NE(error_of("[\"\\ud800\"]").find("unpaired UTF-16 surrogate"), std::string::npos);
  EXPECT_NE(error_of("[\"\\u12\"]").find("hex digit"), std::string::npos);
  EXPECT_NE(error_of("[\"\xC3\"]").find("invalid UTF-8"), std::string::npos);
  EXPECT_NE(error_of("[\"\xC0\xAF\"]").find("invalid UTF-8"), std::string::npos);
  EXPECT_NE(error_of(std::string("[1,\0 2]", 7)).find("byte 0x00"), std::string::npos);
}

TEST(Json, UnderflowReadsAsZeroAndBomIsSkipped) {
  EXPECT_EQ(parse_json("[1e-400]").as_array()[0].as_number(), 0.0);
  EXPECT_EQ(parse_json("\xEF\xBB\xBF[2]").as_array()[0].as_number(), 2.0);
}

TEST(Json, DeepNestingIsAnErrorNotACrash) {
  const std::string deep(100000, '[');
  EXPECT_NE(error_of(deep).find("nesting deeper than 128 levels"), std::string::npos);
  std::string ok;
  for (int k = 0; k < 100; ++k) ok += '[';
  for (int k = 0; k < 100; ++k) ok += ']';
  EXPECT_NO_THROW(parse_json(ok));
}

TEST(Json, TruncationsOfAValidDocumentAreAllErrors) {
  const std::string doc = R"({"objects": [{"shape": {"type": "tet_box", "cells": [2, 2, 2]}, "x": -1.5e-3}], "s": "a\u00e9"})";
  ASSERT_NO_THROW(parse_json(doc));
  for (std::size_t n = 0; n < doc.size(); ++n)
    EXPECT_FALSE(error_of(doc.substr(0, n)).empty()) << "prefix of " << n << " bytes parsed";
}
