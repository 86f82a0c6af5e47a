# SPDX-License-Identifier: GPL-3.0-or-later
# Open3D's point-to-plane ICP on the benchmark's pair, timed around the call alone.
# Usage: open3d_icp.py SRC.ply TGT.ply INIT.txt max_distance iterations repeats OUT.txt
import sys
import time

import numpy as np
import open3d as o3d

src_file, tgt_file, init_file = sys.argv[1], sys.argv[2], sys.argv[3]
max_distance, iterations, repeats, out_file = float(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6]), sys.argv[7]
src = o3d.io.read_point_cloud(src_file)
tgt = o3d.io.read_point_cloud(tgt_file)
init = np.loadtxt(init_file).reshape(4, 4)
method = o3d.pipelines.registration.TransformationEstimationPointToPlane()
criteria = o3d.pipelines.registration.ICPConvergenceCriteria(relative_fitness=1e-7, relative_rmse=1e-7, max_iteration=iterations)
best, result = float("inf"), None
for _ in range(repeats):
    t0 = time.perf_counter()
    result = o3d.pipelines.registration.registration_icp(src, tgt, max_distance, init, method, criteria)
    best = min(best, time.perf_counter() - t0)
np.savetxt(out_file, np.asarray(result.transformation).reshape(1, 16))
print("icp", best, result.fitness, result.inlier_rmse)
