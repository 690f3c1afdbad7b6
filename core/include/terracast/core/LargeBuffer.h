#pragma once
// Large buffers that are filled at once: a std::vector whose pages the kernel may
// back with transparent huge pages (madvise; Linux's default mode on Debian), so a
// buffer of hundreds of megabytes costs a few hundred page faults, not hundreds of
// thousands (each one expensive on a virtual machine), and whose pages are faulted
// in by all cores before the one thread that fills it writes them.

#include <cstddef>
#include <vector>

namespace terracast {

namespace detail {
/// Asks for huge pages over the 2 MiB-aligned interior of [data, data + bytes)
/// (4 MiB or more), then has the kernel fault the range's pages in (64 KiB or
/// more), in parallel pieces; hints only (nothing happens where the kernel does not
/// offer them).
void prepareLargeBuffer(void* data, std::size_t bytes);
}  // namespace detail

/// `count` copies of `value`, in a buffer prepared (prepareLargeBuffer) before it
/// is written.
template <class T>
std::vector<T> largeBuffer(std::size_t count, const T& value) {
    std::vector<T> v;
    v.reserve(count);
    detail::prepareLargeBuffer(v.data(), count * sizeof(T));
    v.assign(count, value);
    return v;
}

}  // namespace terracast
