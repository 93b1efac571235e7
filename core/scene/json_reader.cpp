#include "core/scene/json_reader.hpp"

#include <sstream>

namespace echotwin::core {

SceneError::SceneError(std::string file, std::string pointer, std::string reason)
    : std::runtime_error(file + ": " + (pointer.empty() ? std::string("/") : pointer) + ": " + reason),
      file_(std::move(file)), pointer_(std::move(pointer)), reason_(std::move(reason)) {}

JsonReader::JsonReader(const nlohmann::json& j, std::string file, std::string pointer)
    : j_(j), file_(std::move(file)), pointer_(std::move(pointer)) {
  if (!j_.is_object()) throw SceneError(file_, pointer_, "expected an object");
}

void JsonReader::reject_unknown() const {
  for (const auto& [key, value] : j_.items()) {
    if (!seen_.count(key)) throw SceneError(file_, pointer_of(key), "unknown key");
  }
}

bool JsonReader::has(const std::string& key) const { return j_.contains(key); }

void JsonReader::fail(const std::string& key, const std::string& reason) const {
  throw SceneError(file_, pointer_of(key), reason);
}

double checked_number(const nlohmann::json& v, const std::string& file, const std::string& pointer, double min, double max) {
  if (!v.is_number()) throw SceneError(file, pointer, "expected a number");
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < min || x > max) {
    std::ostringstream os;
    os << "value " << x << " outside the allowed range [" << min << ", " << max << "]";
    throw SceneError(file, pointer, os.str());
  }
  return x;
}

double JsonReader::number(const std::string& key, double fallback, double min, double max) {
  seen_.insert(key);
  if (!j_.contains(key)) return fallback;
  return checked_number(j_.at(key), file_, pointer_of(key), min, max);
}

double JsonReader::required_number(const std::string& key, double min, double max) {
  if (!j_.contains(key)) fail(key, "required key missing");
  return number(key, 0.0, min, max);
}

std::string JsonReader::string(const std::string& key, const std::string& fallback) {
  seen_.insert(key);
  if (!j_.contains(key)) return fallback;
  const auto& v = j_.at(key);
  if (!v.is_string()) fail(key, "expected a string");
  return v.get<std::string>();
}

bool JsonReader::boolean(const std::string& key, bool fallback) {
  seen_.insert(key);
  if (!j_.contains(key)) return fallback;
  const auto& v = j_.at(key);
  if (!v.is_boolean()) fail(key, "expected true or false");
  return v.get<bool>();
}

const nlohmann::json& JsonReader::raw(const std::string& key) {
  seen_.insert(key);
  if (!j_.contains(key)) fail(key, "required key missing");
  return j_.at(key);
}

JsonReader JsonReader::object(const std::string& key) {
  return JsonReader(raw(key), file_, pointer_of(key));
}

}  // namespace echotwin::core
