// What toml++ is given: only ASCII. toml++ 3.3 (Debian's) reaches __builtin_unreachable, that
// is undefined behaviour, on some non-ASCII code points where it looks for whitespace
// (marzer/tomlplusplus#190; found by fuzz/fuzz_config.cpp). Comments may hold any text.
#include <gtest/gtest.h>

#include <string>

#include "granmix/config.hpp"

using namespace granmix;

namespace {
std::string error_of(const std::string& toml) {
  try {
    parse_config(toml, "u.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ConfigText, NonAsciiOutsideCommentsIsAnErrorNamingTheLine) {
  // the fuzzer's input: U+0162 in an array
  std::string e = error_of("[sweep]\nn_b = [400, 400, 1.5, \"x\", [\xc5\xa2]]\n");
  EXPECT_NE(e.find("u.toml:2: a non-ASCII character outside a comment"), std::string::npos) << e;
  // toml++'s own report: U+00A7 after a line-ending backslash in a multi-line string
  e = error_of("[protocol]\ndetector = \"\"\"\\\n\xc2\xa7\"\"\"\n");
  EXPECT_NE(e.find("u.toml:3: a non-ASCII character outside a comment"), std::string::npos) << e;
  e = error_of("[protocol]\ndetector = 'h\xc3\xa9grid'\n");
  EXPECT_NE(e.find("u.toml:2: a non-ASCII"), std::string::npos) << e;
  e = error_of("[mixture]\nn_a\xc2\xa0= 5\n");  // a no-break space
  EXPECT_NE(e.find("u.toml:2: a non-ASCII"), std::string::npos) << e;
}

TEST(ConfigText, CommentsMayHoldAnyTextAndAByteOrderMarkIsSkipped) {
  const RunConfig c = parse_config(
      "\xEF\xBB\xBF# r_B/r_A \xe2\x89\x88 0.13, grains of 3 \xc2\xb5m\n[mixture]\nn_a = 500 # N_A \xe2\x80\x94 coarse\n"
      "[protocol]\ndetector = \"cells\" # \"quoted\" \xc3\xa9\n");
  EXPECT_EQ(c.mixture.n_a, 500);
  EXPECT_EQ(c.protocol.detector, "cells");
  // a '#' inside a string is not a comment
  EXPECT_NE(error_of("[protocol]\ndetector = \"#\xc3\xa9\"\n").find("non-ASCII"), std::string::npos);
  EXPECT_NE(error_of("[protocol]\ndetector = '''#\n\xc3\xa9'''\n").find("u.toml:3: a non-ASCII"), std::string::npos);
  // the source text is kept as given
  EXPECT_EQ(parse_config("# \xc2\xb5\n").source_text, "# \xc2\xb5\n");
}

TEST(ConfigText, ControlCharactersAreAnErrorNamingTheLine) {
  // TOML allows none (the fuzzer's input: toml++ 3.3 asserts in a debug build that a table
  // header holds none)
  std::string e = error_of(std::string("[mixture]\n[\x04\x04m\x04tixure# T\n"));
  EXPECT_NE(e.find("u.toml:2: control character 0x04"), std::string::npos) << e;
  e = error_of(std::string("[mixture]\nn_a = 5 # a\0b\n", 22));
  EXPECT_NE(e.find("u.toml:2: control character 0x00"), std::string::npos) << e;
  EXPECT_NO_THROW(parse_config("[mixture]\r\n\tn_a = 500\r\n"));
}

TEST(ConfigText, AWrongTypeIsShownAsWritten) {
  // the fuzzer's input: toml++'s formatter of this array is undefined behaviour (log10(0.10) < 0
  // cast to size_t)
  std::string e = error_of("[protocol]\ngas_speed = [0.69, 0.10, inf, -0.0]\n");
  EXPECT_NE(e.find("protocol.gas_speed = [0.69, 0.1, inf, -0]: must be a finite number"), std::string::npos) << e;
  e = error_of("[mixture]\nn_a = \"many\"\n");
  EXPECT_NE(e.find("mixture.n_a = \"many\": must be an integer"), std::string::npos) << e;
  e = error_of("[mixture]\nn_a = 1979-05-27\n");
  EXPECT_NE(e.find("mixture.n_a = a date or time: must be an integer"), std::string::npos) << e;
  e = error_of("[sweep]\nn_b = [[[[1]]]]\n");
  EXPECT_NE(e.find("sweep.n_b: entry [[[1]]]: each entry must be an integer"), std::string::npos) << e;
}
