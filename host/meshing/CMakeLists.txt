# SPDX-License-Identifier: GPL-3.0-or-later
# Watertight meshes from clouds: screened Poisson on grids with marching tetrahedra (and
# surface nets for voxel fields), or CGAL's Poisson with Delaunay refinement.
sherd_library(sherd_meshing SOURCES surface_nets.cc marching_tetrahedra.cc screened_poisson.cc poisson_mesh.cc
  PUBLIC sherd_io
  PRIVATE TBB::tbb)
# CGAL (header-only, GPL-3+) for the second mesher; only cgal_poisson.cc includes it, and it
# is the slowest file of the tree to compile, so a build may leave it out.
if(SHERD_WITH_CGAL)
  find_package(CGAL 5.5 REQUIRED)
  target_sources(sherd_meshing PRIVATE cgal_poisson.cc)
  target_link_libraries(sherd_meshing PRIVATE CGAL::CGAL)
  target_compile_definitions(sherd_meshing PRIVATE SHERD_WITH_CGAL=1)
  if(SHERD_SANITIZE)
    # CGAL 5.5's Poisson_reconstruction_function binds a reference to a null cell hint
    # (Cell_hint::get) on its first evaluation: harmless, but UBSan's null check stops on it.
    # This one file is spared that check; AddressSanitizer and the other checks still apply.
    # (A precompiled header must be built with the same checks, so the file parses its own.)
    set_source_files_properties(cgal_poisson.cc PROPERTIES COMPILE_OPTIONS "-fno-sanitize=null"
                                SKIP_PRECOMPILE_HEADERS ON)
  endif()
endif()
