#pragma once
/// @file One fuzz target body, two builds (docs/fuzzing.md).
///
///   DUALARM_FUZZ_TARGET(fuzz_hsc) { ... data, size ... }
///
/// defines `void dualarm::fuzz::fuzz_hsc(const std::uint8_t* data, std::size_t size)`.
///  - Built with DUALARM_LIBFUZZER (clang, -fsanitize=fuzzer: scripts/fuzz.sh) it also defines
///    LLVMFuzzerTestOneInput, so each source is one libFuzzer executable. A violated property
///    (FUZZ_CHECK) prints itself and aborts: libFuzzer reports a crash and keeps the input.
///  - Built normally (GCC), every target links into dualarm_fuzz_replay_tests, which feeds every
///    file of tests/fuzz/corpus/<target>/ and tests/fuzz/regressions/<target>/ through the same
///    function. A violated property throws PropertyViolation (deliberately not a std::exception,
///    so that no target's own catch (const std::exception&) can swallow it); the test reports it
///    with the file name.
/// Targets assert properties (round trips, counters, differential checks against a reference),
/// not only "does not crash".

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>

namespace dualarm::fuzz {

using TargetFn = void (*)(const std::uint8_t* data, std::size_t size);

/// A property a target checks was violated (replay build only).
struct PropertyViolation {
  const char* condition;
  const char* file;
  int line;
};

[[noreturn]] inline void property_failed(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "fuzz property violated: %s (%s:%d)\n", condition, file, line);
#if defined(DUALARM_LIBFUZZER)
  std::abort();
#else
  throw PropertyViolation{condition, file, line};
#endif
}

/// Reads the fuzz input front to back; past the end every read gives zeros (so any input is a
/// complete, deterministic description of a run).
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}

  [[nodiscard]] bool empty() const noexcept { return pos_ >= size_; }
  [[nodiscard]] std::size_t remaining() const noexcept { return empty() ? 0 : size_ - pos_; }

  std::uint8_t u8() noexcept { return pos_ < size_ ? data_[pos_++] : std::uint8_t{0}; }
  std::uint16_t u16() noexcept {
    const auto hi = static_cast<std::uint16_t>(u8() << 8);
    return static_cast<std::uint16_t>(hi | u8());
  }
  std::uint32_t u32() noexcept {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v = (v << 8) | u8();
    return v;
  }
  std::uint64_t u64() noexcept {
    const std::uint64_t hi = u32();
    return (hi << 32) | u32();
  }
  /// Any bit pattern, NaN and Inf included.
  double f64() noexcept {
    const std::uint64_t bits = u64();
    double v = 0.0;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  /// The next n bytes (fewer at the end of the input).
  std::span<const std::uint8_t> bytes(std::size_t n) noexcept {
    const std::size_t k = n < remaining() ? n : remaining();
    const std::span<const std::uint8_t> s(data_ + pos_, k);
    pos_ += k;
    return s;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace dualarm::fuzz

#define FUZZ_CHECK(cond)                                                      \
  do {                                                                        \
    if (!(cond)) ::dualarm::fuzz::property_failed(#cond, __FILE__, __LINE__); \
  } while (false)

#if defined(DUALARM_LIBFUZZER)
#define DUALARM_FUZZ_TARGET(name)                                                     \
  namespace dualarm::fuzz {                                                           \
  void name(const std::uint8_t* data, std::size_t size);                              \
  }                                                                                   \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { \
    ::dualarm::fuzz::name(data, size);                                                \
    return 0;                                                                         \
  }                                                                                   \
  void dualarm::fuzz::name(const std::uint8_t* data, std::size_t size)
#else
#define DUALARM_FUZZ_TARGET(name)                        \
  namespace dualarm::fuzz {                              \
  void name(const std::uint8_t* data, std::size_t size); \
  }                                                      \
  void dualarm::fuzz::name(const std::uint8_t* data, std::size_t size)
#endif
