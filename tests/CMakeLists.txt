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
  # Labels are set by a file CTest includes after the discovered tests: passed through
  # gtest_discover_tests' PROPERTIES, a list of labels is split into property names.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_LIST ${name}_TESTS)
  set(label_file "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  file(WRITE "${label_file}"
       "if(DEFINED ${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${T_LABELS}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${label_file}")
endfunction()

sherd_test(transform_test common/transform_test.cc LIBS sherd_common LABELS unit)
sherd_test(geometry_test common/geometry_test.cc LIBS sherd_common LABELS unit)
sherd_test(ply_test common/ply_test.cc LIBS sherd_common LABELS unit)
sherd_test(obj_test common/obj_test.cc LIBS sherd_common LABELS unit)
sherd_test(camera_test common/camera_test.cc LIBS sherd_common LABELS unit)
sherd_test(calibration_test common/calibration_test.cc LIBS sherd_common LABELS unit)
sherd_test(knn_test common/knn_test.cc LIBS sherd_common LABELS unit)
sherd_test(cell_grid_test common/cell_grid_test.cc LIBS sherd_common LABELS unit)
sherd_test(mesh_distance_test common/mesh_distance_test.cc LIBS sherd_common LABELS unit)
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
sherd_test(rig_config_test device/rig_config_test.cc LIBS sherd_device LABELS unit)
sherd_test(scan_test device/scan_test.cc LIBS sherd_device LABELS "integration;virtual-rig")
sherd_test(denoise_rig_test device/denoise_rig_test.cc LIBS sherd_device LABELS "integration;virtual-rig")
sherd_test(scan_accuracy_test device/scan_accuracy_test.cc LIBS sherd_device LABELS "integration;virtual-rig;slow")
add_dependencies(scan_test sherd-scan)
sherd_test(denoise_test common/denoise_test.cc LIBS sherd_common LABELS unit)
sherd_test(kmeans_denoise_test common/kmeans_denoise_test.cc LIBS sherd_common LABELS unit)
sherd_test(denoise_pipeline_test common/denoise_pipeline_test.cc LIBS sherd_common LABELS unit)
add_dependencies(denoise_test sherd)
