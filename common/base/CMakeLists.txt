# SPDX-License-Identifier: GPL-3.0-or-later
# Errors, files written whole, JSON read with errors that name the key, progress: what every
# other layer uses.
sherd_library(sherd_base SOURCES file_util.cc json_util.cc progress.cc memory.cc
  PUBLIC nlohmann_json::nlohmann_json)
