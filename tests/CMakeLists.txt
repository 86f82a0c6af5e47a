# SPDX-License-Identifier: GPL-3.0-or-later
# One test program per source file, mirroring the module folders.
function(sherd_test name source)
  cmake_parse_arguments(T "" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main sherd_warnings)
  target_compile_definitions(${name} PRIVATE
    SHERD_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
    SHERD_SHERD_EXE="$<TARGET_FILE:sherd>"
    SHERD_SCAN_EXE="$<TARGET_FILE:sherd-scan>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
endfunction()

sherd_test(transform_test common/transform_test.cc LIBS sherd_common LABELS unit)
sherd_test(geometry_test common/geometry_test.cc LIBS sherd_common LABELS unit)
sherd_test(ply_test common/ply_test.cc LIBS sherd_common LABELS unit)
sherd_test(obj_test common/obj_test.cc LIBS sherd_common LABELS unit)
sherd_test(camera_test common/camera_test.cc LIBS sherd_common LABELS unit)
sherd_test(calibration_test common/calibration_test.cc LIBS sherd_common LABELS unit)
sherd_test(knn_test common/knn_test.cc LIBS sherd_common LABELS unit)
sherd_test(image_io_test common/image_io_test.cc LIBS sherd_common LABELS unit)
sherd_test(scene_test common/scene_test.cc LIBS sherd_common LABELS unit)
sherd_test(render_test common/render_test.cc LIBS sherd_common LABELS unit)
sherd_test(builtin_objects_test common/builtin_objects_test.cc LIBS sherd_common LABELS unit)
sherd_test(sim_rig_test drivers/sim_rig_test.cc LIBS sherd_drivers LABELS "unit;virtual-rig")
sherd_test(capture_test device/capture_test.cc LIBS sherd_device LABELS "integration;virtual-rig")
sherd_test(info_test host/info_test.cc LIBS sherd_host LABELS "integration;cli")
add_dependencies(info_test sherd)
add_dependencies(capture_test sherd-scan)
sherd_test(structured_light_test common/structured_light_test.cc LIBS sherd_common LABELS "integration;virtual-rig")
sherd_test(decode_test host/decode_test.cc LIBS sherd_host LABELS "integration;cli;virtual-rig")
add_dependencies(decode_test sherd sherd-scan)
sherd_test(scan_test device/scan_test.cc LIBS sherd_device LABELS "integration;virtual-rig")
add_dependencies(scan_test sherd-scan)
