"""Writes walk.bvh: a made-up humanoid (Mixamo-style names, centimetres, y-up) stepping forward, 2 s at 30 fps.

The motion is sinusoids, not capture: hips swing +-25 degrees, knees bend 0..50, arms swing opposite, the root
moves 1.2 m/s along +z and bobs 2 cm. Run it from this folder to regenerate the file (numbers are rounded to
4 decimals, so the file is the same on every machine).
"""

import numpy as np

JOINTS = [  # name, parent, offset (cm)
    ("Hips", None, (0, 95, 0)),
    ("Spine", "Hips", (0, 10, 0)), ("Spine1", "Spine", (0, 15, 0)), ("Neck", "Spine1", (0, 22, 0)),
    ("Head", "Neck", (0, 10, 2)),
    ("LeftShoulder", "Spine1", (5, 18, 0)), ("LeftArm", "LeftShoulder", (12, 0, 0)),
    ("LeftForeArm", "LeftArm", (28, 0, 0)), ("LeftHand", "LeftForeArm", (25, 0, 0)),
    ("RightShoulder", "Spine1", (-5, 18, 0)), ("RightArm", "RightShoulder", (-12, 0, 0)),
    ("RightForeArm", "RightArm", (-28, 0, 0)), ("RightHand", "RightForeArm", (-25, 0, 0)),
    ("LeftUpLeg", "Hips", (9, -5, 0)), ("LeftLeg", "LeftUpLeg", (0, -42, 0)), ("LeftFoot", "LeftLeg", (0, -40, 0)),
    ("LeftToeBase", "LeftFoot", (0, -6, 12)),
    ("RightUpLeg", "Hips", (-9, -5, 0)), ("RightLeg", "RightUpLeg", (0, -42, 0)),
    ("RightFoot", "RightLeg", (0, -40, 0)), ("RightToeBase", "RightFoot", (0, -6, 12)),
]
END_SITES = {"Head": (0, 15, 0), "LeftHand": (15, 0, 0), "RightHand": (-15, 0, 0), "LeftToeBase": (0, 0, 5),
             "RightToeBase": (0, 0, 5)}
ORDER = "Zrotation Yrotation Xrotation"  # as CMU and LaFAN1 write it
T, FPS = 61, 30.0


def hierarchy() -> list[str]:
    out = ["HIERARCHY"]

    def write(name, depth):
        parent_of = {n: p for n, p, _ in JOINTS}
        offset = dict((n, o) for n, _, o in JOINTS)[name]
        pad = "  " * depth
        out.append(f"{pad}{'ROOT' if parent_of[name] is None else 'JOINT'} {name}")
        out.append(pad + "{")
        out.append(f"{pad}  OFFSET {offset[0]:.4f} {offset[1]:.4f} {offset[2]:.4f}")
        channels = "6 Xposition Yposition Zposition " + ORDER if parent_of[name] is None else "3 " + ORDER
        out.append(f"{pad}  CHANNELS {channels}")
        children = [n for n, p, _ in JOINTS if p == name]
        for child in children:
            write(child, depth + 1)
        if name in END_SITES:
            e = END_SITES[name]
            end = f"{pad}    OFFSET {e[0]:.4f} {e[1]:.4f} {e[2]:.4f}"
            out.extend([f"{pad}  End Site", f"{pad}  {{", end, f"{pad}  }}"])
        out.append(pad + "}")

    write("Hips", 0)
    return out


def frames() -> np.ndarray:
    t = np.arange(T) / FPS
    phase = 2 * np.pi * t  # one stride a second
    order = [n for n in dfs_names()]
    zyx = np.zeros((T, len(order), 3))  # Z, Y, X degrees in channel order
    swing = 25 * np.sin(phase)
    for name, sign in (("LeftUpLeg", 1), ("RightUpLeg", -1)):
        zyx[:, order.index(name), 2] = -sign * swing
    for name, shift in (("LeftLeg", 0.0), ("RightLeg", np.pi)):
        zyx[:, order.index(name), 2] = 25 * (1 + np.sin(phase + shift + np.pi / 2))
    for name, sign in (("LeftArm", -1), ("RightArm", 1)):
        zyx[:, order.index(name), 2] = -sign * 0.8 * swing
        zyx[:, order.index(name), 0] = sign * 70  # arms down from the T-pose
    zyx[:, order.index("Spine"), 1] = 6 * np.sin(phase)
    root = np.stack([np.zeros(T), 95 + 2 * np.cos(2 * phase), 120 * t], axis=1)
    return np.concatenate([root, zyx.reshape(T, -1)], axis=1)


def dfs_names() -> list[str]:
    out = []

    def visit(name):
        out.append(name)
        for n, p, _ in JOINTS:
            if p == name:
                visit(n)

    visit("Hips")
    return out


if __name__ == "__main__":
    lines = hierarchy() + ["MOTION", f"Frames: {T}", f"Frame Time: {1 / FPS:.7f}"]
    lines += [" ".join(f"{v:.4f}" for v in row) for row in frames()]
    with open("walk.bvh", "w") as fh:
        fh.write("\n".join(lines) + "\n")
