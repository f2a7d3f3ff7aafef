"""The arm as a model: `planner.robots.model.robot` (the `Robot` class on Drake's
`MultibodyPlant`), `planner.robots.model.files` (built-in models, model files and their
``planner:`` extras), `planner.robots.model.limits` (the limit model).

Nothing is imported here: `planner.robots.model.robot` imports pydrake.
"""
