# SPDX-License-Identifier: GPL-3.0-or-later
# The shared layers, each a library that may use only the ones before it
# (docs/architecture.md): base <- geometry <- io <- sl <- calib <- sim, geometry <- filters.
add_subdirectory(base)
add_subdirectory(geometry)
add_subdirectory(io)
add_subdirectory(sl)
add_subdirectory(calib)
add_subdirectory(filters)
add_subdirectory(sim)
