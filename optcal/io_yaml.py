"""The one YAML loader of every optcal file kind (robot, problem, column mapping files).

Safe and strict, so that what a file says is what optcal reads:

- **YAML 1.2 core schema** for plain scalars: ``true``/``false``, ``null``/``~``, decimal, ``0o``
  octal and ``0x`` hex integers, floats with or without a dot (``1e-3`` is a number). YAML 1.1
  forms whose meaning changed are refused with the field named: ``0615`` (octal 397 in YAML 1.1,
  615 in 1.2), sexagesimal ``-1:30`` (-90 in 1.1, text in 1.2), ``1_000`` and ``0b101``. Quote
  the value if it is text. ``yes``/``no``/``on``/``off`` are text (a field that needs a boolean
  says so). Timestamps are text.
- **Limits**: at most :data:`MAX_BYTES` of text, :data:`MAX_DEPTH` levels of nesting (also
  through aliases), :data:`MAX_NODES` values after alias expansion (a "billion laughs" file fails
  at once, and no message ever shows an expanded value), integers of at most
  :data:`MAX_INT_DIGITS` digits; recursive aliases are refused.
- **Keys** are strings and unique in their mapping; merge keys ``<<`` are supported (YAML merge
  key spec: the mapping's own keys override merged ones).
- Only plain data: no Python tags (``!!python/object`` is a constructor error).

Errors are one line: ``<kind> '<path>', line N[, field 'a.b[2].c']: <problem>``; malformed YAML
reads ``... line N: malformed YAML (<parser's problem>)``.
"""
from __future__ import annotations

import re
import sys

PYYAML_NON_PRINTABLE = "[^\x09\x0A\x0D\x20-\x7E\x85\xA0-\uD7FF\uE000-\uFFFD\U00010000-\U0010ffff]"
"""The character class PyYAML's reader compiles at import (``yaml.reader.Reader.NON_PRINTABLE``)."""
NON_PRINTABLE = "[\x00-\x08\x0B\x0C\x0E-\x1F\x7F-\x84\x86-\x9F\uD800-\uDFFF\uFFFE\uFFFF]"
"""The same characters, spelled as the ranges the printable ones leave out."""


def _seed_pyyaml_pattern() -> None:
    """Start-up: Python's ``re`` takes 13 ms to compile :data:`PYYAML_NON_PRINTABLE` (a class
    reaching U+10FFFF), a twentieth of ``optcal identify``; :data:`NON_PRINTABLE`, which matches
    the same characters (a test checks every code point), compiles in 1 ms. It is put in ``re``'s
    cache under PyYAML's pattern before ``yaml`` is imported, so the import finds it compiled. A
    Python whose ``re`` keeps no such cache compiles PyYAML's pattern itself (nothing else changes)."""
    cache = getattr(re, "_cache", None)
    if isinstance(cache, dict) and "yaml" not in sys.modules:
        cache.setdefault((str, PYYAML_NON_PRINTABLE, 0), re.compile(NON_PRINTABLE))


_seed_pyyaml_pattern()

import yaml  # noqa: E402 (after the seed)

from .errors import ModelError, ProblemError
from .io_read import read_text

MAX_BYTES = 4 * 2**20
"""Largest YAML file (4 MiB)."""
MAX_DEPTH = 64
"""Deepest nesting of mappings and lists (counting through aliases)."""
MAX_NODES = 100_000
"""Most values (scalars, lists, mappings) of a document after alias expansion."""
MAX_INT_DIGITS = 30
"""Longest integer literal (digits); larger magnitudes are written as floats (``1e40``)."""

_MERGE = "tag:yaml.org,2002:merge"
_STR = "tag:yaml.org,2002:str"
_INT = "tag:yaml.org,2002:int"
_YAML11_ONLY = (
    (re.compile(r"[-+]?0[0-9]+"), "a YAML 1.1 octal number ({yaml11}) and a YAML 1.2 decimal one"),
    (re.compile(r"[-+]?[1-9][0-9_]*(:[0-5]?[0-9])+|[-+]?[0-9][0-9_]*(:[0-5]?[0-9])+\.[0-9_]*"),
     "a YAML 1.1 sexagesimal number ({yaml11})"),
    (re.compile(r"[-+]?[0-9][0-9_]*_[0-9_]*(\.[0-9_]*)?([eE][-+]?[0-9]+)?"), "a YAML 1.1 number with '_'"),
    (re.compile(r"[-+]?0b[01_]+"), "a YAML 1.1 binary number"),
)


