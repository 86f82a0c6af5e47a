// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The page's files (www/), compiled into the program: no build step, nothing to install.

#include <string_view>
#include <vector>

namespace sherd::serve {

struct PageAsset {
  std::string_view path;  // "/", "/app.js", ...
  std::string_view content_type;
  std::string_view body;
};

const std::vector<PageAsset>& PageAssets();

}  // namespace sherd::serve
