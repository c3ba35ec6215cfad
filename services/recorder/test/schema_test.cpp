// omgidl schemas: one self-contained IDL text per recorded type.

#include "apo/recorder/schema.hpp"

#include <gtest/gtest.h>

namespace apo::recorder {
namespace {

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

TEST(SchemaTest, EveryPipelineTypeHasASelfContainedSchema) {
  for (const char* type :
       {"apo::msg::Image", "apo::msg::RangeImage", "apo::msg::CaptureRequest",
        "apo::msg::SegmentEvent", "apo::msg::WorldModel", "apo::msg::RelationTransition",
        "apo::msg::TaskPlan", "apo::msg::ExecutionResult", "apo::msg::ServiceStatus"}) {
    const auto schema = omgidl_schema(type);
    ASSERT_TRUE(schema.has_value()) << type;
    const std::string name = std::string(type).substr(10);
    EXPECT_EQ(occurrences(*schema, "struct " + name + " {"), 1u) << type;
    EXPECT_EQ(schema->find("#include"), std::string::npos) << type;
    // common.idl comes first, once: Header is defined before it is used.
    EXPECT_EQ(occurrences(*schema, "struct Header {"), 1u) << type;
    EXPECT_LT(schema->find("struct Header {"), schema->find("struct " + name + " {")) << type;
  }
}

TEST(SchemaTest, UnknownTypeHasNone) {
  EXPECT_FALSE(omgidl_schema("apo::msg::NoSuchType").has_value());
  EXPECT_FALSE(omgidl_schema("").has_value());
}

TEST(SchemaTest, IncludesAreFlattenedRecursivelyAndOnce) {
  const IdlFile files[] = {
      {"base.idl", "module m { struct B { long x; }; };\n"},
      {"mid.idl", "#include \"base.idl\"\nmodule m { struct M { B b; }; };\n"},
      {"top.idl",
       "#include \"base.idl\"\n#include \"mid.idl\"\nmodule m { struct T { M m; B b; }; };\n"},
  };
  const auto schema = omgidl_schema("m::T", files);
  ASSERT_TRUE(schema.has_value());
  EXPECT_EQ(*schema,
            "module m { struct B { long x; }; };\n"
            "module m { struct M { B b; }; };\n"
            "module m { struct T { M m; B b; }; };\n");
}

}  // namespace
}  // namespace apo::recorder
