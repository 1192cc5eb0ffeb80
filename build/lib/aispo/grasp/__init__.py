"""Simulated grasping from depth: rebuild a frame's scene in pybullet, propose a top-down parallel-jaw grasp
from a depth method's point cloud, execute it with a free-floating Panda hand, test success strictly.

Entry points: `aispo grasp-bench` (cli.py), `bench.run_bench`, `trial.run_trial`. See docs/grasp-benchmark.md.
"""
