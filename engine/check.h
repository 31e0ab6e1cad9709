// Two kinds of failure:
//  - bad input is reported by scene validation as one line naming the key (scene.h, ValidationError);
//  - a broken invariant inside the engine is a bug or a numerical breakdown: IMPULSE_CHECK throws
//    InvariantError with the expression and the values involved, so the run stops with exit code 1
//    and whatever was written so far stays valid.
#pragma once
#include <sstream>
#include <stdexcept>
#include <string>

namespace impulse {

// Raised when an invariant of the simulation breaks (overlap, leak, non-finite state, stall).
class InvariantError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Raised when the simulated clock stops advancing (inelastic collapse without regularisation).
class StallError : public InvariantError {
public:
    using InvariantError::InvariantError;
};

namespace detail {
template <class A, class B>
[[noreturn]] void check_failed(const char* expr, const char* file, int line, const A& a,
                               const B& b) {
    std::ostringstream os;
    os.precision(17);
    os << "invariant " << expr << " failed (" << a << " vs " << b << ") at " << file << ":" << line;
    throw InvariantError(os.str());
}
}  // namespace detail

}  // namespace impulse

// IMPULSE_CHECK_OP(a, op, b): always on (cheap comparisons at rare points or once per event,
// never per neighbour).
#define IMPULSE_CHECK_OP(a, op, b)                                                      \
    do {                                                                                \
        const auto& impulse_a_ = (a);                                                   \
        const auto& impulse_b_ = (b);                                                   \
        if (!(impulse_a_ op impulse_b_))                                                \
            ::impulse::detail::check_failed(#a " " #op " " #b, __FILE__, __LINE__, impulse_a_, \
                                            impulse_b_);                                \
    } while (0)
