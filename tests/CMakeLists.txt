# SPDX-License-Identifier: GPL-3.0-or-later
# One test program per source file, mirroring the module folders.
# SLOW: cases that also carry the `slow` label (see below).
# WHOLE: the program is one test, not one per case -- for those whose cases share an
# expensive fixture (a scan, a fractured vessel), which each case's own process would
# otherwise build again.
# Every test program is compiled with the same definitions, so all reuse one precompiled
# header (SHERD_PRECOMPILED and GoogleTest's), built once for them.
list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " emulator)  # a cross build's programs run through it
if(emulator)
  string(APPEND emulator " ")
endif()
function(sherd_test_definitions name)
  target_compile_definitions(${name} PRIVATE SHERD_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
                                             SHERD_DATA="${SHERD_DATA_DIR}")
  if(TARGET sherd-scan)
    target_compile_definitions(${name} PRIVATE SHERD_SCAN_EXE="${emulator}$<TARGET_FILE:sherd-scan>")
  else()  # a host-only build: the cases that scan are not built (below), their helpers are
    target_compile_definitions(${name} PRIVATE SHERD_SCAN_EXE="sherd-scan")
  endif()
  if(TARGET sherd)
    target_compile_definitions(${name} PRIVATE SHERD_SHERD_EXE="$<TARGET_FILE:sherd>")
  endif()
endfunction()
# The test programs' own code is checks and set-up: compiled at -O1 (the libraries they test
# keep the build's optimisation), which halves their share of the build.
# GCC 12 at -O1 warns of std::string's own memcpy in operator+ (a known false positive of
# its -Warray-bounds, GCC bug 105651), so that warning is off for them.
function(sherd_test_optimisation name)
  target_compile_options(${name} PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O1>
                                         $<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds -Wno-stringop-overflow>)
endfunction()
# Linked into every test program as an object, so that its initialiser runs.
add_library(sherd_test_heap OBJECT heap.cc)
target_link_libraries(sherd_test_heap PRIVATE sherd_base sherd_warnings)
add_library(sherd_test_pch OBJECT precompiled.cc)
target_link_libraries(sherd_test_pch PRIVATE sherd_io GTest::gtest sherd_warnings)
sherd_test_definitions(sherd_test_pch)
sherd_test_optimisation(sherd_test_pch)
target_precompile_headers(sherd_test_pch PRIVATE ${SHERD_PRECOMPILED} <gtest/gtest.h>)

# A build may leave out the programs of some labels (the sanitizer build: the integration
# cases, whose code the unit cases reach too), except those labelled `faults`: the cases
# that break the rig on purpose (a stalled turntable, a lost camera, power cut mid-scan).
set(SHERD_TEST_LABELS_SKIP "" CACHE STRING "Test programs with any of these labels are not built (unless labelled faults)")
# The programs a test program runs, built before it (when the test program is built at all).
function(sherd_test_needs name)
  if(TARGET ${name})
    add_dependencies(${name} ${ARGN})
  endif()
endfunction()

