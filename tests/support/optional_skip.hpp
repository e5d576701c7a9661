// A test may skip only when what it needs is optional, and it must say why. Every test
// program links tests/support/skip_guard.cpp, which turns any other skip (a bare GTEST_SKIP)
// into a failure; the ctest check `tests_skip_only_optional` also refuses GTEST_SKIP in the
// sources outside this header. Usage:
//   if (!have_jupyter) GRANMIX_OPTIONAL_SKIP("Jupyter is not installed (scripts/setup installs it)");
#pragma once
#include <gtest/gtest.h>

#include <string_view>

namespace granmix::testing {
/// What an optional skip's message starts with.
inline constexpr std::string_view kOptionalSkipTag = "[optional] ";
inline bool is_optional_skip(std::string_view message) {
  return message.starts_with(kOptionalSkipTag) && message.size() > kOptionalSkipTag.size();
}
}  // namespace granmix::testing

// `reason` must be a string literal stating why the test may not run (more may be streamed
// after the macro).
// One statement (safe under an `if` without braces); a reason shorter than 8 characters (or
// not a string literal) is a compile error: char[-1].
#define GRANMIX_OPTIONAL_SKIP(reason)                                                              \
  GTEST_SKIP() << (static_cast<void>(sizeof(char[sizeof(reason) > 8 ? 1 : -1])),                   \
                   ::granmix::testing::kOptionalSkipTag)                                           \
               << reason
