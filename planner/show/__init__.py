"""Show files (``show.yaml``): the schema as typed dataclasses and a strict loader whose
errors name the key path, the line, the value and what is allowed."""