class _Refused(Exception):
    """A document that parses but breaks a rule of the module docstring."""

    def __init__(self, problem: str, node=None, path: str | None = None):
        super().__init__(problem)
        self.problem, self.path = problem, path
        self.line = None if node is None else node.start_mark.line + 1


try:  # libyaml's scanner and parser (C, iterative): the events 15x faster than in Python
    from yaml._yaml import CParser as _Parser
except ImportError:  # PyYAML without libyaml: the Python reader, scanner and parser
    _Parser = None


class _Composer(yaml.composer.Composer):
    """The Python composer with a nesting limit (libyaml's own composer recurses in C without one)."""

    def compose_node(self, parent, index):
        depth = getattr(self, "_depth", 0) + 1
        if depth > MAX_DEPTH:
            raise _Refused(f"nested deeper than {MAX_DEPTH} levels", self.peek_event())
        self._depth = depth
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth = depth - 1


if _Parser is not None:
    class _Loader(_Composer, _Parser, yaml.constructor.SafeConstructor, yaml.resolver.Resolver):
        """libyaml's events, then the Python composer, the safe constructor and the resolvers below."""

        yaml_implicit_resolvers: dict = {}

        def __init__(self, stream):
            _Parser.__init__(self, stream)
            _Composer.__init__(self)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)
else:
    class _Loader(_Composer, yaml.SafeLoader):
        """SafeLoader with the YAML 1.2 core schema resolvers below and a nesting limit."""

        yaml_implicit_resolvers: dict = {}


