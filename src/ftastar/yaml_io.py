"""Reading YAML from users safely: UTF-8 only, no duplicate keys, bounded size and depth.

Every YAML ftastar reads (scenarios, sweep specs, generator parameters, ``--param``
values) goes through :func:`load_yaml_file` or :func:`load_yaml_text`, so a hostile
or broken file is a one-line :class:`~ftastar.errors.InputError` naming the file and
line, never a traceback, a hang or an exhausted memory:

* bytes that are not UTF-8 are refused with the offset of the first bad byte;
* a key given twice in one mapping is refused (PyYAML would keep the last silently);
* aliases are counted through: a document whose expansion (every alias followed)
  exceeds :data:`MAX_NODES` nodes is refused before anything is built from it
  (the "billion laughs" alias bomb);
* nesting deeper than :data:`MAX_DEPTH` is refused (no RecursionError).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from .errors import InputError

#: the largest document, counted with every alias expanded (nodes)
MAX_NODES = 2_000_000
#: the deepest nesting of mappings and sequences accepted
MAX_DEPTH = 64
#: the largest YAML file read (bytes)
MAX_BYTES = 64 * 1024 * 1024


def _where(name: str, mark: Any) -> str:
    return f"{name}:{mark.line + 1}" if mark is not None else name


class _Loader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys and oversized or too deep documents."""

    source_name = "<yaml>"

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            seen: set = set()
            for key_node, _ in node.value:
                try:
                    key = self.construct_object(key_node, deep=True)
                    hash(key)
                except (TypeError, yaml.constructor.ConstructorError):
                    continue  # let PyYAML report unhashable keys in its own words
                if key in seen:
                    raise InputError(_where(self.source_name, key_node.start_mark),
                                     f"duplicate key {key!r} (each key may appear once in a mapping)")
                seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def compose_document(self) -> yaml.Node | None:
        node = super().compose_document()
        if node is not None:
            _check_size(node, self.source_name)
        return node


def _check_size(root: yaml.Node, name: str) -> None:
    """Refuse a node graph whose alias-expanded size or depth is over the limits (iterative, memoised)."""
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    on_stack: set[int] = set()
    while stack:
        node, done = stack.pop()
        key = id(node)
        if key in size:
            continue
        children = []
        if isinstance(node, yaml.SequenceNode):
            children = list(node.value)
        elif isinstance(node, yaml.MappingNode):
            children = [n for kv in node.value for n in kv]
        if not done:
            if key in on_stack:
                raise InputError(_where(name, node.start_mark), "a recursive alias (a node that contains itself)")
            on_stack.add(key)
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in size)
            if len(stack) > 4 * MAX_NODES:
                raise InputError(name, f"document too large (more than {MAX_NODES:,} nodes)")
            continue
        on_stack.discard(key)
        s = 1 + sum(size[id(c)] for c in children)
        d = 1 + max((depth[id(c)] for c in children), default=0)
        if s > MAX_NODES:
            raise InputError(_where(name, node.start_mark),
                             f"document too large: more than {MAX_NODES:,} nodes with its aliases expanded")
        if d > MAX_DEPTH:
            raise InputError(_where(name, node.start_mark), f"nested more than {MAX_DEPTH} levels deep")
        size[key] = s
        depth[key] = d


def load_yaml_text(text: str, name: str = "<yaml>") -> Any:
    """Parse YAML text safely (see the module docs); ``name`` labels the messages.

    Parameters
    ----------
    text : str
        The YAML document.
    name : str
        The file name or option it came from (``"--param"``, ``"world.yaml"``).

    Returns
    -------
    any
        The plain Python value (dicts, lists, scalars).

    Raises
    ------
    InputError
        On a syntax error (with its line), a duplicate key, an oversized or too deep document.
    """
    loader = _Loader(text)
    loader.source_name = name
    try:
        return loader.get_single_data()
    except InputError:
        raise
    except yaml.MarkedYAMLError as err:
        problem = (err.problem or str(err)).strip()
        raise InputError(_where(name, err.problem_mark), f"invalid YAML: {problem}") from None
    except yaml.YAMLError as err:
        raise InputError(name, f"invalid YAML: {' '.join(str(err).split())[:200]}") from None
    except RecursionError:
        raise InputError(name, f"nested too deeply to parse (more than {MAX_DEPTH} levels are refused)") from None
    finally:
        loader.dispose()


def read_text_file(path: str | os.PathLike, field: str, max_bytes: int = MAX_BYTES) -> str:
    """Read a UTF-8 text file for a user input, with errors naming ``field``.

    Raises InputError when the path is missing, not a regular file, larger than
    ``max_bytes`` or not UTF-8 (giving the offset of the first bad byte).
    """
    p = Path(path)
    if not p.exists():
        raise InputError(field, f"{str(p)!r} does not exist")
    if not p.is_file():
        raise InputError(field, f"{str(p)!r} is not a regular file")
    try:
        n = p.stat().st_size
        if n > max_bytes:
            raise InputError(field, f"{str(p)!r} is {n:,} bytes; at most {max_bytes:,} are read")
        data = p.read_bytes()
    except OSError as err:
        raise InputError(field, f"cannot read {str(p)!r}: {err.strerror or err}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(field, f"{str(p)!r} is not UTF-8 text (byte 0x{data[err.start]:02x} at offset {err.start}); "
                                "give a YAML text file") from None


def load_yaml_file(path: str | os.PathLike, field: str | None = None) -> Any:
    """Read and parse a YAML file safely; messages name ``field`` (default: the file name)."""
    name = field or str(path)
    return load_yaml_text(read_text_file(path, name), str(path))
