// Object files (config/object.hpp, parse_object_yaml): the input is the text of a file.
// Start-up code that throws by design (std::runtime_error "<file>: <field>: <reason>"):
//  - a rejection is a std::exception whose message starts with the file name;
//  - an accepted object passes validate() and object_to_yaml -> parse_object_yaml gives it back
//    exactly (operator==, as object.hpp promises).
// Crashes, sanitizer reports and exceptions of other types are bugs (they escape the target).
#include "fuzz_target.hpp"

#include <dualarm/config/object.hpp>

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

namespace {
constexpr const char* kFile = "fuzz_object.yaml";
}  // namespace

DUALARM_FUZZ_TARGET(fuzz_object_config) {
  using namespace dualarm::config;
  const std::string text(reinterpret_cast<const char*>(data), size);
  ObjectParams p;
  try {
    p = parse_object_yaml(text, kFile);
  } catch (const std::exception& e) {
    // Start-up code may throw, but every rejection names the file (object.hpp's contract).
    FUZZ_CHECK(std::string(e.what()).rfind(std::string(kFile) + ": ", 0) == 0);
    return;
  }
  FUZZ_CHECK(!validate(p).has_value());
  const std::string written = object_to_yaml(p);
  ObjectParams back;
  try {
    back = parse_object_yaml(written, "round_trip.yaml");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "object_to_yaml wrote a file parse_object_yaml rejects: %s\n%s\n", e.what(), written.c_str());
    ::dualarm::fuzz::property_failed("the written file parses back", __FILE__, __LINE__);
  }
  FUZZ_CHECK(back == p);
}
