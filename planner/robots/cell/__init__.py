"""The robot cell: `planner.robots.cell.scene` (the arm, its tool, the sheet and the boxes
as a Drake `MultibodyPlant` + `SceneGraph` diagram) and `planner.robots.cell.collision`
(collision checking along joint paths). No viewer here (see `planner.viz.meshcat`).
"""
