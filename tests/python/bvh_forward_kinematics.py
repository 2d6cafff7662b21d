"""Reads a BVH file with bvhio (a third-party parser and forward kinematics, not ours) and prints
one JSON object: the frame count and frame time it read, and every joint's world position in
every frame.

    python bvh_forward_kinematics.py FILE.bvh

{"frames": N, "frame_time": s, "joints": {"Hips": [[x, y, z], ...], ...}}
"""
import json
import sys

import bvhio


def main():
    path = sys.argv[1]
    container = bvhio.readAsBvh(path)
    root = bvhio.readAsHierarchy(path)
    layout = root.layout()
    joints = {joint.Name: [] for joint, _, _ in layout}
    for frame in range(container.FrameCount):
        root.loadPose(frame)
        for joint, _, _ in layout:
            p = joint.PositionWorld
            joints[joint.Name].append([p.x, p.y, p.z])
    json.dump(
        {"frames": container.FrameCount, "frame_time": container.FrameTime, "joints": joints},
        sys.stdout,
    )


if __name__ == "__main__":
    main()
