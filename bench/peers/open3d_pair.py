# SPDX-License-Identifier: GPL-3.0-or-later
# Open3D's global registration of one fragment onto another, as its tutorial builds it:
# voxel down-sampling, normals, FPFH, RANSAC over feature correspondences, then
# point-to-plane ICP. A peer for splicing a pair (it knows nothing of breaks).
# Usage: open3d_pair.py A.ply B.ply voxel OUT.txt  (OUT: seconds, then B_from_A, 16 numbers)
import sys
import time

import numpy as np
import open3d as o3d

a_file, b_file, voxel, out_file = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
reg = o3d.pipelines.registration
search = o3d.geometry.KDTreeSearchParamHybrid
o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
t0 = time.perf_counter()
clouds, features = [], []
for f in (a_file, b_file):
    c = o3d.io.read_point_cloud(f).voxel_down_sample(voxel)
    c.estimate_normals(search(radius=2 * voxel, max_nn=30))
    features.append(reg.compute_fpfh_feature(c, search(radius=5 * voxel, max_nn=100)))
    clouds.append(c)
inlier = 1.5 * voxel
start = reg.registration_ransac_based_on_feature_matching(
    clouds[0], clouds[1], features[0], features[1], True, inlier, reg.TransformationEstimationPointToPoint(False), 3,
    [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(inlier)],
    reg.RANSACConvergenceCriteria(100000, 0.999))
icp = reg.registration_icp(clouds[0], clouds[1], inlier, start.transformation, reg.TransformationEstimationPointToPlane())
seconds = time.perf_counter() - t0
with open(out_file, "w") as f:
    f.write("%.6f\n" % seconds)
    f.write(" ".join("%.17g" % v for v in np.asarray(icp.transformation).reshape(16)) + "\n")
print("pair %.3f" % seconds)
