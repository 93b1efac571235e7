#pragma once
// Strict reading of a JSON object for configuration files: every key is declared, unknown keys
// and wrong types throw SceneError naming the file, the JSON pointer and the reason.

#include <cmath>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "core/scene/scene.hpp"

namespace echotwin::core {

class JsonReader {
 public:
  JsonReader(const nlohmann::json& j, std::string file, std::string pointer);

  /// Throws if the object has any key that was not read (call after reading all known keys).
  void reject_unknown() const;
  bool has(const std::string& key) const;

  double number(const std::string& key, double fallback, double min, double max);
  double required_number(const std::string& key, double min, double max);
  std::string string(const std::string& key, const std::string& fallback);
  bool boolean(const std::string& key, bool fallback);
  /// The value at key (must exist, any type); marks it as read.
  const nlohmann::json& raw(const std::string& key);
  JsonReader object(const std::string& key);

  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;
  std::string pointer_of(const std::string& key) const { return pointer_ + "/" + key; }
  const std::string& file() const { return file_; }

 private:
  const nlohmann::json& j_;
  std::string file_;
  std::string pointer_;
  std::set<std::string> seen_;
};

/// Checks a number parsed from anywhere against [min, max]; throws SceneError naming where.
double checked_number(const nlohmann::json& v, const std::string& file, const std::string& pointer, double min, double max);

}  // namespace echotwin::core
