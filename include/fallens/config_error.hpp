#pragma once
// The one error type of the configuration edge (scene and ensemble files). It names where the
// problem is, so a user can go straight to it: what() is exactly "FILE:LINE: KEY: REASON",
// e.g. "scene.yaml:7: contacts.eps: must be in [0, 1], got 1.2". LINE is 1-based; 0 means the
// file as a whole (it could not be opened), and what() is then "FILE: REASON". The CLI maps
// this error to exit code 2.
#include <stdexcept>
#include <string>

namespace fallens {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, std::string key, std::string reason)
      : std::runtime_error(line > 0 ? file + ":" + std::to_string(line) + ": " + key + ": " + reason
                                    : file + ": " + reason),
        file_(std::move(file)),
        line_(line),
        key_(std::move(key)),
        reason_(std::move(reason)) {}

  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] int line() const { return line_; }
  // The dotted key path inside the document, e.g. "walls.left.strips[0].y_s_d".
  [[nodiscard]] const std::string& key() const { return key_; }
  [[nodiscard]] const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
  std::string reason_;
};

}  // namespace fallens
