# SPDX-License-Identifier: GPL-3.0-or-later
# Open3D's multiway registration as its pose-graph tutorial builds it, with global
# registration (FPFH + RANSAC) for each pair's start since the scans have no prior: every
# pair refined by point-to-plane ICP, consecutive scans as odometry edges, the others as
# uncertain loop closures, then global optimisation (Levenberg-Marquardt with the line
# process that prunes wrong edges).
# Usage: open3d_multiway.py FILES.txt voxel OUT.txt  (OUT: seconds, then 16 numbers per scan)
import sys
import time

import numpy as np
import open3d as o3d

files = open(sys.argv[1]).read().split()
voxel, out_file = float(sys.argv[2]), sys.argv[3]
reg = o3d.pipelines.registration
search = o3d.geometry.KDTreeSearchParamHybrid
o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
t0 = time.perf_counter()
clouds, features = [], []
for f in files:
    c = o3d.io.read_point_cloud(f).voxel_down_sample(voxel)
    if not c.has_normals():
        c.estimate_normals(search(radius=2 * voxel, max_nn=30))
    features.append(reg.compute_fpfh_feature(c, search(radius=5 * voxel, max_nn=100)))
    clouds.append(c)
n = len(clouds)
inlier = 1.5 * voxel
graph = reg.PoseGraph()
odometry = np.identity(4)
graph.nodes.append(reg.PoseGraphNode(odometry))
for s in range(n):
    for t in range(s + 1, n):
        start = reg.registration_ransac_based_on_feature_matching(
            clouds[s], clouds[t], features[s], features[t], True, inlier,
            reg.TransformationEstimationPointToPoint(False), 3,
            [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(inlier)],
            reg.RANSACConvergenceCriteria(100000, 0.999))
        icp = reg.registration_icp(clouds[s], clouds[t], inlier, start.transformation,
                                   reg.TransformationEstimationPointToPlane())
        info = reg.get_information_matrix_from_point_clouds(clouds[s], clouds[t], inlier, icp.transformation)
        if t == s + 1:
            odometry = icp.transformation @ odometry
            graph.nodes.append(reg.PoseGraphNode(np.linalg.inv(odometry)))
            graph.edges.append(reg.PoseGraphEdge(s, t, icp.transformation, info, uncertain=False))
        else:
            graph.edges.append(reg.PoseGraphEdge(s, t, icp.transformation, info, uncertain=True))
reg.global_optimization(graph, reg.GlobalOptimizationLevenbergMarquardt(), reg.GlobalOptimizationConvergenceCriteria(),
                        reg.GlobalOptimizationOption(max_correspondence_distance=inlier, edge_prune_threshold=0.25,
                                                     reference_node=0))
seconds = time.perf_counter() - t0
with open(out_file, "w") as f:
    f.write("%.6f\n" % seconds)
    for node in graph.nodes:
        f.write(" ".join("%.17g" % v for v in np.asarray(node.pose).reshape(16)) + "\n")
print("multiway %.3f" % seconds)
