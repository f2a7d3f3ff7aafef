"""The strict show-file loader: YAML → `planner.show.schema.Show`, every error located.

PyYAML composes the file into nodes (which carry line marks) with its safe loader; the
nodes are converted field by field against the schema's type hints and `Spec`s. Every
problem becomes a `ShowFileError` (an `InputError`) naming the file, the line, the key
path (``sequence[2].transition.beats``, indices from 0), the value and what is allowed;
unknown keys list the allowed ones and suggest the nearest. The loader collects all the
problems it can find before raising: one error alone is raised as it is, several as one
`ShowFileErrors` listing them, one per line, in file order.

Paths in the file (the robot model, libraries) are relative to the show file's folder.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from planner.errors import InputError
from planner.robots import registry
from planner.show import schema
from planner.show.schema import Show, Spec


class ShowFileError(InputError):
    """One problem in a show file.

    Attributes (besides `InputError`'s): file (str), line (1-based, or ``None`` when the
    problem is the file as a whole) and key (the key path, ``""`` for the root).
    """

    def __init__(self, message: str, *, file: str, line: int | None, key: str = "",
                 value: Any = None, valid: str | None = None):
        self.file = file
        self.line = line
        self.key = key
        source = f"{file}:{line}" if line is not None else file
        super().__init__(message, name=key or None, value=value, valid=valid, source=source)


class ShowFileErrors(InputError):
    """Several problems in one show file; ``errors`` holds them (`ShowFileError`), in file
    order, and the message lists them one per line."""

    def __init__(self, errors):
        self.errors = tuple(errors)
        self.file = self.errors[0].file
        lines = [f"{len(self.errors)} problems in {self.file}:"]
        lines += [f"  {e}" for e in self.errors]
        super().__init__("\n".join(lines))


class _Null:
    def __repr__(self):
        return "null"


_NULL = _Null()
_BAD = object()  # a value that failed to convert (its error is recorded)
_CONSTRUCTOR = yaml.constructor.SafeConstructor()
_FLOAT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
_TYPE_NAMES = {str: "a string", float: "a number", int: "an integer", bool: "true or false"}


def load_show(path) -> Show:
    """Load and validate a show file.

    Checks every key, type and range against the schema, that the robot model and the
    libraries exist and load, that every primitive and every letter of every text exists,
    and the rules between keys (one of primitive/text, one transition form, beats need a
    tempo, …). Paths are resolved against the show file's folder.

    Returns:
        the `Show`, with ``file`` set and ``primitives`` holding the loaded libraries.

    Raises:
        ShowFileError: the one problem found; ShowFileErrors: several (both InputError).
    """
    ctx = _Context(Path(path))
    show = ctx.load()
    ctx.raise_errors()
    return show


def collect_errors(path) -> tuple[Show | None, tuple[ShowFileError, ...]]:
    """As `load_show`, but returns ``(show or None, errors)`` instead of raising."""
    ctx = _Context(Path(path))
    show = ctx.load()
    return (None if ctx.errors else show), tuple(ctx.sorted_errors())


# ------------------------------------------------------------------------- internals
class _Context:
    def __init__(self, path: Path):
        self.path = path
        self.file = str(path)
        self.folder = path.resolve().parent
        self.errors: list[ShowFileError] = []
        self.lines: dict[str, int] = {}      # key path → line of its value
        self.present: set[str] = set()       # key paths written in the file
        self.failed: set[str] = set()        # key paths whose value failed to convert

    # errors --------------------------------------------------------------------------
    def error(self, message, *, key="", line=None, value=None, valid=None):
        if line is None and key in self.lines:
            line = self.lines[key]
        self.errors.append(ShowFileError(message, file=self.file, line=line, key=key,
                                         value=value, valid=valid))

    def sorted_errors(self):
        return sorted(self.errors, key=lambda e: (e.line or 0))

    def raise_errors(self):
        errors = self.sorted_errors()
        if len(errors) == 1:
            raise errors[0]
        if errors:
            raise ShowFileErrors(errors)

    # the document --------------------------------------------------------------------
    def load(self) -> Show | None:
        try:
            text = self.path.read_text(encoding="utf-8")
        except FileNotFoundError:
            self.error("no such show file")
            return None
        except (OSError, UnicodeDecodeError) as exc:
            self.error(f"cannot read the show file: {exc}")
            return None
        for lineno, line in enumerate(text.splitlines(), start=1):
            indent = line[:len(line) - len(line.lstrip(" \t"))]
            if "\t" in indent:
                self.error("a tab in the indentation: YAML indents with spaces only",
                           line=lineno, key="")
                return None
        try:
            root = yaml.compose(text, Loader=yaml.SafeLoader)
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            line = mark.line + 1 if mark is not None else None
            problem = exc.problem or str(exc)
            if "\t" in problem:
                problem += " (tabs are not allowed; use spaces)"
            if "expected a single document" in str(exc):
                problem = "more than one YAML document ('---'): a show is one document"
            self.error(f"not valid YAML: {problem}", line=line)
            return None
        except yaml.YAMLError as exc:
            self.error(f"not valid YAML: {exc}")
            return None
        allowed = ", ".join(schema_fields(Show))
        if root is None or (isinstance(root, yaml.ScalarNode) and root.tag.endswith(":null")):
            self.error("the show file is empty", valid=f"a mapping with the keys {allowed} "
                       "(robot and sequence required)")
            return None
        if not isinstance(root, yaml.MappingNode):
            kind = "a list" if isinstance(root, yaml.SequenceNode) else "a single value"
            self.error(f"the document is {kind}, not a mapping of keys",
                       line=root.start_mark.line + 1, valid=f"a mapping with the keys "
                       f"{allowed}")
            return None
        show = self.convert(root, Show, Spec(doc=""), "")
        if show is _BAD:
            return None
        show = self.resolve(show)
        return show

    # conversion ----------------------------------------------------------------------
    def convert(self, node, tp, spec: Spec, key: str):
        line = node.start_mark.line + 1
        self.lines.setdefault(key, line)
        origin = typing.get_origin(tp)
        args = typing.get_args(tp)
        if origin in (typing.Union, types.UnionType):
            if _is_null(node) and type(None) in args:
                return None
            options = [a for a in args if a is not type(None)]
            if len(options) == 1:
                return self.convert(node, options[0], spec, key)
            return self.scalar_union(node, options, spec, key)
        if dataclasses.is_dataclass(tp):
            return self.dataclass(node, tp, key)
        if origin is tuple:
            return self.sequence(node, args, spec, key)
        if origin is Mapping:
            return self.mapping(node, args, spec, key)
        return self.scalar(node, tp, spec, key)

    def dataclass(self, node, cls, key: str):
        fields = schema_fields(cls)
        if not isinstance(node, yaml.MappingNode):
            self.error(f"must be a mapping of keys, not {_describe(node)}", key=key,
                       line=node.start_mark.line + 1, value=self.value_of(node),
                       valid="keys " + ", ".join(fields))
            return _BAD
        entries = self.entries(node, key)
        if entries is _BAD:
            return _BAD
        kwargs = {}
        bad = False
        for name, (key_node, value_node) in entries.items():
            sub = _join(key, name)
            if name not in fields:
                near = difflib.get_close_matches(name, list(fields), n=1, cutoff=0.6)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                where = f"in '{key}'" if key else "at the top level"
                self.error(f"unknown key '{name}' {where}{hint}", key=sub,
                           line=key_node.start_mark.line + 1,
                           valid="keys " + ", ".join(fields))
                bad = True
                continue
            self.present.add(sub)
            self.lines[sub] = value_node.start_mark.line + 1
            value = self.convert(value_node, fields[name][0], fields[name][1], sub)
            if value is _BAD:
                # Keep going with the default, so that the rest is checked too; the rules
                # between keys skip what failed.
                self.failed.add(sub)
                bad |= fields[name][2]
            else:
                kwargs[name] = value
        for name, (_, fspec, required) in fields.items():
            if required and name not in entries:
                where = f"'{key}'" if key else "the show"
                self.error(f"missing required key '{name}' in {where}", key=_join(key, name),
                           line=node.start_mark.line + 1, valid=fspec.doc)
                bad = True
        if bad:
            self.failed.add(key)
            return _BAD
        return cls(**kwargs)

    def entries(self, node, key: str):
        """The mapping's entries name → (key node, value node); duplicates and non-string
        keys are errors. YAML merge keys (``<<``) are applied."""
        seen: dict[str, int] = {}
        bad = False
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or \
                    key_node.tag != "tag:yaml.org,2002:str":
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                self.error("keys must be plain names", key=key,
                           line=key_node.start_mark.line + 1, value=self.value_of(key_node))
                bad = True
                continue
            name = key_node.value
            line = key_node.start_mark.line + 1
            if name in seen:
                self.error(f"duplicate key '{name}' (first on line {seen[name]})",
                           key=_join(key, name), line=line)
                bad = True
            else:
                seen[name] = line
        if bad:
            return _BAD
        try:
            _CONSTRUCTOR.flatten_mapping(node)
        except yaml.MarkedYAMLError as exc:
            self.error(f"bad merge key: {exc.problem}", key=key,
                       line=node.start_mark.line + 1)
            return _BAD
        return {k.value: (k, v) for k, v in node.value}

    def sequence(self, node, args, spec: Spec, key: str):
        fixed = not (len(args) == 2 and args[1] is Ellipsis)
        element_types = args if fixed else None
        length = len(args) if fixed else spec.length
        element = args[0] if not fixed else None
        inner = _element_type_name(element if element is not None else args[0])
        if not isinstance(node, yaml.SequenceNode):
            want = f"a list of {length} {inner}" if length else f"a list of {inner}"
            self.error(f"must be a list, not {_describe(node)}", key=key,
                       line=node.start_mark.line + 1, value=self.value_of(node),
                       valid=_join_valid(want, _no_length(spec).allowed()))
            return _BAD
        items = node.value
        if length is not None and len(items) != length:
            self.error(f"must have exactly {length} values, found {len(items)}", key=key,
                       line=node.start_mark.line + 1, value=self.value_of(node),
                       valid=_join_valid(f"a list of {length} {inner}",
                                             _no_length(spec).allowed()))
            return _BAD
        if len(items) < spec.min_items:
            self.error(f"must have at least {spec.min_items} item(s), found {len(items)}",
                       key=key, line=node.start_mark.line + 1)
            return _BAD
        element_spec = dataclasses.replace(spec, length=None, min_items=0)
        out = []
        bad = False
        for i, item in enumerate(items):
            tp = element_types[i] if fixed else element
            value = self.convert(item, tp, element_spec, f"{key}[{i}]")
            if value is _BAD and dataclasses.is_dataclass(tp):
                self.failed.add(f"{key}[{i}]")
                value = None     # a placeholder: the other items are still checked
            bad |= value is _BAD
            out.append(value)
        return _BAD if bad else tuple(out)

    def mapping(self, node, args, spec: Spec, key: str):
        if not isinstance(node, yaml.MappingNode):
            self.error(f"must be a mapping of names to folders, not {_describe(node)}",
                       key=key, line=node.start_mark.line + 1, value=self.value_of(node),
                       valid="name: folder, one per line")
            return _BAD
        entries = self.entries(node, key)
        if entries is _BAD:
            return _BAD
        out = {}
        bad = False
        for name, (key_node, value_node) in entries.items():
            sub = f"{key}.{name}"
            self.lines[sub] = value_node.start_mark.line + 1
            if not re.fullmatch(schema.NAME_PATTERN, name):
                self.error("not a valid name", key=sub, line=key_node.start_mark.line + 1,
                           value=name, valid=f"matching {schema.NAME_PATTERN}")
                bad = True
                continue
            value = self.scalar(value_node, args[1], Spec(doc=""), sub)
            if value is _BAD:
                bad = True
            else:
                out[name] = value
        return _BAD if bad else types.MappingProxyType(out)

    def scalar_union(self, node, options, spec: Spec, key: str):
        if isinstance(node, yaml.ScalarNode):
            value = self.value_of(node)
            for tp in options:
                if _scalar_is(value, tp):
                    return self.check_scalar(value, spec, key, node)
        self.error("wrong type", key=key, line=node.start_mark.line + 1,
                   value=self.value_of(node), valid=spec.allowed() or " or ".join(
                       _TYPE_NAMES.get(t, str(t)) for t in options))
        return _BAD

    def scalar(self, node, tp, spec: Spec, key: str):
        line = node.start_mark.line + 1
        if not isinstance(node, yaml.ScalarNode):
            self.error(f"must be {_TYPE_NAMES[tp]}, not {_describe(node)}", key=key,
                       line=line, value=self.value_of(node), valid=spec.allowed() or None)
            return _BAD
        value = self.value_of(node)
        if value is _BAD:
            return _BAD
        if tp is float and isinstance(value, str) and node.style is None \
                and _FLOAT.fullmatch(value):
            value = float(value)   # YAML 1.1 reads 1e-3 (no dot) as a string
        if not _scalar_is(value, tp):
            self.error(f"must be {_TYPE_NAMES[tp]}", key=key, line=line, value=value,
                       valid=spec.allowed() or None)
            return _BAD
        if tp is float:
            value = float(value)
        return self.check_scalar(value, spec, key, node)

    def check_scalar(self, value, spec: Spec, key: str, node):
        line = node.start_mark.line + 1
        if spec.choices is not None and value not in spec.choices:
            near = difflib.get_close_matches(str(value), [str(c) for c in spec.choices],
                                             n=1, cutoff=0.6)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            self.error(f"not an allowed value{hint}", key=key, line=line, value=value,
                       valid=spec.allowed())
            return _BAD
        if isinstance(value, (int, float)) and not isinstance(value, bool) and \
                (spec.low is not None or spec.high is not None or isinstance(value, float)):
            if not spec.contains(float(value)):
                self.error("out of range" if _finite(value) else "must be finite", key=key,
                           line=line, value=value, valid=spec.allowed() or "finite")
                return _BAD
        if isinstance(value, str) and spec.pattern is not None and \
                not re.fullmatch(spec.pattern, value):
            self.error("not a valid name", key=key, line=line, value=value,
                       valid=spec.allowed())
            return _BAD
        return value

    def value_of(self, node):
        """The node's Python value (scalars), or a short description (collections)."""
        if isinstance(node, yaml.SequenceNode):
            if all(isinstance(v, yaml.ScalarNode) for v in node.value):
                values = [self.value_of(v) for v in node.value]
                if _BAD not in values:
                    return values
            return f"a list of {len(node.value)}"
        if isinstance(node, yaml.MappingNode):
            return "a mapping"
        try:
            value = _CONSTRUCTOR.construct_object(node)
        except yaml.constructor.ConstructorError as exc:
            self.error(f"unsupported YAML value: {exc.problem}",
                       line=node.start_mark.line + 1, value=node.value)
            return _BAD
        return _NULL if value is None else value

    # resolution and rules between keys -----------------------------------------------
    def failed_under(self, key: str) -> bool:
        """Whether the value at ``key``, or anything inside it, failed to convert."""
        return any(f == key or f.startswith(key + ".") or f.startswith(key + "[")
                   for f in self.failed)

    def resolve(self, show: Show) -> Show:
        robot = self.resolve_robot(show.robot)
        libraries, primitives = self.resolve_libraries(show.libraries)
        self.check_sequence(show, primitives)
        self.check_orientation(show.orientation)
        self.check_cell(show.cell)
        self.check_outputs(show.outputs)
        self.check_program(robot, show.outputs)
        return dataclasses.replace(
            show, robot=robot, libraries=types.MappingProxyType(libraries),
            primitives=types.MappingProxyType(primitives), file=str(self.path),
            lines=types.MappingProxyType(dict(self.lines)))

    def resolve_robot(self, robot: str) -> str:
        known = registry.names()
        if robot in known:
            return robot
        valid = f"one of {', '.join(known)} or the path of a .urdf/.sdf file"
        path = (self.folder / robot)
        if path.suffix.lower() not in (".urdf", ".sdf"):
            # Case-blind ('ABB_IRB120' is a near miss too); names are case-sensitive.
            lower = {r.lower(): r for r in known}
            near = difflib.get_close_matches(robot.lower(), list(lower), n=1, cutoff=0.6)
            hint = f" (did you mean '{lower[near[0]]}'?)" if near else ""
            self.error(f"unknown robot{hint}", key="robot", value=robot, valid=valid)
            return robot
        if not path.is_file():
            self.error(f"no such robot model file: {path}", key="robot", value=robot,
                       valid=valid)
            return robot
        return str(path.resolve())

    def resolve_libraries(self, libraries):
        from planner.primitives import load_library

        resolved, primitives = {}, {}
        for name, folder in libraries.items():
            key = f"libraries.{name}"
            path = (self.folder / folder).resolve()
            resolved[name] = str(path)
            if not path.is_dir():
                self.error(f"no such library folder: {path}", key=key, value=folder,
                           valid="a folder with a library.json, relative to the show file")
                continue
            try:
                primitives[name] = types.MappingProxyType(load_library(path))
            except InputError as exc:
                self.error(f"the library does not load: {exc}", key=key, value=folder)
        return resolved, primitives

    def check_sequence(self, show: Show, primitives) -> None:
        names = list(show.libraries)
        libraries_ok = not self.failed_under("libraries")
        for i, item in enumerate(show.sequence):
            key = f"sequence[{i}]"
            if item is None:
                continue
            if self.failed_under(f"{key}.primitive") or self.failed_under(f"{key}.text"):
                pass
            elif (item.primitive is None) == (item.text is None):
                self.error("give exactly one of 'primitive' and 'text'", key=key,
                           valid="primitive: library/name, or text: \"...\"")
            elif item.primitive is not None:
                for extra in ("library", "height", "spacing", "space"):
                    if f"{key}.{extra}" in self.present:
                        self.error(f"'{extra}' applies to text items only",
                                   key=f"{key}.{extra}", value=getattr(item, extra))
                if libraries_ok:
                    self.check_primitive(item.primitive, f"{key}.primitive", names,
                                         primitives)
            elif libraries_ok:
                self.check_text(item, key, names, primitives)
            if item.transition is not None and not self.failed_under(f"{key}.transition"):
                self.check_transition(item.transition, f"{key}.transition", show.tempo, i)

    def check_primitive(self, ref: str, key: str, names, primitives) -> None:
        lib, sep, name = ref.partition("/")
        if not sep or not lib or not name:
            self.error("must be 'library/name'", key=key, value=ref,
                       valid="library/name, the library one of " + (", ".join(names)
                                                                    or "(none defined)"))
            return
        if lib not in names:
            self.error(f"unknown library '{lib}'{_hint(lib, names)}", key=key, value=ref,
                       valid="libraries: " + (", ".join(names) or "(none defined)"))
            return
        if lib not in primitives:
            return   # the library itself failed (reported)
        if name not in primitives[lib]:
            available = sorted(primitives[lib])
            self.error(f"library '{lib}' has no primitive '{name}'"
                       f"{_hint(name, available)}", key=key, value=ref,
                       valid=_listing(available))

    def check_text(self, item, key: str, names, primitives) -> None:
        if not item.text.strip():
            self.error("the text is empty", key=f"{key}.text", value=item.text)
            return
        lib = item.library
        if lib is None:
            if len(names) != 1:
                self.error("say which letter library writes the text ('library')",
                           key=f"{key}.text", valid="library: one of " +
                           (", ".join(names) or "(no libraries defined)"))
                return
            lib = names[0]
        elif lib not in names:
            self.error(f"unknown library{_hint(lib, names)}", key=f"{key}.library",
                       value=lib, valid=", ".join(names) or "(no libraries defined)")
            return
        if lib not in primitives:
            return
        missing = sorted({c for c in item.text if not c.isspace() and c not in primitives[lib]})
        not_letters = sorted({c for c in item.text if c in primitives[lib] and
                              primitives[lib][c].frame != "writing_plane"})
        if not_letters:
            self.error(f"library '{lib}' has {', '.join(map(repr, not_letters))} but not "
                       "as letters (drawn in the writing plane)", key=f"{key}.text",
                       value=item.text, valid="primitives with frame 'writing_plane'")
        if missing:
            self.error(f"library '{lib}' has no letter for {', '.join(map(repr, missing))}",
                       key=f"{key}.text", value=item.text,
                       valid=_listing(sorted(primitives[lib])))

    def check_transition(self, tr, key: str, tempo, index: int) -> None:
        if index == 0:
            self.error("the first item has no transition into it", key=key)
            return
        given = [k for k in ("seconds", "beats", "mode") if getattr(tr, k) is not None]
        if len(given) != 1:
            self.error("give exactly one of 'seconds', 'beats' and 'mode'" +
                       (f" (found {', '.join(given)})" if given else ""), key=key,
                       valid="{seconds: S} | {beats: B} | {mode: approximated} | "
                       "{mode: optimized, alpha: A}")
        if f"{key}.alpha" in self.present and tr.mode != "optimized":
            self.error("'alpha' applies to mode 'optimized' only", key=f"{key}.alpha",
                       value=tr.alpha)
        if tr.beats is not None and tempo is None:
            self.error("a transition in beats needs the show's 'tempo'", key=f"{key}.beats",
                       value=tr.beats, valid="tempo: BPM at the top level")

    def check_orientation(self, orientation) -> None:
        key = "orientation"
        if self.failed_under(key):
            return
        if orientation.mode == "keys":
            if not orientation.keys:
                self.error("mode 'keys' needs at least one key orientation",
                           key=f"{key}.keys" if f"{key}.keys" in self.lines else key)
            if f"{key}.rpy" in self.present:
                self.error("'rpy' is the fixed orientation; with mode 'keys' give 'keys' "
                           "only", key=f"{key}.rpy")
            times = [k.time for k in orientation.keys]
            for i in range(1, len(times)):
                if times[i] <= times[i - 1]:
                    self.error("key times must increase strictly",
                               key=f"{key}.keys[{i}].time", value=times[i],
                               valid=f"> {times[i - 1]:g} s")
        elif orientation.keys:
            self.error("key orientations need mode 'keys'", key=f"{key}.keys",
                       valid="mode: keys, or no keys")

    def check_cell(self, cell) -> None:
        if self.failed_under("cell"):
            return
        names = {}
        for i, box in enumerate(cell.boxes):
            if box.name in names or box.name in schema.CONTACT_BODIES:
                self.error("box names must be unique and differ from " +
                           ", ".join(schema.CONTACT_BODIES), key=f"cell.boxes[{i}].name",
                           value=box.name)
            names[box.name] = i
        known = list(names) + list(schema.CONTACT_BODIES)
        for i, (a, b) in enumerate(cell.contact_allowed):
            for j, body in enumerate((a, b)):
                if body not in known:
                    self.error(f"unknown body{_hint(body, known)}",
                               key=f"cell.contact_allowed[{i}][{j}]", value=body,
                               valid=", ".join(known))
            if a == b:
                self.error("a pair names two different bodies",
                           key=f"cell.contact_allowed[{i}]", value=[a, b])

    def check_outputs(self, outputs) -> None:
        if outputs.formats is not None and len(set(outputs.formats)) != len(outputs.formats):
            self.error("a format is listed twice", key="outputs.formats",
                       value=list(outputs.formats))

    def check_program(self, robot: str, outputs) -> None:
        """What the export stage would refuse after the solve, said by the check: a
        program format of another controller, a program name the controller rejects."""
        from planner.export.controllers import controller_for, format_problems

        for k, message, value, valid in format_problems(robot, outputs.formats):
            self.error(message, key=f"outputs.formats[{k}]", value=value, valid=valid)
        found = controller_for(robot)
        problem = None if found is None or not outputs.program else \
            found.name_problem(outputs.program)
        if problem is not None:
            self.error(problem, key="outputs.program", value=outputs.program,
                       valid=found.name_rule)


