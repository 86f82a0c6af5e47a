# SPDX-License-Identifier: GPL-3.0-or-later
add_library(sherd_host align.cc assembly.cc ppf.cc decode.cc evaluate.cc fusion.cc global_registration.cc info.cc multiview.cc pose_graph.cc
  fracture.cc fragment_analysis.cc open_breaks.cc poisson_mesh.cc register.cc scan_pieces.cc session.cc splice.cc splice_match.cc break_edges.cc splice_report.cc
  marching_tetrahedra.cc screened_poisson.cc surface_nets.cc)
# CGAL (header-only) for Poisson surface reconstruction; only poisson_mesh.cc includes it.
find_package(CGAL 5.5 REQUIRED)
if(SHERD_SANITIZE)
  # CGAL 5.5's Poisson_reconstruction_function binds a reference to a null cell hint
  # (Cell_hint::get) on its first evaluation: harmless, but UBSan's null check stops on it.
  # This one file is spared that check; AddressSanitizer and the other checks still apply.
  # (A precompiled header must be built with the same checks, so the file parses its own.)
  set_source_files_properties(poisson_mesh.cc PROPERTIES COMPILE_OPTIONS "-fno-sanitize=null"
                              SKIP_PRECOMPILE_HEADERS ON)
endif()
target_link_libraries(sherd_host PUBLIC sherd_common PRIVATE sherd_warnings TBB::tbb CGAL::CGAL)
target_precompile_headers(sherd_host PRIVATE ${SHERD_PRECOMPILED})
add_executable(sherd main.cc)
target_link_libraries(sherd PRIVATE sherd_host CLI11::CLI11 sherd_warnings)
install(TARGETS sherd RUNTIME DESTINATION bin COMPONENT host)
