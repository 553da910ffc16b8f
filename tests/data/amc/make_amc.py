"""Writes 07.asf and 07_01.amc: a made-up skeleton in the CMU database's layout (bone names, :units length 0.45,
angle deg, bone axes tilted as CMU's are, dof subsets per bone), written from the Acclaim Skeleton File
Definition V1.10, and 1 s of motion at 120 fps (sinusoids, not capture). Run it from this folder to regenerate
the files (numbers rounded to 6 decimals, so the files are the same on every machine)."""

import numpy as np

# name, parent, direction, length (file units: inches x 0.45), axis (deg, XYZ), dof
BONES = [
    ("lhipjoint", "root", (0.64, -0.77, 0.0), 2.5, (0, 0, 0), ""),
    ("lfemur", "lhipjoint", (0.34, -0.94, 0.0), 7.6, (0, 0, 20), "rx ry rz"),
    ("ltibia", "lfemur", (0.34, -0.94, 0.0), 7.8, (0, 0, 20), "rx"),
    ("lfoot", "ltibia", (0.0, -0.2, 0.98), 2.3, (-90, 7, 20), "rx rz"),
    ("rhipjoint", "root", (-0.64, -0.77, 0.0), 2.5, (0, 0, 0), ""),
    ("rfemur", "rhipjoint", (-0.34, -0.94, 0.0), 7.6, (0, 0, -20), "rx ry rz"),
    ("rtibia", "rfemur", (-0.34, -0.94, 0.0), 7.8, (0, 0, -20), "rx"),
    ("rfoot", "rtibia", (0.0, -0.2, 0.98), 2.3, (-90, -7, -20), "rx rz"),
    ("lowerback", "root", (0.0, 1.0, 0.0), 2.0, (0, 0, 0), "rx ry rz"),
    ("thorax", "lowerback", (0.0, 1.0, 0.0), 4.1, (0, 0, 0), "rx ry rz"),
    ("upperneck", "thorax", (0.0, 1.0, 0.0), 1.6, (0, 0, 0), "rx ry rz"),
    ("head", "upperneck", (0.0, 1.0, 0.0), 1.7, (0, 0, 0), "rx ry rz"),
    ("lclavicle", "thorax", (0.91, 0.41, 0.0), 3.1, (0, 0, -20), "ry rz"),
    ("lhumerus", "lclavicle", (1.0, 0.0, 0.0), 5.0, (0, 0, -90), "rx ry rz"),
    ("lradius", "lhumerus", (1.0, 0.0, 0.0), 3.4, (0, 0, -90), "rx"),
    ("rclavicle", "thorax", (-0.91, 0.41, 0.0), 3.1, (0, 0, 20), "ry rz"),
    ("rhumerus", "rclavicle", (-1.0, 0.0, 0.0), 5.0, (0, 0, 90), "rx ry rz"),
    ("rradius", "rhumerus", (-1.0, 0.0, 0.0), 3.4, (0, 0, 90), "rz rx"),  # a dof order other than x, y, z
]
T, FPS = 120, 120.0


def asf() -> str:
    out = [
        "# made-up skeleton in the CMU layout (tests/data/amc/make_amc.py)",
        ":version 1.10", ":name VICON", ":units", "  mass 1.0", "  length 0.45", "  angle deg",
        ":documentation", "   written for jitterlab's tests from the Acclaim Skeleton File Definition V1.10",
        ":root", "   order TX TY TZ RX RY RZ", "   axis XYZ", "   position 0 0 0", "   orientation 0 0 0",
        ":bonedata",
    ]
    for k, (name, _, direction, length, axis, dof) in enumerate(BONES, start=1):
        d = np.array(direction) / np.linalg.norm(direction)
        out += ["  begin", f"     id {k}", f"     name {name}", f"     direction {d[0]:.6f} {d[1]:.6f} {d[2]:.6f}",
                f"     length {length:.6f}", f"     axis {axis[0]:g} {axis[1]:g} {axis[2]:g}  XYZ"]
        if dof:
            out += [f"    dof {dof}", "    limits " + "\n           ".join("(-180.0 180.0)" for _ in dof.split())]
        out += ["  end"]
    out += [":hierarchy", "  begin"]
    parents = ["root"] + [b[0] for b in BONES]
    for p in parents:
        kids = [b[0] for b in BONES if b[1] == p]
        if kids:
            out.append(f"    {p} {' '.join(kids)}")
    out += ["  end"]
    return "\n".join(out) + "\n"


def amc() -> str:
    t = np.arange(T) / FPS
    phase = 2 * np.pi * t
    out = ["#!OML:ASF 07.asf", ":FULLY-SPECIFIED", ":DEGREES"]
    for f in range(T):
        s, c = np.sin(phase[f]), np.cos(phase[f])
        out.append(str(f + 1))
        root = (0.5 * s, 17.0 + 0.3 * c, 30.0 * t[f], 5 * s, 20 * t[f], 3 * c)  # TX TY TZ RX RY RZ
        out.append("root " + " ".join(f"{v:.6f}" for v in root))
        for k, (name, _, _, _, _, dof) in enumerate(BONES):
            n = len(dof.split())
            if n:
                values = [(10 + 3 * k) * np.sin(phase[f] + 0.7 * k + i) for i in range(n)]
                out.append(name + " " + " ".join(f"{v:.6f}" for v in values))
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    with open("07.asf", "w") as fh:
        fh.write(asf())
    with open("07_01.amc", "w") as fh:
        fh.write(amc())
