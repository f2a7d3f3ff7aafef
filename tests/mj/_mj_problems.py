"""Random via-point problems shared by the MJTO tests (imported by module name: pytest
puts this folder on sys.path, the tests folders having no __init__.py)."""


def random_problem(rng, n, d, rest):
    points = rng.normal(size=(n, d))
    duration = rng.uniform(0.5, 3.0)
    if rest:
        return points, duration, None, None
    return (points, duration, (rng.normal(size=d), rng.normal(size=d)),
            (rng.normal(size=d), rng.normal(size=d)))
