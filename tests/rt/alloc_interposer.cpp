// The allocation and lock interposer (see alloc_interposer.hpp). Everything here is defined in the
// test executable, which comes first in the dynamic linker's lookup order: references from
// libstdc++, libc and every other library bind to these definitions.
#include "alloc_interposer.hpp"

#include <Eigen/Core>

#include <dlfcn.h>
#include <execinfo.h>
#include <malloc.h>
#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <new>

// ASan (and LSan) own malloc & co. under the sanitizers: replacing them there would bypass ASan's
// allocator and break its shadow-memory bookkeeping. So under ASan only operator new/delete and
// the mutex hooks are ours; operator new forwards to ASan's malloc, which still finds heap errors.
// The Release build replaces everything.
#if defined(DUALARM_SANITIZE) || defined(__SANITIZE_ADDRESS__)
#define DUALARM_RT_REPLACE_MALLOC 0
#else
#define DUALARM_RT_REPLACE_MALLOC 1
#endif

#if DUALARM_RT_REPLACE_MALLOC
// glibc's own allocator under its exported internal names (GLIBC_2.2.5): forwarding here keeps
// one heap, so blocks from un-replaced glibc entry points (strdup, valloc...) free normally.
extern "C" {
void* __libc_malloc(std::size_t size) noexcept;
void __libc_free(void* ptr) noexcept;
void* __libc_calloc(std::size_t count, std::size_t size) noexcept;
void* __libc_realloc(void* ptr, std::size_t size) noexcept;
void* __libc_memalign(std::size_t alignment, std::size_t size) noexcept;
}
#endif

