// The strict JSON reader's limits: nesting deeper than kMaxJsonNestingDepth is an input error
// with its position (never a stack overflow later), and describe_value stays bounded in length
// and recursion depth whatever value it is given.
#include <gtest/gtest.h>

#include <string>

#include "common/json_fields.hpp"

namespace roverlab::input {
namespace {

// Nesting of the crash report: 60 000 arrays overflowed the stack in the recursive dump.
constexpr int kDeepNesting = 60000;

std::string nested_arrays(int depth) {
  return std::string(static_cast<std::size_t>(depth), '[') +
         std::string(static_cast<std::size_t>(depth), ']');
}

TEST(JsonNesting, TooDeepIsAnInputErrorWithPositionAndLimit) {
  try {
    (void)parse_json_text(nested_arrays(kDeepNesting), "deep.json");
    FAIL() << "a document nested " << kDeepNesting << " levels deep was accepted";
  } catch (const InputErrors& errors) {
    ASSERT_EQ(errors.errors().size(), 1u);
    const InputError& e = errors.errors().front();
    EXPECT_EQ(e.file, "deep.json");
    EXPECT_EQ(e.pointer, "");
    EXPECT_NE(e.expected.find(std::to_string(kMaxJsonNestingDepth) + " levels"), std::string::npos)
        << e.format();
    // The first bracket beyond the limit: level 101 opens at column 101 of line 1.
    EXPECT_NE(e.found.find("line 1, column " + std::to_string(kMaxJsonNestingDepth + 1)),
              std::string::npos)
        << e.format();
  }
}

TEST(JsonNesting, TheLimitItselfIsAcceptedAndBracketsInStringsDoNotCount) {
  EXPECT_NO_THROW((void)parse_json_text(nested_arrays(kMaxJsonNestingDepth), "at_limit.json"));
  const std::string brackets(static_cast<std::size_t>(kDeepNesting), '[');
  const Json parsed = parse_json_text("{\"text\": \"" + brackets + "\\\"[\"}", "strings.json");
  ASSERT_TRUE(parsed.contains("text"));
  EXPECT_EQ(parsed["text"].get<std::string>().size(), brackets.size() + 2);
}

TEST(DescribeValue, DeepValueIsDescribedBoundedWithoutRecursingThroughIt) {
  // Built in place (a copy would recurse); nlohmann destroys it iteratively.
  Json deep = Json::array();
  Json* innermost = &deep;
  for (int i = 1; i < kDeepNesting; ++i) {
    innermost->push_back(Json::array());
    innermost = &innermost->back();
  }
  const std::string text = describe_value(deep);
  EXPECT_EQ(text.rfind("an array [[[[[[[[[...]", 0), 0u) << text;
  // "an array " + at most 60 characters of dump + "...".
  constexpr std::size_t kLongestDescription = 9 + 60 + 3;
  EXPECT_LE(text.size(), kLongestDescription) << text;
}

TEST(DescribeValue, ShortValuesAreDumpedAsBefore) {
  EXPECT_EQ(describe_value(Json::parse(R"({"b": [1, 2.5, "x"], "a": null})")),
            R"(an object {"a":null,"b":[1,2.5,"x"]})");
  EXPECT_EQ(describe_value(Json("abc")), "the string \"abc\"");
  EXPECT_EQ(describe_value(Json(true)), "the boolean true");
  EXPECT_EQ(describe_value(Json(-0.1)), "-0.1");
  // Long: cut at 60 characters of the dump, as a full dump would be cut.
  Json long_list = Json::array();
  for (int i = 0; i < 100; ++i) long_list.push_back(i);
  const std::string full = long_list.dump();
  EXPECT_EQ(describe_value(long_list), "an array " + full.substr(0, 60) + "...");
}

}  // namespace
}  // namespace roverlab::input
