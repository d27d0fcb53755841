// Replays every seed (tests/fuzz/corpus/<target>/) and every crash kept as a regression
// (tests/fuzz/regressions/<target>/) through the fuzz targets' own bodies, in the normal build:
// whatever the fuzzers once found stays fixed, and the properties the targets check hold on the
// seeds. docs/fuzzing.md.
#include "fuzz_target.hpp"

#include <dualarm/config/object.hpp>
#include <dualarm/config/robot_config.hpp>
#include <dualarm/drivers/hsc_protocol.hpp>
#include <dualarm/drivers/skeleton_protocol.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace dualarm::fuzz {
void fuzz_hsc(const std::uint8_t*, std::size_t);
void fuzz_hsc_session(const std::uint8_t*, std::size_t);
void fuzz_rdt(const std::uint8_t*, std::size_t);
void fuzz_ati_can(const std::uint8_t*, std::size_t);
void fuzz_robot_config(const std::uint8_t*, std::size_t);
void fuzz_object_config(const std::uint8_t*, std::size_t);
void fuzz_target_config(const std::uint8_t*, std::size_t);
void fuzz_skeleton(const std::uint8_t*, std::size_t);
}  // namespace dualarm::fuzz

namespace {

namespace fs = std::filesystem;
using dualarm::fuzz::PropertyViolation;
using dualarm::fuzz::TargetFn;

struct Target {
  const char* name;  // directory name under corpus/ and regressions/; the fuzzer is fuzz_<name>
  TargetFn fn;
};

const Target kTargets[] = {
    {"hsc", &dualarm::fuzz::fuzz_hsc},
    {"hsc_session", &dualarm::fuzz::fuzz_hsc_session},
    {"rdt", &dualarm::fuzz::fuzz_rdt},
    {"ati_can", &dualarm::fuzz::fuzz_ati_can},
    {"robot_config", &dualarm::fuzz::fuzz_robot_config},
    {"object_config", &dualarm::fuzz::fuzz_object_config},
    {"target_config", &dualarm::fuzz::fuzz_target_config},
    {"skeleton", &dualarm::fuzz::fuzz_skeleton},
};

// Test names and failure messages show the target's name.
void PrintTo(const Target& t, std::ostream* os) { *os << t.name; }

fs::path fuzz_dir() { return fs::path(DUALARM_SOURCE_DIR) / "tests" / "fuzz"; }

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string().front() != '.' && e.path().filename() != "README.md")
      out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::uint8_t> read_bytes(const fs::path& p) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(fs::file_size(p)));
  std::ifstream in(p, std::ios::binary);
  in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(b.size()));
  EXPECT_TRUE(in.good() || b.empty()) << "cannot read " << p;
  return b;
}

// Runs one input; on failure, says which file and what.
void replay(const Target& t, const fs::path& file) {
  const std::vector<std::uint8_t> bytes = read_bytes(file);
  try {
    t.fn(bytes.data(), bytes.size());
  } catch (const PropertyViolation& v) {
    ADD_FAILURE() << file << ": property violated: " << v.condition << " (" << v.file << ":" << v.line << ")";
  } catch (const std::exception& e) {
    ADD_FAILURE() << file << ": exception escaped the target: " << e.what();
  } catch (...) {
    ADD_FAILURE() << file << ": non-standard exception escaped the target";
  }
}

class FuzzReplay : public ::testing::TestWithParam<Target> {};

TEST_P(FuzzReplay, SeedCorpus) {
  const std::vector<fs::path> files = files_in(fuzz_dir() / "corpus" / GetParam().name);
  ASSERT_GE(files.size(), 3u) << "every target has a seed corpus";
  for (const auto& f : files) replay(GetParam(), f);
}

TEST_P(FuzzReplay, Regressions) {
  const std::vector<fs::path> files = files_in(fuzz_dir() / "regressions" / GetParam().name);
  if (files.empty()) GTEST_SKIP() << "no regression inputs for " << GetParam().name;
  for (const auto& f : files) replay(GetParam(), f);
}

INSTANTIATE_TEST_SUITE_P(AllTargets, FuzzReplay, ::testing::ValuesIn(kTargets),
                         [](const ::testing::TestParamInfo<Target>& p) { return std::string(p.param.name); });

// The replay can fail: a violated FUZZ_CHECK reaches the test as a PropertyViolation, which no
// target's catch (const std::exception&) can swallow.
TEST(FuzzHarness, ViolatedPropertyIsReported) {
  const auto violating = [] {
    try {
      FUZZ_CHECK(1 + 1 == 3);
    } catch (const std::exception&) {
      ADD_FAILURE() << "a PropertyViolation must not be a std::exception";
    }
  };
  EXPECT_THROW(violating(), PropertyViolation);
}

// The seeds named valid_* are what their name says (so the corpus does not rot when a format
// changes and the fuzzers keep starting from inputs that reach the deep code).
TEST(FuzzCorpus, HscSeedsNamedValidDecode) {
  int n = 0;
  for (const auto& f : files_in(fuzz_dir() / "corpus" / "hsc")) {
    if (f.filename().string().rfind("valid_", 0) != 0) continue;
    const std::vector<std::uint8_t> b = read_bytes(f);
    dualarm::drivers::HscMessageType type{};
    ASSERT_EQ(dualarm::drivers::peek_type(b, type), dualarm::drivers::HscStatus::kOk) << f;
    dualarm::drivers::HscCommand c;
    dualarm::drivers::HscState s;
    const bool ok = type == dualarm::drivers::HscMessageType::kCommand
                        ? dualarm::drivers::decode_command(b, c) == dualarm::drivers::HscStatus::kOk
                        : dualarm::drivers::decode_state(b, s) == dualarm::drivers::HscStatus::kOk;
    EXPECT_TRUE(ok) << f;
    ++n;
  }
  EXPECT_GE(n, 4);
}

TEST(FuzzCorpus, SkeletonSeedsNamedValidDecode) {
  int n = 0;
  for (const auto& f : files_in(fuzz_dir() / "corpus" / "skeleton")) {
    if (f.filename().string().rfind("valid_", 0) != 0) continue;
    const std::vector<std::uint8_t> b = read_bytes(f);
    dualarm::drivers::SkeletonDatagram d;
    EXPECT_EQ(dualarm::drivers::decode_skeleton(b, d), dualarm::drivers::SkeletonStatus::kOk) << f;
    ++n;
  }
  EXPECT_GE(n, 5);  // one per joint set
}

TEST(FuzzCorpus, ConfigSeedsNamedValidLoad) {
  int n = 0;
  for (const char* dir : {"robot_config", "object_config", "target_config"}) {
    for (const auto& f : files_in(fuzz_dir() / "corpus" / dir)) {
      if (f.filename().string().rfind("valid_", 0) != 0) continue;
      const std::vector<std::uint8_t> b = read_bytes(f);
      const std::string text(b.begin(), b.end());
      const std::string d = dir;
      if (d == "robot_config") {
        EXPECT_NO_THROW(static_cast<void>(dualarm::config::parse_robot_yaml(text, "x"))) << f;
      } else if (d == "object_config") {
        EXPECT_NO_THROW(static_cast<void>(dualarm::config::parse_object_yaml(text, "x"))) << f;
      } else {
        EXPECT_NO_THROW(static_cast<void>(dualarm::config::parse_target_yaml(text, "x"))) << f;
      }
      ++n;
    }
  }
  EXPECT_GE(n, 8);
}

}  // namespace
