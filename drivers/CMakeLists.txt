# SPDX-License-Identifier: GPL-3.0-or-later
add_library(sherd_drivers devices.cc sim/sim_rig.cc)
target_link_libraries(sherd_drivers PUBLIC sherd_common PRIVATE sherd_warnings)
