#pragma once
// Errors raised at the boundaries (files, devices, YAML, command line). Every message says
// what went wrong and where: the file and line, the field, the stream and time.
#include <cstddef>
#include <stdexcept>
#include <string>

namespace efio {

/// Base of every error efio throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file that cannot be opened, read or parsed. `line` is 1-based, 0 when not applicable.
class FileError : public Error {
 public:
  FileError(std::string file, std::size_t line, const std::string& what)
      : Error(format(file, line, what)), file_(std::move(file)), line_(line) {}
  FileError(std::string file, const std::string& what) : FileError(std::move(file), 0, what) {}

  const std::string& file() const noexcept { return file_; }
  std::size_t line() const noexcept { return line_; }

 private:
  static std::string format(const std::string& file, std::size_t line, const std::string& what) {
    return line > 0 ? file + ":" + std::to_string(line) + ": " + what : file + ": " + what;
  }
  std::string file_;
  std::size_t line_;
};

/// A calibration file whose content is invalid: names the file and the field.
class CalibrationError : public Error {
 public:
  CalibrationError(std::string file, std::string field, const std::string& what)
      : Error(file + ": field '" + field + "': " + what),
        file_(std::move(file)),
        field_(std::move(field)) {}

  const std::string& file() const noexcept { return file_; }
  const std::string& field() const noexcept { return field_; }

 private:
  std::string file_;
  std::string field_;
};

/// Measurements that violate the stream contract (order, NaN, missing stream).
class DataError : public Error {
 public:
  using Error::Error;
};

/// An invalid parameter or command-line option.
class ConfigError : public Error {
 public:
  using Error::Error;
};

/// A device (camera over USB) that is missing, refuses access or fails mid-stream.
class DeviceError : public Error {
 public:
  using Error::Error;
};

}  // namespace efio
