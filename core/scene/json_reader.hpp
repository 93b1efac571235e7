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

/// Calls f with a reader for each object of the array at key (pointers /key/0, /key/1, ...); each
/// object's unknown keys are errors.
template <class F>
void for_each_object(JsonReader& r, const std::string& key, F f) {
  const auto& v = r.raw(key);
  const std::string ptr = r.pointer_of(key);
  if (!v.is_array()) throw SceneError(r.file(), ptr, "expected an array of objects");
  for (std::size_t i = 0; i < v.size(); ++i) {
    JsonReader item(v[i], r.file(), ptr + "/" + std::to_string(i));
    f(item);
    item.reject_unknown();
  }
}

/// Checks a number parsed from anywhere against [min, max]; throws SceneError naming where.
double checked_number(const nlohmann::json& v, const std::string& file, const std::string& pointer, double min, double max);

}  // namespace echotwin::core
