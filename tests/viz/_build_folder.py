"""A small build folder as `planner build` and its export stage write it (the contract of
the brief's "Show files and build outputs"), for the view tests (imported by module name)."""

import json

import numpy as np

from planner import robots

FANUC = "fanuc_lrmate200ic"


def joint_path(duration=1.0, step=0.01):
    t = np.round(np.arange(0.0, duration + step / 2, step), 9)
    q = np.zeros((t.size, 6))
    q[:, 0] = 0.5 * np.sin(np.pi * t / duration)
    q[:, 1] = 0.2
    q[:, 4] = -1.2
    return t, q


def make_build(folder, *, report_extra=None, with_via=True, with_trajectory=True):
    """Write report.json, joints.csv, trajectory.csv and via_points.csv; returns (t, q, p)."""
    folder.mkdir(parents=True, exist_ok=True)
    t, q = joint_path()
    p = robots.load(FANUC).fk(q)[:, :3, 3]
    report = {"method": "optimized", "duration": float(t[-1]), "via_points": 3,
              "jerk_cost": 1.0, "solve_seconds": 0.1, "robot": FANUC,
              "files": ["trajectory.csv", "via_points.csv", "joints.csv"]}
    report.update(report_extra or {})
    (folder / "report.json").write_text(json.dumps(report), encoding="utf-8")
    rows = "\n".join(",".join(f"{v:.9g}" for v in (ti, *qi)) for ti, qi in zip(t, q, strict=True))
    (folder / "joints.csv").write_text("# s, rad\nt,q1,q2,q3,q4,q5,q6\n" + rows + "\n")
    if with_trajectory:
        zeros = ",0" * 9
        rows = "\n".join(",".join(f"{v:.9g}" for v in (ti, *pi)) + zeros
                         for ti, pi in zip(t, p, strict=True))
        (folder / "trajectory.csv").write_text(
            "# s, m, m/s, m/s2, m/s3\nt,x,y,z,vx,vy,vz,ax,ay,az,jx,jy,jz\n" + rows + "\n")
    if with_via:
        lines = ["# s, m", "t,x,y,z,item,label,kind"]
        for i, k in enumerate([0, 50, 100]):
            kind = "transition" if i == 1 else "primitive"
            lines.append(f"{t[k]:.9g},{p[k, 0]:.9g},{p[k, 1]:.9g},{p[k, 2]:.9g},{i // 2},"
                         f"letter {i},{kind}")
        (folder / "via_points.csv").write_text("\n".join(lines) + "\n")
    return t, q, p
