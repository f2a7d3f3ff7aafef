"""The command line restates a few library facts so that ``planner --help`` stays fast
(0.1 s; importing numpy and scipy would add 0.5 s): each is checked here against the
library, so the two cannot drift apart."""

import inspect

import click

from planner.cli.main import main


def _option(command: click.Command, name: str) -> click.Option:
    for param in command.params:
        if isinstance(param, click.Option) and name in param.opts:
            return param
    raise AssertionError(f"{command.name} has no option {name}")


def test_trajectory_method_choices_are_the_mjto_methods():
    from planner.mj import MJTO_METHODS

    method = _option(main.commands["trajectory"], "--method")
    assert tuple(method.type.choices) == MJTO_METHODS


def test_mocap_defaults_are_the_pipelines():
    from planner.mocap import pipeline

    group = main.commands["mocap"]
    prepare = inspect.signature(pipeline.prepare).parameters
    cut = inspect.signature(pipeline.cut).parameters
    fit = inspect.signature(pipeline.fit_span).parameters
    imp = group.commands["import"]
    assert _option(imp, "--cutoff").default == prepare["cutoff"].default
    assert _option(imp, "--max-gap").default == prepare["max_gap"].default
    assert _option(group.commands["list"], "--max-gap").default == prepare["max_gap"].default
    assert _option(imp, "--min-duration").default == cut["min_duration"].default
    assert _option(imp, "--threshold").default == cut["threshold"].default
    assert _option(imp, "--max-via-points").default == fit["max_via_points"].default