function(sherd_test name source)
  cmake_parse_arguments(T "WHOLE" "" "LIBS;LABELS;SLOW;SESSION;EMULATED" ${ARGN})
  if(NOT SHERD_BUILD_SLOW_TESTS AND "slow" IN_LIST T_LABELS)
    return()
  endif()
  # Fault cases run wherever their libraries are built (under the sanitizers too). Where
  # `faults` is itself skipped (the arm64 build: their scans take the emulator minutes),
  # only a program with an EMULATED case is built, for that case.
  set(skippable ON)
  if("faults" IN_LIST T_LABELS AND NOT ("faults" IN_LIST SHERD_TEST_LABELS_SKIP AND NOT T_EMULATED))
    set(skippable OFF)
  endif()
  if(skippable)
    foreach(skip IN LISTS SHERD_TEST_LABELS_SKIP)
      if(skip IN_LIST T_LABELS)
        return()
      endif()
    endforeach()
  endif()
  # A library this build leaves out (the arm64 build has no host libraries): no program.
  foreach(lib IN LISTS T_LIBS)
    if(lib MATCHES "^sherd_" AND NOT TARGET ${lib})
      return()
    endif()
  endforeach()
  add_executable(${name} ${source} $<TARGET_OBJECTS:sherd_test_heap>)
  sherd_test_optimisation(${name})
  # Tests may call OpenCV themselves (a peer to compare with, a calibration to check against).
  target_link_libraries(${name} PRIVATE ${T_LIBS} sherd_base ${OpenCV_LIBS} GTest::gtest GTest::gtest_main sherd_warnings)
  sherd_test_definitions(${name})
  target_precompile_headers(${name} REUSE_FROM sherd_test_pch)
  # Longest first when ctest runs in parallel: a clean checkout has no timings of its own
  # runs, and a long case started last leaves the other core idle.
  set(cost 1)
  if("slow" IN_LIST T_LABELS)
    set(cost 100)
  elseif("integration" IN_LIST T_LABELS OR "virtual-rig" IN_LIST T_LABELS)
    set(cost 10)
  endif()
  if(T_WHOLE)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" COST ${cost})
    return()
  endif()
  # Labels are set by a file CTest includes after the discovered tests: passed through
  # gtest_discover_tests' PROPERTIES, a list of labels is split into property names.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_LIST ${name}_TESTS)
  set(label_file "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  set(content "if(DEFINED ${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${T_LABELS}\" COST ${cost})\n")
  # SLOW cases also get `slow`: release runs them, the sanitizer build leaves them out. A
  # case named here that the program does not have stops ctest, so the list cannot go stale.
  # SESSION cases read the default scan the `default_session` fixture makes once per run.
  foreach(t IN LISTS T_SESSION)
    string(APPEND content "  set_tests_properties(\"${t}\" PROPERTIES FIXTURES_REQUIRED default_session\n"
                          "    ENVIRONMENT SHERD_DEFAULT_SESSION=${SHERD_DEFAULT_SESSION})\n")
  endforeach()
  # EMULATED cases also get `emulated`: the few integration cases the arm64 build runs under
  # the emulator beside its unit cases.
  foreach(t IN LISTS T_SLOW T_EMULATED)
    string(APPEND content "  list(FIND ${name}_TESTS \"${t}\" found)\n  if(found LESS 0)\n"
                          "    message(FATAL_ERROR \"${name}: no test case ${t} (SLOW or EMULATED in tests/CMakeLists.txt)\")\n"
                          "  endif()\n")
  endforeach()
  foreach(t IN LISTS T_SLOW)
    string(APPEND content "  set_tests_properties(\"${t}\" PROPERTIES LABELS \"${T_LABELS};slow\" COST 100)\n")
  endforeach()
  foreach(t IN LISTS T_EMULATED)
    string(APPEND content "  set_tests_properties(\"${t}\" PROPERTIES LABELS \"${T_LABELS};emulated\")\n")
  endforeach()
  file(WRITE "${label_file}" "${content}endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${label_file}")
endfunction()


# The layering of docs/architecture.md: no file includes a header of a layer above its own.
add_test(NAME layers COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
set_tests_properties(layers PROPERTIES LABELS unit)
# The README's main command (scripts/demo.sh) runs the programs where a release build puts them.
if(TARGET sherd AND TARGET sherd-scan AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME demo_programs COMMAND ${CMAKE_COMMAND} -DSCRIPT=${PROJECT_SOURCE_DIR}/scripts/demo.sh
           -DBINARY_DIR=${CMAKE_BINARY_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_demo.cmake)
  set_tests_properties(demo_programs PROPERTIES LABELS unit)
endif()

sherd_test(json_util_test common/base/json_util_test.cc LIBS sherd_base LABELS unit)
sherd_test(transform_test common/geometry/transform_test.cc LIBS sherd_geometry LABELS unit)
sherd_test(geometry_test common/geometry/geometry_test.cc LIBS sherd_geometry LABELS unit)
sherd_test(ply_test common/io/ply_test.cc LIBS sherd_io LABELS unit)
sherd_test(obj_test common/io/obj_test.cc LIBS sherd_io LABELS unit)
sherd_test(session_file_test common/io/session_file_test.cc LIBS sherd_io LABELS unit)
sherd_test(camera_test common/sl/camera_test.cc LIBS sherd_sl LABELS unit)
find_package(OpenCV 4.6 REQUIRED COMPONENTS structured_light)
sherd_test(sequence_test common/sl/sequence_test.cc LIBS sherd_sl opencv_structured_light LABELS unit)
sherd_test(calibration_test common/sl/calibration_test.cc LIBS sherd_sim LABELS unit)
sherd_test(board_test common/calib/board_test.cc LIBS sherd_calib LABELS unit)
sherd_test(radiometry_test common/calib/radiometry_test.cc LIBS sherd_calib sherd_sim LABELS unit)
sherd_test(opencv_import_test common/calib/opencv_import_test.cc LIBS sherd_sim LABELS unit)
sherd_test(knn_test common/geometry/knn_test.cc LIBS sherd_geometry LABELS unit)
sherd_test(cell_grid_test common/geometry/cell_grid_test.cc LIBS sherd_geometry LABELS unit)
sherd_test(icp_test host/registration/icp_test.cc LIBS sherd_registration sherd_sim LABELS unit)
sherd_test(edge_points_test common/filters/edge_points_test.cc LIBS sherd_registration sherd_sim LABELS unit)
sherd_test(mesh_distance_test common/sim/mesh_distance_test.cc LIBS sherd_sim LABELS "unit;sim")
sherd_test(image_io_test common/io/image_io_test.cc LIBS sherd_io LABELS unit)
sherd_test(scene_test common/sim/scene_test.cc LIBS sherd_sim LABELS "unit;sim")
sherd_test(render_test common/sim/render_test.cc LIBS sherd_sim LABELS "unit;sim")
sherd_test(as_built_test common/sim/as_built_test.cc LIBS sherd_sim LABELS "unit;sim")
sherd_test(builtin_objects_test common/sim/builtin_objects_test.cc LIBS sherd_sim LABELS "unit;sim")
if(SHERD_BUILD_DEVICE)
sherd_test(sim_rig_test drivers/sim_rig_test.cc LIBS sherd_drivers LABELS "unit;virtual-rig")
sherd_test(pixel_format_test drivers/pixel_format_test.cc LIBS sherd_drivers LABELS unit)
sherd_test(stepper_profile_test drivers/stepper_profile_test.cc LIBS sherd_drivers LABELS unit)
sherd_test(dlpc350_protocol_test drivers/dlpc350_protocol_test.cc LIBS sherd_drivers LABELS unit)
# Tests against real kernel subsystems: built here, run inside the test kernel by the
# `kernel_subsystems` test below (tests/kernel/run.sh), not on the host directly.
function(sherd_guest_test name source)
  add_executable(${name} ${source} $<TARGET_OBJECTS:sherd_test_heap>)
  sherd_test_optimisation(${name})
  target_link_libraries(${name} PRIVATE sherd_drivers GTest::gtest GTest::gtest_main sherd_warnings ${ARGN})
  list(APPEND SHERD_GUEST_TESTS $<TARGET_FILE:${name}>)
  set(SHERD_GUEST_TESTS "${SHERD_GUEST_TESTS}" PARENT_SCOPE)
endfunction()
set(SHERD_GUEST_TESTS "")
# The guest is x86-64: a cross build's backends are not tested in it (qemu-user does not
# pass V4L2 or GPIO ioctls through either), only the native build's.
if(NOT CMAKE_CROSSCOMPILING)
sherd_guest_test(v4l2_camera_test drivers/v4l2_camera_test.cc)
if(SHERD_WITH_LIBCAMERA)
  sherd_guest_test(libcamera_camera_test drivers/libcamera_camera_test.cc)
endif()
if(SHERD_WITH_GPIO)
  sherd_guest_test(gpio_turntable_test drivers/gpio_turntable_test.cc PkgConfig::GPIOD)
endif()
if(SHERD_WITH_KMS)
  sherd_guest_test(kms_projector_test drivers/kms_projector_test.cc)
  sherd_guest_test(guest_scan_test device/guest_scan_test.cc sherd_device)
endif()
if(SHERD_WITH_DLPC350)
  sherd_guest_test(dlpc350_projector_test drivers/dlpc350_projector_test.cc)
endif()
set(SHERD_TEST_KERNEL "${PROJECT_SOURCE_DIR}/build/test-kernel" CACHE PATH
    "Where scripts/test-kernel.sh put the kernel the hardware backends are tested in")
add_test(NAME kernel_subsystems
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kernel/run.sh --kernel ${SHERD_TEST_KERNEL}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/kernel-guest ${SHERD_GUEST_TESTS})
# 77: the kernel or qemu is missing (outside CI only; run.sh fails instead under CI=true).
# Alone: the guest's emulated CPU must not wait behind other tests for the host's cores, or
# its timers jump and a test's view of the GPIO pulses with them.
set_tests_properties(kernel_subsystems PROPERTIES LABELS "kernel;integration" SKIP_RETURN_CODE 77 TIMEOUT 900
                     RUN_SERIAL TRUE)
endif()
# The Debian packages, built from this tree by cpack and checked (tests/packaging).
add_test(NAME deb_packages COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packaging/deb_test.sh ${PROJECT_BINARY_DIR}
                                    ${SHERD_DEB_ARCHITECTURE} ${CMAKE_CROSSCOMPILING_EMULATOR})
set_tests_properties(deb_packages PROPERTIES LABELS "integration;packaging" SKIP_RETURN_CODE 77 TIMEOUT 300)
# The virtual rig's default scan (24 views of the amphora), made once for the cases that
# read it (SESSION below) instead of once by each.
set(SHERD_DEFAULT_SESSION ${CMAKE_CURRENT_BINARY_DIR}/default_session)
if(SHERD_BUILD_SLOW_TESTS)
  add_test(NAME default_session
           COMMAND sh -c "rm -rf '${SHERD_DEFAULT_SESSION}' && exec \"$0\" scan --rig sim --quiet --out '${SHERD_DEFAULT_SESSION}'"
                   $<TARGET_FILE:sherd-scan>)
  set_tests_properties(default_session PROPERTIES FIXTURES_SETUP default_session LABELS "integration;virtual-rig;slow"
                       COST 200)
endif()
sherd_test(capture_test device/capture_test.cc LIBS sherd_device LABELS "integration;virtual-rig;faults"
  EMULATED Capture.CommandLine)  # one whole capture on the virtual rig, through the command line
sherd_test_needs(capture_test sherd-scan)
# One calibration of an as-built virtual rig, scored by every case: the longest program, so
# labelled slow to start first (two minutes on two cores beside the others).
sherd_test(calibrate_test device/calibrate_test.cc LIBS sherd_device LABELS "integration;virtual-rig;slow" WHOLE)
sherd_test(board_steady_test device/board_steady_test.cc LIBS sherd_device LABELS unit)
sherd_test(calibrate_cli_test device/calibrate_cli_test.cc LIBS sherd_device LABELS "integration;virtual-rig;faults"
  SLOW CalibrateCli.ACheckerboardCalibratesTheCamera)
sherd_test_needs(calibrate_cli_test sherd-scan)
sherd_test(serve_access_test device/serve/access_test.cc LIBS sherd_serve opencv_imgproc LABELS unit)
# One server and one scan shared by every case: the program is one CTest case.
sherd_test(serve_test device/serve/serve_test.cc LIBS sherd_serve httplib::httplib LABELS "integration;virtual-rig;cli" WHOLE)
sherd_test_needs(serve_test sherd-scan)
# The page itself, driven in headless Chromium over the DevTools protocol.
if(TARGET sherd-scan AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME serve_page COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/device/serve/page_test.py $<TARGET_FILE:sherd-scan>)
  set_tests_properties(serve_page PROPERTIES LABELS "integration;virtual-rig;browser" SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
sherd_test(point_rows_test common/sl/point_rows_test.cc LIBS sherd_sl LABELS unit)
sherd_test(structured_light_test common/sl/structured_light_test.cc LIBS sherd_sim LABELS "integration;virtual-rig")
sherd_test(light_transport_test common/sim/light_transport_test.cc LIBS sherd_sim LABELS "integration;virtual-rig")
sherd_test(unkind_light_test common/sl/unkind_light_test.cc LIBS sherd_sim LABELS "integration;virtual-rig" WHOLE)
sherd_test(sequence_decode_test common/sl/sequence_decode_test.cc LIBS sherd_sim LABELS "integration;virtual-rig" WHOLE)
sherd_test(real_capture_test common/sl/real_capture_test.cc LIBS sherd_sl opencv_calib3d LABELS "integration;real-data" WHOLE)
sherd_test(rig_config_test device/rig_config_test.cc LIBS sherd_device LABELS unit)
# ViewsLieOnTheTrueSurface measures accuracy; the sanitizers see the same scan loop in the
# fault cases.
sherd_test(scan_test device/scan_test.cc LIBS sherd_device LABELS "integration;virtual-rig;faults"
  SLOW ScanTest.ViewsLieOnTheTrueSurface)
sherd_test(denoise_rig_test device/denoise_rig_test.cc WHOLE LIBS sherd_device LABELS "integration;virtual-rig")
sherd_test(scan_accuracy_test device/scan_accuracy_test.cc LIBS sherd_device LABELS "integration;virtual-rig;slow"
  SESSION ScanAccuracy.TwentyFourViewsOfTheAmphoraLieOnTheTrueSurface)
sherd_test_needs(scan_test sherd-scan)
endif()  # SHERD_BUILD_DEVICE
sherd_test(denoise_test common/filters/denoise_test.cc LIBS sherd_filters sherd_io LABELS unit)
sherd_test(kmeans_denoise_test common/filters/kmeans_denoise_test.cc LIBS sherd_filters LABELS unit)
sherd_test(denoise_pipeline_test common/filters/denoise_pipeline_test.cc LIBS sherd_filters LABELS unit)
# The host tool's tests (a device-only cross build has no host tool).
if(SHERD_BUILD_HOST)
  sherd_test(info_test host/cli/info_test.cc LIBS sherd_cli LABELS "integration;cli")
  sherd_test_needs(info_test sherd)
  sherd_test_needs(denoise_test sherd)
  sherd_test(align_test host/registration/align_test.cc LIBS sherd_registration sherd_sim LABELS "integration;cli")
  sherd_test_needs(align_test sherd)
  # WHOLE: its cases share one set of scans and one registration of them.
  sherd_test(register_scans_test host/registration/register_scans_test.cc WHOLE LIBS sherd_registration sherd_synthetic
    LABELS "integration;virtual-rig;cli")
  sherd_test_needs(register_scans_test sherd sherd-scan)
  sherd_test(pose_graph_test host/registration/pose_graph_test.cc LIBS sherd_registration LABELS unit)
  sherd_test(fusion_test host/registration/fusion_test.cc LIBS sherd_registration LABELS unit)
  sherd_test(multiview_test host/registration/multiview_test.cc LIBS sherd_registration sherd_sim LABELS unit)
  sherd_test(global_registration_test host/registration/global_registration_test.cc LIBS sherd_registration sherd_sim LABELS unit)
  sherd_test(poisson_mesh_test host/meshing/poisson_mesh_test.cc LIBS sherd_meshing sherd_sim LABELS unit)
  sherd_test(marching_tetrahedra_test host/meshing/marching_tetrahedra_test.cc LIBS sherd_meshing sherd_sim LABELS unit)
  sherd_test(screened_poisson_test host/meshing/screened_poisson_test.cc LIBS sherd_meshing sherd_sim LABELS unit)
  sherd_test(surface_nets_test host/meshing/surface_nets_test.cc LIBS sherd_meshing sherd_sim LABELS unit)
  sherd_test(fracture_test host/synthetic/fracture_test.cc LIBS sherd_synthetic LABELS "unit;cli")
  sherd_test_needs(fracture_test sherd)
  sherd_test(evaluate_test host/synthetic/evaluate_test.cc LIBS sherd_synthetic LABELS unit)
  sherd_test(puzzle_test host/synthetic/puzzle_test.cc LIBS sherd_synthetic LABELS "unit;cli")
  sherd_test_needs(puzzle_test sherd)
  sherd_test(fragment_analysis_test host/splicing/fragment_analysis_test.cc LIBS sherd_synthetic LABELS unit
    SLOW FragmentAnalysis.FindsTheBreaksOfAVesselWall)  # the noisy clouds' case runs the same code
  sherd_test(contour_test host/splicing/contour_test.cc LIBS sherd_synthetic LABELS unit)  # contours, LTSA, IoU, thin shells
  sherd_test(ppf_test host/splicing/ppf_test.cc LIBS sherd_splicing LABELS unit)
  sherd_test(break_edges_test host/splicing/break_edges_test.cc WHOLE LIBS sherd_synthetic LABELS unit)
  sherd_test(open_breaks_test host/splicing/open_breaks_test.cc WHOLE LIBS sherd_synthetic LABELS unit)
  sherd_test(assembly_test host/splicing/assembly_test.cc WHOLE LIBS sherd_synthetic LABELS unit)
  sherd_test(splice_match_test host/splicing/splice_match_test.cc LIBS sherd_splicing LABELS unit)
  sherd_test(splice_test host/splicing/splice_test.cc LIBS sherd_synthetic LABELS "integration;cli"
    # the four pieces run the same code; open_breaks_test the second chance that intruders take
    SLOW Splice.ReassemblesTheAmphoraInSevenPieces Splice.LeavesOutPiecesOfAnotherObject)
  sherd_test_needs(splice_test sherd)
  sherd_test(splice_glass_test host/splicing/splice_glass_test.cc WHOLE LIBS sherd_synthetic LABELS integration)
  # WHOLE: one amphora, sampled once, drawn and profiled by every case.
  sherd_test(drawing_test host/drawing/drawing_test.cc WHOLE LIBS sherd_drawing sherd_synthetic LABELS "integration;cli")
  sherd_test_needs(drawing_test sherd)
  # The host's cases that scan on the virtual rig need the rig's program.
  if(SHERD_BUILD_DEVICE)
    sherd_test(decode_test host/cli/decode_test.cc WHOLE LIBS sherd_cli LABELS "integration;cli;virtual-rig")
    sherd_test_needs(decode_test sherd sherd-scan)
    sherd_test(register_test host/registration/register_test.cc LIBS sherd_registration sherd_device
      LABELS "integration;virtual-rig;cli;slow"
      SESSION Register.TwentyFourViewsOfTheAmphoraMakeOneAccurateModel Register.TwoSessionsUprightAndFlippedJoin)
    sherd_test_needs(register_test sherd)
    sherd_test(scan_pieces_test host/synthetic/scan_pieces_test.cc LIBS sherd_synthetic LABELS "integration;virtual-rig"
      # multiview_test runs the same registration; RunProgram's cases the same spawning
      SLOW ScanPiece.TheCloudLiesOnItsMeshUnderTheTransformGiven)
    sherd_test_needs(scan_pieces_test sherd-scan)
    sherd_test(splice_sets_test host/splicing/splice_sets_test.cc LIBS sherd_synthetic LABELS "integration;slow")
    sherd_test_needs(splice_sets_test sherd-scan)
  endif()
endif()