for _tag, _regexp, _first in (
        ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
        ("tag:yaml.org,2002:int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
        ("tag:yaml.org,2002:float", r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                                    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$", "-+0123456789."),
        ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
        (_MERGE, r"^(?:<<)$", "<")):
    _Loader.add_implicit_resolver(_tag, re.compile(_regexp), list(_first))


def reads_as_string(text: str) -> bool:
    """A plain (unquoted) YAML scalar ``text`` is read back as a string by :func:`load_yaml_text`
    (YAML 1.2 core schema: ``1e3`` is a number there, so a writer must quote it)."""
    return _Loader.resolve(_Loader, yaml.ScalarNode, text, (True, False)) == "tag:yaml.org,2002:str"


def _construct_int(loader, node):
    return int(loader.construct_scalar(node), 0)  # decimal, 0o, 0x (leading zeros refused before)


_Loader.add_constructor(_INT, _construct_int)


def _children(node):
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for kv in node.value for n in kv]
    return []


def _check_size(root) -> None:
    """Expanded size and depth of the node graph (aliases are shared nodes), memoized."""
    memo: dict = {}
    on_path: set = set()

    def visit(node, depth):
        key = id(node)
        if key in memo:
            return memo[key]
        if key in on_path:
            raise _Refused("recursive alias (a value that contains itself)", node)
        if depth > MAX_DEPTH:
            raise _Refused(f"nested deeper than {MAX_DEPTH} levels (through aliases)", node)
        on_path.add(key)
        size = 1
        for child in _children(node):
            size += visit(child, depth + 1)
            if size > MAX_NODES:
                raise _Refused(f"aliases expand to more than {MAX_NODES} values", node)
        on_path.discard(key)
        memo[key] = size
        return size

    visit(root, 1)


def _field(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _check_scalar(node, path) -> None:
    if node.style or node.tag not in (_STR, _INT):  # quoted, or a float/bool/null (plain: None, or '' from libyaml)
        return
    text = node.value
    if node.tag == _INT and len(text.lstrip("+-")) > MAX_INT_DIGITS:
        raise _Refused(f"integer of {len(text.lstrip('+-'))} digits (at most {MAX_INT_DIGITS}; "
                       f"write large values as floats, e.g. 1e40)", node, path)
    for pattern, meaning in _YAML11_ONLY:
        if pattern.fullmatch(text):
            shown = text if len(text) <= 40 else text[:40] + "..."
            yaml11 = yaml.safe_load(text) if len(text) <= 40 else "?"
            raise _Refused(f"'{shown}' is {meaning.format(yaml11=yaml11)}: ambiguous, write it "
                           f"as a plain decimal number, or quote it if it is text", node, path)


def _check_mapping(node, path) -> None:
    seen: dict = {}
    for key, value in node.value:
        if key.tag == _MERGE:
            ok = isinstance(value, yaml.MappingNode) or (
                isinstance(value, yaml.SequenceNode) and all(isinstance(v, yaml.MappingNode) for v in value.value))
            if not ok:
                raise _Refused("merge key '<<' needs a mapping or a list of mappings", key, path or None)
            if "<<" in seen:
                raise _Refused("malformed YAML (duplicated key '<<')", key)
            seen["<<"] = key
            continue
        if not isinstance(key, yaml.ScalarNode) or key.tag != _STR:
            shown = key.value if isinstance(key, yaml.ScalarNode) else f"a {key.id}"
            raise _Refused(f"key {str(shown)[:40]!r} is not a string (keys are names; quote it)",
                           key, path or None)
        if key.value in seen:
            raise _Refused(f"malformed YAML (duplicated key '{key.value[:80]}')", key)
        seen[key.value] = key


def _check_values(root) -> None:
    """Keys and YAML 1.1-only scalars, every node once (the first path to it names the field)."""
    done: set = set()
    stack = [(root, "")]
    while stack:
        node, path = stack.pop()
        if id(node) in done:
            continue
        done.add(id(node))
        if isinstance(node, yaml.ScalarNode):
            _check_scalar(node, path or None)
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((v, f"{path}[{i}]") for i, v in enumerate(node.value, start=1))
        elif isinstance(node, yaml.MappingNode):
            _check_mapping(node, path)
            for key, value in node.value:
                stack.append((value, path if key.tag == _MERGE else _field(path, str(key.value))))


def _error_class(kind: str):
    return ModelError if kind == "robot file" else ProblemError


def load_yaml_text(text: str, kind: str, path, err=None):
    """Parse YAML ``text`` (the file ``path`` of ``kind``) under the rules of the module docstring.

    Returns
    -------
    object
        Plain data: dict, list, str, int, float, bool or None (None for an empty document).

    Raises
    ------
    err (default: ModelError for robot files, ProblemError otherwise)
        One line naming ``kind``, ``path``, the line and, where known, the field.
    """
    err = err or _error_class(kind)
    loader = None
    try:
        loader = _Loader(text)  # checks the characters already
        root = loader.get_single_node()
        if root is None:
            return None
        _check_size(root)
        _check_values(root)
        return loader.construct_document(root)
    except _Refused as exc:
        line = f", line {exc.line}" if exc.line is not None else ""
        fieldname = f", field '{exc.path}'" if exc.path else ""
        raise err(f"{kind} '{path}'{line}{fieldname}: {exc.problem}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = f", line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        if problem == "exceeded maximum nesting depth":  # libyaml's own limit (deeper than ours)
            raise err(f"{kind} '{path}'{line}: nested deeper than {MAX_DEPTH} levels") from None
        raise err(f"{kind} '{path}'{line}: malformed YAML ({problem})") from None
    except (ValueError, TypeError, OverflowError) as exc:  # e.g. an explicit !!int tag on text
        raise err(f"{kind} '{path}': malformed YAML ({type(exc).__name__}: {str(exc)[:120]})") from None
    finally:
        if loader is not None:
            loader.dispose()


def safe_load_yaml(path, kind: str, err=None):
    """Read and parse the YAML file ``path`` (see :func:`load_yaml_text`; at most :data:`MAX_BYTES`)."""
    err = err or _error_class(kind)
    return load_yaml_text(read_text(path, kind, err, limit=MAX_BYTES), kind, path, err)