namespace {

// Plain thread-locals of trivial types: constant-initialized, local-exec TLS in the executable, so
// touching them inside malloc never allocates or calls __tls_get_addr.
struct RawCounts {
  std::uint64_t malloc_calls;
  std::uint64_t free_calls;
  std::uint64_t new_calls;
  std::uint64_t delete_calls;
  std::uint64_t mutex_locks;
};
thread_local RawCounts t_counts;
thread_local bool t_tracking = false;
thread_local bool t_in_hook = false;  // inside our own bookkeeping (backtrace, dlsym): not counted

// The first counted event of the process, with its backtrace, in static storage.
constexpr int kMaxFrames = 48;
struct FirstEvent {
  std::atomic<bool> taken{false};
  std::atomic<bool> ready{false};
  const char* kind = nullptr;
  int depth = 0;
  void* frames[kMaxFrames];
};
FirstEvent g_first;

void count(std::uint64_t RawCounts::*field, const char* kind) noexcept {
  if (!t_tracking || t_in_hook) return;
  ++(t_counts.*field);
  if (!g_first.taken.load(std::memory_order_relaxed) && !g_first.taken.exchange(true)) {
    t_in_hook = true;  // backtrace() is warmed up at start-up; any allocation it makes is ours
    g_first.depth = backtrace(g_first.frames, kMaxFrames);
    g_first.kind = kind;
    g_first.ready.store(true, std::memory_order_release);
    t_in_hook = false;
  }
}

// The real pthread_mutex_lock / trylock: the next definition after ours (libc's, or ASan's
// interceptor under ASan), resolved at start-up, or on first use if a lock comes earlier.
using MutexFn = int (*)(pthread_mutex_t*);
std::atomic<MutexFn> g_real_lock{nullptr};
std::atomic<MutexFn> g_real_trylock{nullptr};

MutexFn next_symbol(const char* name) noexcept {
  void* sym = dlsym(RTLD_NEXT, name);
  MutexFn fn = nullptr;
  static_assert(sizeof fn == sizeof sym);
  std::memcpy(&fn, &sym, sizeof fn);  // object to function pointer without a cast warning
  return fn;
}

void resolve_mutex_functions() noexcept {
  // dlsym may call calloc (its dlerror buffer): with malloc replaced that goes straight to
  // __libc_calloc, and t_in_hook keeps it out of the counts and out of the first-event capture.
  // A lock taken from inside dlsym itself would find t_in_hook set and no real function yet:
  // glibc 2.36's dlsym takes only rtld's internal locks, so that cannot happen; if it ever did,
  // we abort loudly below rather than recurse.
  const bool was_in_hook = t_in_hook;
  t_in_hook = true;
  if (g_real_lock.load(std::memory_order_acquire) == nullptr)
    g_real_lock.store(next_symbol("pthread_mutex_lock"), std::memory_order_release);
  if (g_real_trylock.load(std::memory_order_acquire) == nullptr)
    g_real_trylock.store(next_symbol("pthread_mutex_trylock"), std::memory_order_release);
  t_in_hook = was_in_hook;
}

[[noreturn]] void die(const char* message) noexcept {
  const ssize_t ignored = write(STDERR_FILENO, message, std::strlen(message));
  static_cast<void>(ignored);
  std::abort();
}

MutexFn real(std::atomic<MutexFn>& slot) noexcept {
  MutexFn fn = slot.load(std::memory_order_acquire);
  if (fn == nullptr) {
    if (t_in_hook) die("alloc_interposer: pthread_mutex_lock called while resolving it\n");
    resolve_mutex_functions();
    fn = slot.load(std::memory_order_acquire);
    if (fn == nullptr) die("alloc_interposer: dlsym(RTLD_NEXT, pthread_mutex_lock) failed\n");
  }
  return fn;
}

__attribute__((constructor(101))) void interposer_init() noexcept {
  resolve_mutex_functions();
  // backtrace() loads libgcc_s (which allocates) on its first call: do that now, not in a hook.
  void* frames[4];
  t_in_hook = true;
  static_cast<void>(backtrace(frames, 4));
  t_in_hook = false;
}

// Storage behind operator new / delete.
void* raw_malloc(std::size_t size) noexcept {
#if DUALARM_RT_REPLACE_MALLOC
  return __libc_malloc(size);
#else
  return std::malloc(size);
#endif
}

void* raw_aligned(std::size_t alignment, std::size_t size) noexcept {
#if DUALARM_RT_REPLACE_MALLOC
  return __libc_memalign(alignment, size);
#else
  // posix_memalign, not aligned_alloc: ASan's aligned_alloc insists on size % alignment == 0.
  void* p = nullptr;
  return posix_memalign(&p, alignment < sizeof(void*) ? sizeof(void*) : alignment, size) == 0 ? p : nullptr;
#endif
}

void raw_free(void* ptr) noexcept {
#if DUALARM_RT_REPLACE_MALLOC
  __libc_free(ptr);
#else
  std::free(ptr);
#endif
}

void* new_impl(std::size_t size, std::size_t alignment) {
  count(&RawCounts::new_calls, "operator new");
  if (size == 0) size = 1;
  while (true) {
    void* p = alignment == 0 ? raw_malloc(size) : raw_aligned(alignment, size);
    if (p != nullptr) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}

void* new_nothrow(std::size_t size, std::size_t alignment) noexcept {
  try {
    return new_impl(size, alignment);
  } catch (...) {
    return nullptr;
  }
}

void delete_impl(void* ptr) noexcept {
  count(&RawCounts::delete_calls, "operator delete");
  raw_free(ptr);
}

std::size_t align_of(std::align_val_t a) noexcept { return static_cast<std::size_t>(a); }

}  // namespace

// ---------------------------------------------------------------------------------------------
// malloc & co. (not under ASan).
#if DUALARM_RT_REPLACE_MALLOC
extern "C" {

void* malloc(std::size_t size) noexcept {
  count(&RawCounts::malloc_calls, "malloc");
  return __libc_malloc(size);
}

void free(void* ptr) noexcept {
  count(&RawCounts::free_calls, "free");
  __libc_free(ptr);
}

void* calloc(std::size_t n, std::size_t size) noexcept {
  count(&RawCounts::malloc_calls, "calloc");
  return __libc_calloc(n, size);
}

void* realloc(void* ptr, std::size_t size) noexcept {
  count(&RawCounts::malloc_calls, "realloc");
  return __libc_realloc(ptr, size);
}

void* reallocarray(void* ptr, std::size_t n, std::size_t size) noexcept {
  count(&RawCounts::malloc_calls, "reallocarray");
  std::size_t bytes = 0;
  if (__builtin_mul_overflow(n, size, &bytes)) {
    errno = ENOMEM;
    return nullptr;
  }
  return __libc_realloc(ptr, bytes);
}

void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  count(&RawCounts::malloc_calls, "aligned_alloc");
  return __libc_memalign(alignment, size);
}

void* memalign(std::size_t alignment, std::size_t size) noexcept {
  count(&RawCounts::malloc_calls, "memalign");
  return __libc_memalign(alignment, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  count(&RawCounts::malloc_calls, "posix_memalign");
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}

}  // extern "C"
#endif

// ---------------------------------------------------------------------------------------------
// pthread_mutex_lock / trylock (std::mutex, std::lock_guard... all end here).
extern "C" {

int pthread_mutex_lock(pthread_mutex_t* mutex) noexcept {
  count(&RawCounts::mutex_locks, "pthread_mutex_lock");
  return real(g_real_lock)(mutex);
}

int pthread_mutex_trylock(pthread_mutex_t* mutex) noexcept {
  count(&RawCounts::mutex_locks, "pthread_mutex_trylock");
  return real(g_real_trylock)(mutex);
}

}  // extern "C"

// ---------------------------------------------------------------------------------------------
// Global operator new / delete, every replaceable form.
void* operator new(std::size_t size) { return new_impl(size, 0); }
void* operator new[](std::size_t size) { return new_impl(size, 0); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return new_nothrow(size, 0); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return new_nothrow(size, 0); }
void* operator new(std::size_t size, std::align_val_t a) { return new_impl(size, align_of(a)); }
void* operator new[](std::size_t size, std::align_val_t a) { return new_impl(size, align_of(a)); }
void* operator new(std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return new_nothrow(size, align_of(a));
}
void* operator new[](std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  return new_nothrow(size, align_of(a));
}

void operator delete(void* p) noexcept { delete_impl(p); }
void operator delete[](void* p) noexcept { delete_impl(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete(void* p, std::size_t) noexcept { delete_impl(p); }
void operator delete[](void* p, std::size_t) noexcept { delete_impl(p); }
void operator delete(void* p, std::align_val_t) noexcept { delete_impl(p); }
void operator delete[](void* p, std::align_val_t) noexcept { delete_impl(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { delete_impl(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { delete_impl(p); }

// ---------------------------------------------------------------------------------------------
namespace dualarm::rt_test {
namespace {
AllocationCounts snapshot() noexcept {
  AllocationCounts c;
  c.malloc_calls = t_counts.malloc_calls;
  c.free_calls = t_counts.free_calls;
  c.new_calls = t_counts.new_calls;
  c.delete_calls = t_counts.delete_calls;
  c.mutex_locks = t_counts.mutex_locks;
  return c;
}
}  // namespace

bool malloc_interposed() noexcept { return DUALARM_RT_REPLACE_MALLOC != 0; }

bool mutex_interposed() noexcept {
  return g_real_lock.load(std::memory_order_acquire) != nullptr &&
         g_real_trylock.load(std::memory_order_acquire) != nullptr;
}

void start_tracking() noexcept {
  t_counts = RawCounts{};
  t_tracking = true;
}

AllocationCounts stop_tracking() noexcept {
  t_tracking = false;
  return snapshot();
}

AllocationCounts tracked_counts() noexcept { return snapshot(); }

bool tracking() noexcept { return t_tracking; }

void reset_first_event() noexcept {
  g_first.ready.store(false, std::memory_order_relaxed);
  g_first.kind = nullptr;
  g_first.depth = 0;
  g_first.taken.store(false, std::memory_order_release);
}

bool has_first_event() noexcept { return g_first.ready.load(std::memory_order_acquire); }

void print_first_event(std::FILE* out) noexcept {
  if (!has_first_event()) {
    std::fprintf(out, "alloc_interposer: no counted event\n");
    return;
  }
  std::fprintf(out, "alloc_interposer: first counted event: %s; backtrace:\n", g_first.kind);
  std::fflush(out);
  backtrace_symbols_fd(g_first.frames, g_first.depth, fileno(out));
}

ScopedAllocationTracking::ScopedAllocationTracking() noexcept {
#ifdef EIGEN_RUNTIME_NO_MALLOC
  eigen_malloc_was_allowed_ = Eigen::internal::is_malloc_allowed();
  Eigen::internal::set_is_malloc_allowed(false);
#endif
  start_tracking();
}

ScopedAllocationTracking::~ScopedAllocationTracking() { stop(); }

AllocationCounts ScopedAllocationTracking::stop() noexcept {
  if (active_) {
    final_ = stop_tracking();
    active_ = false;
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(eigen_malloc_was_allowed_);
#endif
  }
  return final_;
}

AllocationCounts ScopedAllocationTracking::counts() const noexcept { return active_ ? tracked_counts() : final_; }

}  // namespace dualarm::rt_test
