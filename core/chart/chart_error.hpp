#pragma once
// A chart file that cannot be used: names the path and the reason. Thrown at load time only
// (configuration, DESIGN §6); make_chart_stack turns it into a SceneError naming the scene key.

#include <stdexcept>
#include <string>

namespace echotwin::core {

class ChartError : public std::runtime_error {
 public:
  ChartError(std::string path, std::string reason)
      : std::runtime_error(path + ": " + reason), path_(std::move(path)), reason_(std::move(reason)) {}
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string path_, reason_;
};

}  // namespace echotwin::core
