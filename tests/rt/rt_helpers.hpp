#pragma once
// Helpers the real-time-safety tests share (one executable, compiled as unity batches, so each
// helper exists once, here).
#include "alloc_interposer.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>

namespace dualarm::rt_test {

/// "{malloc M, free F, new N, delete D, mutex L}", for failure messages.
inline std::string counts_text(const AllocationCounts& c) {
  return "{malloc " + std::to_string(c.malloc_calls) + ", free " + std::to_string(c.free_calls) + ", new " +
         std::to_string(c.new_calls) + ", delete " + std::to_string(c.delete_calls) + ", mutex " +
         std::to_string(c.mutex_locks) + "}";
}

/// Found by ADL (so not in an unnamed namespace) for the failure messages.
inline std::ostream& operator<<(std::ostream& os, const AllocationCounts& c) { return os << counts_text(c); }

/// Keeps the compiler from eliding an allocation whose result is otherwise unused (GCC removes
/// new/delete and malloc/free pairs it can see through).
inline void escape(const void* p) { asm volatile("" : : "g"(p) : "memory"); }

/// Expects no counted event; on failure also prints where the first one came from (resolve with
/// addr2line).
inline void expect_clean(const AllocationCounts& c, const char* what) {
  EXPECT_TRUE(c.clean()) << what << ": " << counts_text(c);
  if (!c.clean()) print_first_event(stderr);
}

/// A CSV path of this process in the temporary directory.
inline std::filesystem::path temp_csv(const char* name) {
  return std::filesystem::temp_directory_path() / ("dualarm_rt_" + std::to_string(::getpid()) + "_" + name + ".csv");
}

/// Lines in a text file.
inline std::size_t count_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  std::string line;
  while (std::getline(in, line)) ++n;
  return n;
}

}  // namespace dualarm::rt_test
