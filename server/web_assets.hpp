#pragma once
// The browser console's files (clients/web/), embedded in the binary at build time by
// clients/web/embed.cmake: the daemon serves them itself, with no files beside it and no network.

#include <span>
#include <string_view>

namespace echotwin::server {

struct WebAsset {
  std::string_view path;          ///< URL path, "/index.html"
  std::string_view content_type;  ///< "text/html; charset=utf-8"
  std::string_view body;
};

/// Every embedded file, sorted by path (generated: build/.../server/web_assets.cpp).
std::span<const WebAsset> web_assets();

}  // namespace echotwin::server
