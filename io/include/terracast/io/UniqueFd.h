#pragma once

#include <utility>

#include <unistd.h>

namespace terracast::io {

/// An owned file descriptor, closed on destruction. Move-only.
class UniqueFd {
  public:
    UniqueFd() = default;
    explicit UniqueFd(int fd) : _fd(fd) {}
    UniqueFd(UniqueFd&& other) noexcept : _fd(std::exchange(other._fd, -1)) {}
    UniqueFd& operator=(UniqueFd&& other) noexcept {
        if (this != &other) {
            reset();
            _fd = std::exchange(other._fd, -1);
        }
        return *this;
    }
    ~UniqueFd() { reset(); }
    int get() const { return _fd; }
    explicit operator bool() const { return _fd >= 0; }
    int release() { return std::exchange(_fd, -1); }
    /// Closes the descriptor; returns close(2)'s result (0 when there was none).
    int reset() { return _fd >= 0 ? ::close(std::exchange(_fd, -1)) : 0; }

  private:
    int _fd = -1;
};

}  // namespace terracast::io
