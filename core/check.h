#pragma once
/// Always-on invariant checks (docs/design.md §1): a failed check is a bug, so it prints the file,
/// line and condition and aborts. Expected failures (I/O, parse errors) use Result<T>.

#include <cstdio>
#include <cstdlib>

#define XIRAY_CHECK(cond)                                                              \
  do {                                                                                 \
    if (!(cond)) {                                                                     \
      std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);    \
      std::abort();                                                                    \
    }                                                                                  \
  } while (false)

#ifdef NDEBUG
#define XIRAY_DCHECK(cond) \
  do {                     \
  } while (false)
#else
#define XIRAY_DCHECK(cond) XIRAY_CHECK(cond)
#endif
