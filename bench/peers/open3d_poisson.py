# SPDX-License-Identifier: GPL-3.0-or-later
# Open3D's screened Poisson reconstruction (Kazhdan's PoissonRecon inside) of the benchmark's
# cloud, timed around the call alone; the mesh is written untrimmed, as it comes.
# Usage: open3d_poisson.py CLOUD.ply DEPTH OUT.ply
import sys
import time

import open3d as o3d

cloud_file, depth, out_file = sys.argv[1], int(sys.argv[2]), sys.argv[3]
pcd = o3d.io.read_point_cloud(cloud_file)
t0 = time.perf_counter()
mesh, _ = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=depth, scale=1.1, linear_fit=False)
seconds = time.perf_counter() - t0
mesh.compute_vertex_normals()
o3d.io.write_triangle_mesh(out_file, mesh, write_ascii=False, write_vertex_colors=False)
print("poisson", seconds, len(mesh.triangles))
