// libFuzzer target: parse_config on arbitrary bytes. A std::invalid_argument (a named
// configuration error) is the expected outcome of bad input; a crash, a hang, undefined
// behaviour, another exception or an allocation beyond the limit is a finding. An accepted
// configuration must read back from its canonical TOML to the same values.
// toml++ compiled in (header-only), so that the sanitizers see its code too, with its internal
// asserts off as in the release library (they fire on input its parser then reports as an error):
//   clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
//     '-DTOML_ASSERT(x)=((void)0)' -Iinclude fuzz/fuzz_config.cpp src/protocol/config.cpp -o fuzz_config
//   ./fuzz_config -runs=1000000 -rss_limit_mb=1024 -malloc_limit_mb=1024 fuzz/corpus/fuzz_config
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "granmix/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  granmix::RunConfig c;
  try {
    c = granmix::parse_config(text, "fuzz.toml", granmix::Check::keys);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  // what parse_config checks for `run` and `sweep` beyond single keys
  for (auto validate : {granmix::validate_run, granmix::validate_sweep}) {
    try {
      validate(c);
    } catch (const std::invalid_argument&) {
    }
  }
  const std::string t = granmix::to_toml(c);
  granmix::RunConfig b;
  try {
    b = granmix::parse_config(t, "canonical.toml", granmix::Check::keys);
  } catch (const std::invalid_argument&) {
    std::abort();  // an accepted configuration whose canonical form is refused
  }
  if (granmix::to_toml(b) != t || !granmix::differing_keys(b, c).empty()) std::abort();
  return 0;
}
