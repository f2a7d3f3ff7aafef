"""Motion-capture file formats: one module per format, each with ``read_raw(path)`` that
returns a `planner.mocap.recording.RawRecording` in the file's own units and axes.

- `planner.mocap.formats.c3d`: C3D through ezc3d (markers only).
- `planner.mocap.formats.bvh`: BVH skeletons, joint positions by forward kinematics.
- `planner.mocap.formats.trc`: OpenSim TRC marker files.
- `planner.mocap.formats.marker_csv`: Vicon Nexus CSV exports and per-coordinate tables.

`planner.mocap.read` picks the module by the file's suffix.
"""
