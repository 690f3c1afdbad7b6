#pragma once
// Invariant checks: a broken invariant is a bug, not bad data. Bad data is
// reported as a value (Result<T>, terracast/core/Result.h); these abort with both
// values.

#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace terracast::detail {
[[noreturn]] inline void checkFailed(const char* file, int line, const char* expr,
                                     const std::string& values) {
    std::fprintf(stderr, "terracast: internal error at %s:%d: CHECK(%s) failed%s%s\n", file, line,
                 expr, values.empty() ? "" : ": ", values.c_str());
    std::abort();
}
template <typename A, typename B>
std::string formatPair(const A& a, const B& b) {
    std::ostringstream s;
    s << a << " vs " << b;
    return s.str();
}
}  // namespace terracast::detail

#define TERRACAST_CHECK(cond)                                                         \
    do {                                                                              \
        if (!(cond)) ::terracast::detail::checkFailed(__FILE__, __LINE__, #cond, ""); \
    } while (0)

#define TERRACAST_CHECK_OP(a, op, b)                                                             \
    do {                                                                                         \
        const auto& checkA_ = (a);                                                               \
        const auto& checkB_ = (b);                                                               \
        if (!(checkA_ op checkB_))                                                               \
            ::terracast::detail::checkFailed(__FILE__, __LINE__, #a " " #op " " #b,              \
                                             ::terracast::detail::formatPair(checkA_, checkB_)); \
    } while (0)

#define TERRACAST_CHECK_LT(a, b) TERRACAST_CHECK_OP(a, <, b)
#define TERRACAST_CHECK_LE(a, b) TERRACAST_CHECK_OP(a, <=, b)
#define TERRACAST_CHECK_EQ(a, b) TERRACAST_CHECK_OP(a, ==, b)
#define TERRACAST_CHECK_GE(a, b) TERRACAST_CHECK_OP(a, >=, b)

// Debug-only variants for per-ray loops.
#ifdef NDEBUG
#define TERRACAST_DCHECK(cond) ((void)0)
#define TERRACAST_DCHECK_LT(a, b) ((void)0)
#define TERRACAST_DCHECK_LE(a, b) ((void)0)
#else
#define TERRACAST_DCHECK(cond) TERRACAST_CHECK(cond)
#define TERRACAST_DCHECK_LT(a, b) TERRACAST_CHECK_LT(a, b)
#define TERRACAST_DCHECK_LE(a, b) TERRACAST_CHECK_LE(a, b)
#endif
