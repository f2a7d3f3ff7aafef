"""Mapping Cartesian trajectories to joints: `planner.robots.mapping.map`
(`map_trajectory`), `planner.robots.mapping.limits` (the limit check and its report),
`planner.robots.mapping.choice` (solution choice along a path, §5.1.3),
`planner.robots.mapping.tracking` (its vectorized branch tracking),
`planner.robots.mapping.dls` (damped least squares, Annexe C), `planner.robots.mapping.rmr`
(Resolved Motion Rate, §5.2), `planner.robots.mapping.mixed_ik` (§5.3),
`planner.robots.mapping.mixed_mj` (§5.4).
"""
