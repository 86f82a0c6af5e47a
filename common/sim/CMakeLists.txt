# SPDX-License-Identifier: GPL-3.0-or-later
# The virtual rig's physics: the scene and its ray caster, image formation, the built-in
# objects, and distances to a mesh. The only user of Embree.
sherd_library(sherd_sim SOURCES scene.cc render.cc as_built.cc board_poses.cc builtin_objects.cc glass_objects.cc object_scene.cc mesh_distance.cc
  light_transport.cc light_bounce.cc
  PUBLIC sherd_calib
  PRIVATE embree opencv_imgproc TBB::tbb)
