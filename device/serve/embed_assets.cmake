# SPDX-License-Identifier: GPL-3.0-or-later
# Writes OUT, a C++ file holding the page's files as raw string literals (PageAssets()).
set(body "// Generated from device/serve/www by embed_assets.cmake; do not edit.\n#include \"device/serve/page_assets.h\"\n\nnamespace sherd::serve {\n\nconst std::vector<PageAsset>& PageAssets() {\n  static const std::vector<PageAsset> assets = {\n")
foreach(entry IN ITEMS "index.html|/|text/html; charset=utf-8" "app.js|/app.js|text/javascript; charset=utf-8"
                       "viewer.js|/viewer.js|text/javascript; charset=utf-8" "style.css|/style.css|text/css; charset=utf-8")
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 file)
  list(GET parts 1 url)
  list(GET parts 2 type)
  file(READ "${WWW}/${file}" text)
  string(APPEND body "      {\"${url}\", \"${type}\", R\"sherd_asset(${text})sherd_asset\"},\n")
endforeach()
string(APPEND body "  };\n  return assets;\n}\n\n}  // namespace sherd::serve\n")
file(WRITE "${OUT}.tmp" "${body}")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
