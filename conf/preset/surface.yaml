# 3-D surface and edge following (issue 25): every surface_* and edge3d_* experiment (each 3-D object, tapping
# and sliding) with the pose servo on each robot, then the 3-D table (report/table3d.md). `perception` is
# every follow's: the ground-truth pose (the oracle baseline) by default; a pose model's option for the
# learned rows (perception=<option> once one is trained). Nothing is collected or trained here.
name: surface
perception: pose_oracle
robots: [sim, arm]
follow: ["surface_*", "edge3d_*"]
