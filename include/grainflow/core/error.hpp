#pragma once
#include <cmath>
#include <fmt/format.h>
#include <stdexcept>
#include <string>
#include <string_view>

namespace grainflow {

/// Bad input or an impossible set-up. The message names the value, the allowed range and the fix.
class error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A run that had to stop (a particle left the column, a value became non-finite, ...).
class run_error : public error {
public:
    using error::error;
};

namespace detail {
template <class... Args>
[[noreturn]] void fail(fmt::format_string<Args...> f, Args&&... args) {
    throw error(fmt::format(f, std::forward<Args>(args)...));
}
}  // namespace detail

/// Checks that `value` is finite and > 0; `what` names it in the message.
inline void require_positive(std::string_view what, double value, std::string_view fix = {}) {
    if (!(std::isfinite(value) && value > 0.0))
        detail::fail("{} = {} is out of range: it must be a finite number > 0{}{}", what, value,
                     fix.empty() ? "" : ". ", fix);
}

/// Checks lo <= value <= hi (or lo < value when `open_low`).
inline void require_in_range(std::string_view what, double value, double lo, double hi, bool open_low = false,
                             std::string_view fix = {}) {
    const bool ok = std::isfinite(value) && (open_low ? value > lo : value >= lo) && value <= hi;
    if (!ok)
        detail::fail("{} = {} is out of range: it must lie in {}{}, {}]{}{}", what, value, open_low ? "(" : "[",
                     lo, hi, fix.empty() ? "" : ". ", fix);
}

}  // namespace grainflow
