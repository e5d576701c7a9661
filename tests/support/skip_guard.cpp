// Linked into every test program: a skipped test is a failure unless it skipped through
// GRANMIX_OPTIONAL_SKIP (tests/support/optional_skip.hpp), i.e. for a stated reason. A test that
// silently does not run reads as "passed" in every summary; this makes it read as failed.
#include <gtest/gtest.h>

#include <string>

#include "support/optional_skip.hpp"

namespace {

class SkipGuard : public ::testing::EmptyTestEventListener {
  // OnTestEnd, not OnTestPartResult: gtest calls the latter with its lock held, and adding a
  // result from there deadlocks. gtest calls OnTestEnd in the reverse order of appending, so the
  // guard (appended after the result printer) runs first: the printer and ctest see the test
  // as FAILED, not SKIPPED.
  void OnTestEnd(const ::testing::TestInfo& info) override {
    const ::testing::TestResult* r = info.result();
    if (!r->Skipped()) return;
    for (int k = 0; k < r->total_part_count(); ++k) {
      const ::testing::TestPartResult& p = r->GetTestPartResult(k);
      if (!p.skipped() || granmix::testing::is_optional_skip(p.message())) continue;
      const std::string what = std::string("skipped without a stated reason (a bare GTEST_SKIP): a test that does "
                                           "not run fails unless it is optional; use GRANMIX_OPTIONAL_SKIP(\"why\") "
                                           "from tests/support/optional_skip.hpp. Skip message: '") +
                               p.message() + "'";
      GTEST_MESSAGE_AT_(p.file_name() ? p.file_name() : "unknown", p.line_number(), what.c_str(),
                        ::testing::TestPartResult::kNonFatalFailure);
      return;
    }
  }
};

// Installed before main() (gtest_main).
const bool installed = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new SkipGuard);
  return true;
}();

}  // namespace
