#include "unit_file.hpp"

#include <stdexcept>

#include <gtest/gtest.h>

namespace apo::systemd_test {
namespace {

TEST(UnitFileTest, ReadsSectionsAndKeys) {
  const UnitFile unit = UnitFile::parse(
      "# comment\n[Unit]\nDescription=x y\n\n[Service]\nExecStart=/bin/a \\\n  --b c\n"
      "Environment=A=1\nEnvironment=B=2\n; other comment\nRestart=\nRestart=always\n");
  EXPECT_EQ(unit.get("Unit", "Description"), "x y");
  EXPECT_EQ(unit.get("Service", "ExecStart"), "/bin/a --b c");
  EXPECT_EQ(unit.get_all("Service", "Environment"), (std::vector<std::string>{"A=1", "B=2"}));
  EXPECT_EQ(unit.get("Service", "Restart"), "always");
  EXPECT_EQ(unit.get("Service", "Nope"), std::nullopt);
  EXPECT_EQ(unit.get("Nope", "Restart"), std::nullopt);
}

TEST(UnitFileTest, TemplatesAndSpecifiers) {
  EXPECT_EQ(unit_file_name("apo-recognizer@pcl.service"), "apo-recognizer@.service");
  EXPECT_EQ(unit_file_name("apo-segmenter.service"), "apo-segmenter.service");
  EXPECT_EQ(resolve_specifiers("bin/x-%i %n %N %p 100%%", "a-b@pcl.service"),
            "bin/x-pcl a-b@pcl.service a-b@pcl a-b 100%");
  EXPECT_THROW(resolve_specifiers("%S/apo", "a.service"), std::invalid_argument);
}

TEST(UnitFileTest, EnvironmentFiles) {
  const Environment env =
      parse_environment_file("# c\nA=1\n  B = two words \nC=\"quoted\"\n\n;x\nD=\n");
  EXPECT_EQ(env, (Environment{{"A", "1"}, {"B", "two words"}, {"C", "quoted"}, {"D", ""}}));
}

TEST(UnitFileTest, CommandLines) {
  const Environment env = {{"PORT", "11811"}, {"ARGS", "-a  -b"}, {"DIR", "/x y"}};
  EXPECT_EQ(
      split_command_line("-/bin/s -p ${PORT} $ARGS \"${DIR}/f\" 'q w' a\\ b", env),
      (std::vector<std::string>{"/bin/s", "-p", "11811", "-a", "-b", "/x y/f", "q w", "a b"}));
  EXPECT_THROW(split_command_line("/bin/s ${NOPE}", env), std::invalid_argument);
  EXPECT_THROW(split_command_line("/bin/s \"open", env), std::invalid_argument);
}

TEST(UnitFileTest, TimeSpans) {
  EXPECT_DOUBLE_EQ(parse_timespan_s("5"), 5.0);
  EXPECT_DOUBLE_EQ(parse_timespan_s("500ms"), 0.5);
  EXPECT_DOUBLE_EQ(parse_timespan_s("1min 30s"), 90.0);
}

}  // namespace
}  // namespace apo::systemd_test
