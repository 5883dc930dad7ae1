// Errors as values. Library code returns Status or Result<T>; only the CLI turns them into
// messages and exit codes. A Status message names what failed (the file, the Vulkan call and its
// VkResult, the bad index) so that it can be shown to a user as it is.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace facexfer {

class Status {
 public:
  Status() = default;  // ok
  static Status error(std::string message) { return Status(std::move(message)); }

  bool ok() const { return !message_.has_value(); }
  explicit operator bool() const { return ok(); }
  const std::string& message() const {
    static const std::string kOk = "ok";
    return message_ ? *message_ : kOk;
  }
  // Prefixes context ("reading foo.obj: ") to an error; ok stays ok.
  Status with_context(const std::string& context) const {
    return ok() ? *this : Status(context + ": " + *message_);
  }

 private:
  explicit Status(std::string m) : message_(std::move(m)) {}
  std::optional<std::string> message_;
};

inline Status ok_status() { return Status(); }
inline Status error(std::string message) { return Status::error(std::move(message)); }

// A value or the Status that says why there is none. Move-only values (Vulkan handles) work.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : v_(std::move(status)) { assert(!std::get<Status>(v_).ok()); }  // NOLINT

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(v_);
  }
  T& value() & { assert(ok()); return std::get<T>(v_); }
  const T& value() const& { assert(ok()); return std::get<T>(v_); }
  T&& value() && { assert(ok()); return std::get<T>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace facexfer

#define FX_CONCAT_INNER(a, b) a##b
#define FX_CONCAT(a, b) FX_CONCAT_INNER(a, b)

// Returns the Status from the enclosing function if `expr` (a Status) is an error.
#define FX_RETURN_IF_ERROR(expr)                         \
  do {                                                   \
    ::facexfer::Status fx_status_ = (expr);              \
    if (!fx_status_.ok()) return fx_status_;             \
  } while (0)

// `FX_ASSIGN_OR_RETURN(auto x, make_x())`: x gets the value, or the function returns the error.
#define FX_ASSIGN_OR_RETURN(lhs, expr) FX_ASSIGN_OR_RETURN_IMPL(FX_CONCAT(fx_result_, __LINE__), lhs, expr)
#define FX_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                             \
  if (!tmp.ok()) return tmp.status();            \
  lhs = std::move(tmp).value()
