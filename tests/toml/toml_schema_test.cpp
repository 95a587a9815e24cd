// The one reader of TOML values that the configuration and the calibration
// record share: what it accepts, and where it says a refused value is wrong.
#include "omega/toml_schema.hpp"

#include <gtest/gtest.h>

#include <array>
#include <string_view>

namespace omega::toml_schema {
namespace {

toml::table parse(std::string_view text) {
  return toml::parse(text);
}

TEST(TomlSchema, NumbersAreIntegersOrFloatsAndFinite) {
  const toml::table t = parse("a = 3\nb = 0.25\nc = nan\nd = \"1\"\ne = -inf\n");
  Fault fault;
  EXPECT_EQ(finite_number(*t.get("a"), fault), 3.0);
  EXPECT_EQ(finite_number(*t.get("b"), fault), 0.25);
  EXPECT_FALSE(finite_number(*t.get("c"), fault));
  EXPECT_EQ(fault.problem, "not a finite number");
  EXPECT_FALSE(finite_number(*t.get("e"), fault));
  EXPECT_EQ(fault.problem, "not a finite number");
  EXPECT_FALSE(finite_number(*t.get("d"), fault));
  EXPECT_EQ(fault.problem, "wrong type");
  EXPECT_EQ(fault.node, t.get("d"));
  EXPECT_FALSE(integer(*t.get("b"), fault));
  EXPECT_EQ(integer(*t.get("a"), fault), 3);
}

TEST(TomlSchema, AVectorNamesTheElementAtFault) {
  const toml::table t = parse("v = [1, 2.5, -3]\nw = [1, 2]\nx = [1, \"y\", 3]\n");
  Fault fault;
  const std::optional<Vec3> v = vec3(*t.get("v"), fault);
  ASSERT_TRUE(v);
  EXPECT_EQ(*v, Vec3(1.0, 2.5, -3.0));
  EXPECT_FALSE(vec3(*t.get("w"), fault));
  EXPECT_EQ(fault.problem, "wrong length");
  EXPECT_EQ(fault.index, "");
  EXPECT_FALSE(vec3(*t.get("x"), fault));
  EXPECT_EQ(fault.problem, "wrong type");
  EXPECT_EQ(fault.index, "[1]");
  EXPECT_EQ(fault.node, t.get("x")->as_array()->get(1));
}

TEST(TomlSchema, AMatrixNamesRowAndColumnAtFault) {
  const toml::table t = parse(
      "m = [[1, 0, 0], [0, 2, 0], [0, 0, 3]]\nn = [[1, 0, 0], [0, 1, inf], [0, 0, 1]]\n"
      "o = [[1, 0, 0]]\n");
  Fault fault;
  const std::optional<Mat3> m = mat3(*t.get("m"), fault);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->diagonal(), Vec3(1.0, 2.0, 3.0));
  EXPECT_EQ((*m)(0, 1), 0.0);
  EXPECT_FALSE(mat3(*t.get("n"), fault));
  EXPECT_EQ(fault.index, "[1][2]");
  EXPECT_EQ(fault.problem, "not a finite number");
  EXPECT_FALSE(mat3(*t.get("o"), fault));
  EXPECT_EQ(fault.problem, "wrong number of rows");
}

TEST(TomlSchema, UnknownKeysComeWithTheKnownKeyMeant) {
  const toml::table t = parse("rate_hz = 400\nrtae_hz = 400\nzzz = 1\n");
  constexpr std::array<std::string_view, 2> kKnown{"rate_hz", "cutoff_hz"};
  const std::vector<UnknownKey> unknown = unknown_keys(t, kKnown);
  ASSERT_EQ(unknown.size(), 2U);
  EXPECT_EQ(unknown[0].key, "rtae_hz");
  EXPECT_EQ(unknown[0].closest, "rate_hz");
  EXPECT_EQ(unknown[0].where.begin.line, 2U);
  EXPECT_EQ(unknown[1].key, "zzz");
  EXPECT_EQ(unknown[1].closest, "");
  EXPECT_EQ(join(kKnown), "rate_hz, cutoff_hz");
}

TEST(TomlSchema, ValuesAreShownAsWritten) {
  const toml::table t = parse("s = \"x\"\ni = 7\nf = 0.5\n[t]\nk = 1\n");
  EXPECT_EQ(render(*t.get("s")), "\"x\"");
  EXPECT_EQ(render(*t.get("i")), "7");
  EXPECT_EQ(render(*t.get("f")), "0.5");
  EXPECT_EQ(render(*t.get("t")), "a table");
  EXPECT_EQ(type_name(*t.get("f")), "a number");
  EXPECT_EQ(type_name(*t.get("i")), "an integer");
  EXPECT_EQ(type_name(*t.get("t")), "a table");
}

}  // namespace
}  // namespace omega::toml_schema