def schema_fields(cls) -> dict[str, tuple[Any, Spec, bool]]:
    """name → (type, spec, required) of the file's keys of a schema dataclass."""
    hints = typing.get_type_hints(cls, vars(schema))
    out = {}
    for f in dataclasses.fields(cls):
        if f.metadata.get("schema", True) is False:
            continue
        required = f.default is dataclasses.MISSING and \
            f.default_factory is dataclasses.MISSING
        out[f.name] = (hints[f.name], schema.spec_of(f), required)
    return out


def _scalar_is(value, tp) -> bool:
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if tp is str:
        return isinstance(value, str)
    if tp is bool:
        return isinstance(value, bool)
    return False


def _finite(value) -> bool:
    return value == value and value not in (float("inf"), float("-inf"))


def _is_null(node) -> bool:
    return isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:null"


def _describe(node) -> str:
    if isinstance(node, yaml.SequenceNode):
        return "a list"
    if isinstance(node, yaml.MappingNode):
        return "a mapping"
    if _is_null(node):
        return "null"
    return "a single value"


def _element_type_name(tp) -> str:
    if dataclasses.is_dataclass(tp):
        return "mappings"
    if typing.get_origin(tp) is tuple:
        return "lists"
    return {float: "numbers", int: "integers", str: "strings"}.get(tp, "values")


def _no_length(spec: Spec) -> Spec:
    return dataclasses.replace(spec, length=None)


def _join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def _join_valid(*parts) -> str:
    return "; ".join(p for p in parts if p)


def _hint(name: str, options) -> str:
    near = difflib.get_close_matches(name, list(options), n=1, cutoff=0.6)
    return f" (did you mean '{near[0]}'?)" if near else ""


def _listing(names, limit: int = 40) -> str:
    if not names:
        return "(the library is empty)"
    shown = ", ".join(names[:limit])
    return shown + (f", … ({len(names)} in all)" if len(names) > limit else "")
