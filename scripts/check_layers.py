#!/usr/bin/env python3
"""The layers point one way: each folder includes only the vsgrasp headers of the
layers below it, and MuJoCo only inside drivers/sim.

Usage: check_layers.py [ROOT]   (default: the repository this script is in)
Prints every include that crosses a layer the wrong way as FILE:LINE: what and
exits 1 when there is one.

  clouds                 -> clouds
  perception             -> clouds, perception
  drivers/rosbag2        -> clouds, rosbag2
  drivers (+ dynamixel, rosbag, ros, sim) -> clouds, drivers, dynamixel, rosbag, rosbag2, ros, sim
  grasp (the task)       -> + perception, grasp
  grasp/experiments      -> + experiments
  grasp/cli, viewer      -> everything
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent
DRIVERS = {"clouds", "drivers", "dynamixel", "rosbag", "rosbag2", "ros", "sim"}
# (folder, headers it may include), the first matching folder wins.
LAYERS = [
    ("grasp/cli", None),
    ("viewer", None),
    ("grasp/experiments", DRIVERS | {"perception", "grasp", "experiments"}),
    ("grasp", DRIVERS | {"perception", "grasp"}),
    ("drivers/rosbag2", {"clouds", "rosbag2"}),  # ROS 2 recordings and MCAP: the grasp task writes run.mcap with it
    ("drivers", DRIVERS),
    ("perception", {"clouds", "perception"}),
    ("clouds", {"clouds"}),
]
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^">]+)[">]')


def main():
    bad = []
    for folder, allowed in LAYERS:
        for f in sorted((ROOT / folder).rglob("*")):
            if f.suffix not in (".h", ".hpp", ".cpp") or not f.is_file():
                continue
            rel = f.relative_to(ROOT).as_posix()
            if any(rel.startswith(other + "/") for other, _ in LAYERS if other != folder and other.startswith(folder + "/")):
                continue  # a deeper layer's file: checked there
            for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                inc = m.group(1)
                if inc.startswith("mujoco/") and not rel.startswith("drivers/sim/src/"):
                    bad.append(f"{rel}:{n}: includes MuJoCo ({inc}) outside drivers/sim/src")
                parts = inc.split("/")
                if allowed is not None and len(parts) >= 3 and parts[0] == "vsgrasp" and parts[1] not in allowed:
                    bad.append(f"{rel}:{n}: {folder} includes {inc} (allowed: {', '.join(sorted(allowed))})")
    for b in bad:
        print(b)
    if bad:
        print(f"{len(bad)} include(s) against the layers")
        return 1
    print("layers: every include points down")
    return 0


if __name__ == "__main__":
    sys.exit(main())
