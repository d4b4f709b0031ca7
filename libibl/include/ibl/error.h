// Result<T>: a value or a one-line error message (the library's only error
// mechanism; the CLI maps it to an exit code).
#pragma once
#include <string>
#include <utility>
#include <variant>

namespace ibl {

struct Error {
    std::string message;  // one line, names the file and the problem
};

template <class T>
class [[nodiscard]] Result {
public:
    Result(T value) : v_(std::move(value)) {}
    Result(Error e) : v_(std::move(e)) {}
    bool ok() const { return v_.index() == 0; }
    explicit operator bool() const { return ok(); }
    T& value() & { return std::get<0>(v_); }
    const T& value() const& { return std::get<0>(v_); }
    T&& value() && { return std::get<0>(std::move(v_)); }
    T* operator->() { return &std::get<0>(v_); }
    const T* operator->() const { return &std::get<0>(v_); }
    T& operator*() & { return std::get<0>(v_); }
    const Error& error() const { return std::get<1>(v_); }

private:
    std::variant<T, Error> v_;
};

struct Ok {};
using Status = Result<Ok>;
inline Status okStatus() { return Ok{}; }
inline Error makeError(std::string msg) { return Error{std::move(msg)}; }

}  // namespace ibl
