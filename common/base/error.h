// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Errors with context. Two kinds, because the command lines map them to different exit
// statuses (docs/formats.md): InputError is bad input or bad usage (exit 2), Error is work that
// failed (exit 1). Both carry the place at fault ("file.ply: vertex 12: ...").

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace sherd {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// Bad input: a corrupt file, an invalid option, a contract violated by a caller's data.
class InputError : public Error {
 public:
  explicit InputError(const std::string& what) : Error(what) {}
};

// A configuration value at fault, named by its dotted key path ("layout.standoff_mm"), so
// whoever read it from a file can point at the file's line.
class ConfigKeyError : public InputError {
 public:
  ConfigKeyError(std::string key, const std::string& what) : InputError(what), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

// A device that failed: names the device (e.g. "camera sim0") and what it did.
class DeviceError : public Error {
 public:
  DeviceError(std::string device, const std::string& what)
      : Error(device + ": " + what), device_(std::move(device)) {}
  const std::string& device() const { return device_; }

 private:
  std::string device_;
};

// Streams its arguments into one string: Cat("vertex ", i, " is NaN").
template <typename... Args>
std::string Cat(const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  return out.str();
}

}  // namespace sherd

// Checks a precondition of the caller; throws InputError naming the expression.
#define SHERD_CHECK_INPUT(cond, ...)                                          \
  do {                                                                        \
    if (!(cond)) throw ::sherd::InputError(::sherd::Cat(__VA_ARGS__));        \
  } while (0)
