# SPDX-License-Identifier: GPL-3.0-or-later
# Open3D's outlier removal on the benchmark's cloud, timed around the call alone.
# Usage: open3d_denoise.py CLOUD.ply OUT_DIR k std_ratio radius min_neighbors repeats
import sys
import time

import numpy as np
import open3d as o3d

cloud_file, out_dir = sys.argv[1], sys.argv[2]
k, std_ratio, radius, min_neighbors, repeats = int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), int(sys.argv[6]), int(sys.argv[7])
pcd = o3d.io.read_point_cloud(cloud_file)


def best(f):
    t, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        t = min(t, time.perf_counter() - t0)
    return t, out


t, (_, ind) = best(lambda: pcd.remove_statistical_outlier(nb_neighbors=k, std_ratio=std_ratio))
np.savetxt(out_dir + "/open3d_statistical.txt", np.asarray(ind, dtype=np.int64), fmt="%d")
print("statistical", t)
# Open3D counts the point itself among those within the radius.
t, (_, ind) = best(lambda: pcd.remove_radius_outlier(nb_points=min_neighbors + 1, radius=radius))
np.savetxt(out_dir + "/open3d_radius.txt", np.asarray(ind, dtype=np.int64), fmt="%d")
print("radius", t)
