# SPDX-License-Identifier: GPL-3.0-or-later
# `sherd-scan serve`: the rig's web page and JSON API. cpp-httplib (Debian's libcpp-httplib-dev):
# a small, threaded HTTP/1.1 server with request limits, in one header and a little library,
# enough for one page and a few clients on a lab network; nothing heavier is needed on the board.
set(www ${CMAKE_CURRENT_SOURCE_DIR}/www)
set(assets_cc ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cc)
add_custom_command(OUTPUT ${assets_cc}
  COMMAND ${CMAKE_COMMAND} -DWWW=${www} -DOUT=${assets_cc} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${www}/index.html ${www}/app.js ${www}/viewer.js ${www}/style.css ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the rig's web page")
sherd_library(sherd_serve SOURCES access.cc preview.cc tar.cc rig_service.cc server.cc ${assets_cc}
  PUBLIC sherd_device
  PRIVATE httplib::httplib opencv_imgcodecs opencv_imgproc)
