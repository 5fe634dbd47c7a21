#include "datasets/core/json_io.h"

#include <gtest/gtest.h>

#include "datasets/core/error.h"

namespace pong {
namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonReader, ErrorsNameFileAndField) {
  auto r = JsonReader::from_string(R"({"frames": [{"a": 1}, {"b": "x"}]})", "t.json");
  EXPECT_EQ(message_of([&] { r.at("frames").items()[1].at("b").number(); }),
            "t.json: frames[1].b: expected a number, got string");
  EXPECT_EQ(message_of([&] { r.at("frames").items()[0].at("file_path"); }),
            "t.json: frames[0].file_path: missing");
  EXPECT_EQ(message_of([&] { r.at("fl_x"); }), "t.json: fl_x: missing");
}

TEST(JsonReader, MalformedJsonReportsPosition) {
  const std::string m = message_of([] { JsonReader::from_string("{\"a\": [1, 2", "bad.json"); });
  EXPECT_NE(m.find("bad.json: malformed JSON"), std::string::npos) << m;
  EXPECT_NE(m.find("line 1"), std::string::npos) << m;
}

TEST(JsonReader, MatrixShapeIsChecked) {
  auto r = JsonReader::from_string(R"({"m": [[1,0,0],[0,1,0]]})", "m.json");
  EXPECT_EQ(r.at("m").matrix(2, 3)(1, 1), 1.0);
  EXPECT_NE(message_of([&] { r.at("m").matrix(3, 3); }).find("expected 3 rows"), std::string::npos);
}

TEST(JsonReader, DocumentOutlivesTheFirstReader) {
  JsonReader child = [] {
    auto r = JsonReader::from_string(R"({"x": {"y": 2.5}})", "life.json");
    return r.at("x");
  }();
  EXPECT_EQ(child.at("y").number(), 2.5);
}

}  // namespace
}  // namespace pong
