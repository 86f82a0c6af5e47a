# SPDX-License-Identifier: GPL-3.0-or-later
# The host tool's stages, each a library that may use only the ones before it
# (docs/architecture.md): meshing <- registration <- splicing <- synthetic, drawing <- cli.
add_subdirectory(meshing)
add_subdirectory(registration)
add_subdirectory(splicing)
add_subdirectory(synthetic)
add_subdirectory(drawing)
add_subdirectory(cli)
