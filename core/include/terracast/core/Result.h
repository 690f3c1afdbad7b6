#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace terracast {

/// A value or one clear error message naming the file and what is wrong
/// ("N44E008.hgt: not a raster GDAL can read"). Nothing in io/ or gpu/ throws past its API.
template <typename T>
class Result {
  public:
    Result(T value) : _v(std::move(value)) {}
    static Result failure(std::string message) { return Result(Error{std::move(message)}); }

    bool ok() const { return _v.index() == 0; }
    explicit operator bool() const { return ok(); }
    T& value() & { return std::get<0>(_v); }
    const T& value() const& { return std::get<0>(_v); }
    T&& value() && { return std::get<0>(std::move(_v)); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    const std::string& error() const { return std::get<1>(_v).message; }

  private:
    struct Error {
        std::string message;
    };
    explicit Result(Error e) : _v(std::move(e)) {}
    std::variant<T, Error> _v;
};

/// Result of an operation that has no value.
struct Done {};
using Status = Result<Done>;
inline Status success() { return Status(Done{}); }

}  // namespace terracast
