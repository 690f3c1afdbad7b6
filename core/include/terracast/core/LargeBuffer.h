#pragma once
// Large buffers that are filled at once: a std::vector whose pages the kernel may
// back with transparent huge pages (madvise; Linux's default mode on Debian), so a
// buffer of hundreds of megabytes costs a few hundred page faults, not hundreds of
// thousands (each one expensive on a virtual machine).

#include <cstddef>
#include <vector>

namespace terracast {

namespace detail {
/// Asks for huge pages over the 2 MiB-aligned interior of [data, data + bytes);
/// a hint only (nothing happens where the kernel does not offer them).
void adviseHugePages(void* data, std::size_t bytes);
}  // namespace detail

/// `count` copies of `value`, in a buffer advised for huge pages before it is
/// written.
template <class T>
std::vector<T> largeBuffer(std::size_t count, const T& value) {
    std::vector<T> v;
    v.reserve(count);
    detail::adviseHugePages(v.data(), count * sizeof(T));
    v.assign(count, value);
    return v;
}

}  // namespace terracast
