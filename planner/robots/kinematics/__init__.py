"""Kinematics: `planner.robots.kinematics.dh` (DH tables), `planner.robots.kinematics.ik`
(closed-form IK and the branch ordering), `planner.robots.kinematics.fk` (vectorized
closed-form FK, Jacobian and J̇q̇), `planner.robots.kinematics.so3` (SO(3) helpers),
`planner.robots.kinematics.orientation` (orientation paths, Annexe F). Pure numpy.
"""
