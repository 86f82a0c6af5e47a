# SPDX-License-Identifier: GPL-3.0-or-later
# Open3D's FPFH + RANSAC global registration, once per initial pose of the source.
# Times each trial from the sampling to RANSAC's answer.
# Usage: open3d_global.py SRC.ply TGT.ply POSES.txt voxel feature_radius inlier OUT.txt
import sys
import time

import numpy as np
import open3d as o3d

src_file, tgt_file, poses_file = sys.argv[1], sys.argv[2], sys.argv[3]
voxel, radius, inlier, out_file = float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6]), sys.argv[7]
reg = o3d.pipelines.registration
src0 = o3d.io.read_point_cloud(src_file)
tgt0 = o3d.io.read_point_cloud(tgt_file)
poses = np.loadtxt(poses_file).reshape(-1, 4, 4)
rows = []
for pose in poses:
    src = o3d.geometry.PointCloud(src0)
    src.transform(pose)
    t0 = time.perf_counter()
    s = src.voxel_down_sample(voxel)
    t = tgt0.voxel_down_sample(voxel)
    fs = reg.compute_fpfh_feature(s, o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=100))
    ft = reg.compute_fpfh_feature(t, o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=100))
    r = reg.registration_ransac_based_on_feature_matching(
        s, t, fs, ft, True, inlier, reg.TransformationEstimationPointToPoint(False), 3,
        [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(inlier)],
        reg.RANSACConvergenceCriteria(100000, 0.999))
    rows.append([time.perf_counter() - t0] + list(np.asarray(r.transformation).reshape(16)))
np.savetxt(out_file, np.array(rows))
print("global", len(rows))
