"""Safe YAML reading that remembers where every node came from.

Mission files are read with a subclass of :class:`yaml.SafeLoader`: plain data only (no tag
that would build a Python object, and none we do not know), duplicate keys rejected, and
aliases counted while the document is composed, so an alias bomb fails before anything
expands it. The data is built from the node tree here rather than by the constructor, which
is what lets :class:`SourceMap` record a 1-based (line, col) for every mapping key, every
value and every sequence item, by path.
"""

from __future__ import annotations

import codecs
import re
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from missionkit.mission.base import Path
from missionkit.mission.errors import Diagnostic, MissionInvalid, describe, dotted

#: Nodes a document may have once every alias is expanded (a mission has a few hundred).
MAX_NODES = 100_000
#: Nesting depth of collections (a mission needs about ten).
MAX_DEPTH = 100
#: Bytes read from a file at most; a larger file is not a mission.
MAX_BYTES = 4 * 1024 * 1024

_YAML = "tag:yaml.org,2002:"
_SCALAR_TAGS = frozenset(_YAML + t for t in ("null", "bool", "int", "float", "str", "timestamp"))
_SEQ_TAG = _YAML + "seq"
_MAP_TAG = _YAML + "map"
_MERGE_TAG = _YAML + "merge"
_VALUE_TAG = _YAML + "value"  # the resolver's tag for a plain '=': just a string to us


@dataclass(frozen=True)
class Mark:
    """A 1-based place in a source (a file, or the text of a ``--set`` option)."""

    file: str
    line: int
    col: int


@dataclass
class SourceMap:
    """Marks of a document's nodes, by path: the value's, and for mapping entries the key's."""

    values: dict[Path, Mark] = field(default_factory=dict)
    keys: dict[Path, Mark] = field(default_factory=dict)
    #: Paths of block (indented) collections: their value mark is their first child's.
    blocks: set[Path] = field(default_factory=set)

    def _existing(self, path: Path) -> Path:
        while path and path not in self.values:
            path = path[:-1]
        return path

    def value(self, path: Path) -> Mark:
        """Where the value at ``path`` starts (or its nearest existing ancestor's)."""
        return self.values[self._existing(path)]

    def key(self, path: Path) -> Mark:
        """Where the key of the entry at ``path`` is (its value's mark when it has no key)."""
        path = self._existing(path)
        return self.keys.get(path) or self.values[path]

    def at(self, path: Path) -> Mark:
        """The place to show for a problem with the node at ``path``.

        A scalar or a flow collection: the value itself. A block collection: the key that
        introduces it, since the value mark would be the line of its first child.
        """
        path = self._existing(path)
        if path in self.blocks and path in self.keys:
            return self.keys[path]
        return self.values[path]

    def graft(self, prefix: Path, other: SourceMap, key: Mark | None) -> None:
        """Replace everything at and under ``prefix`` by ``other`` (the marks of a new value)."""
        n = len(prefix)
        for table in (self.values, self.keys):
            for p in [p for p in table if p[:n] == prefix]:
                del table[p]
        self.blocks = {p for p in self.blocks if p[:n] != prefix}
        self.values.update({prefix + p: m for p, m in other.values.items()})
        self.keys.update({prefix + p: m for p, m in other.keys.items() if p})
        self.blocks |= {prefix + p for p in other.blocks}
        if key is not None:
            self.keys[prefix] = key


class _Stop(Exception):
    """Composition cannot go on (alias bomb, recursion, depth)."""

    def __init__(self, mark: yaml.Mark, message: str) -> None:
        super().__init__(message)
        self.mark = mark
        self.message = message


class SafeSourceLoader(yaml.SafeLoader):
    """A ``SafeLoader`` that bounds alias expansion and nesting while composing.

    Every composed node gets its *expanded* size (1 + its children's, an alias counting as
    the whole node it names), so the first collection that would exceed :data:`MAX_NODES`
    stops composition: the cost is linear in the text, never in the expansion.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._sizes: dict[int, int] = {}
        self._depth = 0
        self._written = 0  # nodes in the text itself (aliases not expanded)

    def compose_node(self, parent: Node | None, index: int) -> Node | None:
        event = self.peek_event()  # type: ignore[no-untyped-call]
        is_alias = isinstance(event, yaml.AliasEvent)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Stop(event.start_mark, f"nested more than {MAX_DEPTH} levels deep")
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if node is None:
            return None
        if is_alias:
            size = self._sizes.get(id(node))
            if size is None:
                raise _Stop(
                    event.start_mark,
                    f"alias '*{event.anchor}' refers to a node that contains it "
                    "(recursive aliases are not allowed)",
                )
        else:
            self._written += 1
            if self._written > MAX_NODES:  # a long text, found before its end
                raise _Stop(
                    event.start_mark, f"the file holds more than {MAX_NODES} values: not a mission"
                )
            size = 1
            if isinstance(node, SequenceNode):
                size += sum(self._sizes[id(c)] for c in node.value)
            elif isinstance(node, MappingNode):
                size += sum(self._sizes[id(k)] + self._sizes[id(v)] for k, v in node.value)
            self._sizes[id(node)] = size
        if size > MAX_NODES:
            raise _Stop(
                event.start_mark,
                f"the document expands to more than {MAX_NODES} values through its aliases "
                "(an alias bomb?)",
            )
        return node


# YAML 1.1 (PyYAML) reads 1e-3 and 1.0e3 as strings; a mission author means numbers.
_EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")
SafeSourceLoader.add_implicit_resolver(_YAML + "float", _EXPONENT_FLOAT, list("-+0123456789"))


class SafeSourceDumper(yaml.SafeDumper):
    """Writes what :class:`SafeSourceLoader` reads back the same: the string "1e3" quoted,
    where the plain dumper (whose YAML 1.1 reads it as a string) leaves it bare."""


SafeSourceDumper.add_implicit_resolver(_YAML + "float", _EXPONENT_FLOAT, list("-+0123456789"))


def dump(data: object) -> str:
    """YAML text of ``data`` (plain data: safe dumping only) that this module loads back to
    the same data."""
    return yaml.dump(data, Dumper=SafeSourceDumper, sort_keys=False, allow_unicode=True, width=100)


def _tag_name(tag: str) -> str:
    return "!!" + tag[len(_YAML) :] if tag.startswith(_YAML) else tag


def _kind(node: Node) -> str:
    if isinstance(node, MappingNode):
        return "a mapping"
    if isinstance(node, SequenceNode):
        return "a list"
    return "a value"


class _Builder:
    """Builds plain data from a node tree, recording marks and collecting problems."""

    def __init__(self, loader: SafeSourceLoader, file: str, col_offset: int) -> None:
        self.loader = loader
        self.file = file
        self.col_offset = col_offset
        self.map = SourceMap()
        self.problems: dict[tuple[int, int], Diagnostic] = {}

    def mark(self, m: yaml.Mark) -> Mark:
        return Mark(self.file, m.line + 1, m.column + 1 + (self.col_offset if m.line == 0 else 0))

    def problem(self, m: yaml.Mark, path: Path, message: str) -> None:
        mk = self.mark(m)
        # An aliased node is visited once per alias: report its problem once.
        diagnostic = Diagnostic(mk.file, mk.line, mk.col, dotted(path), message)
        self.problems.setdefault((mk.line, mk.col), diagnostic)

    def build(self, node: Node, path: Path) -> Any:
        self.map.values[path] = self.mark(node.start_mark)
        if isinstance(node, ScalarNode):
            return self.scalar(node, path)
        assert isinstance(node, SequenceNode | MappingNode)
        if node.tag not in (_SEQ_TAG, _MAP_TAG):
            self.bad_tag(node, path)
            return _INVALID
        if not node.flow_style:
            self.map.blocks.add(path)
        if isinstance(node, SequenceNode):
            return [self.build(child, (*path, i)) for i, child in enumerate(node.value)]
        out: dict[Any, Any] = {}
        for key_node, value_node in self.entries(node, path):
            key = self.key(key_node, path)
            if key is _INVALID:
                continue
            self.map.keys[(*path, key)] = self.mark(key_node.start_mark)
            out[key] = self.build(value_node, (*path, key))
        return out

    def bad_tag(self, node: Node, path: Path) -> None:
        self.problem(
            node.start_mark,
            path,
            f"unsupported YAML tag '{_tag_name(node.tag)}': a mission holds plain data "
            "(mappings, lists, strings, numbers, booleans, null); nothing was constructed",
        )

    def scalar(self, node: ScalarNode, path: Path) -> Any:
        if node.tag == _VALUE_TAG:
            return node.value
        if node.tag not in _SCALAR_TAGS:
            self.bad_tag(node, path)
            return _INVALID
        try:
            return self.loader.construct_object(node)
        except (ValueError, KeyError, AttributeError, TypeError, yaml.YAMLError):
            # e.g. `!!int abc`, or a plain 2024-13-45 that the resolver took for a date
            hint = " (quote it if it is text)" if node.style is None else ""
            message = f"{describe(node.value)} is not a valid {_tag_name(node.tag)}{hint}"
            self.problem(node.start_mark, path, message)
            return _INVALID

    def key(self, node: Node, path: Path) -> Any:
        if not isinstance(node, ScalarNode):
            self.problem(
                node.start_mark, path, f"a mapping key must be a plain value, not {_kind(node)}"
            )
            return _INVALID
        key = self.scalar(node, path)
        if key is not _INVALID and not isinstance(key, str):  # every key here is a name
            self.problem(
                node.start_mark,
                path,
                f"the key {node.value!r} reads as {describe(key)}, not as a name (YAML 1.1: "
                f"on/off/yes/no are booleans, ~ is null): quote it if it is one",
            )
            return _INVALID
        return key

    def entries(self, node: MappingNode, path: Path) -> list[tuple[Node, Node]]:
        """The mapping's (key, value) pairs with ``<<`` merges resolved, later pairs winning.

        Duplicate explicit keys are problems; a merged key is overridden silently, as the
        merge-key spec says (earlier merge sources win over later ones).
        """
        merged: list[tuple[Node, Node]] = []
        explicit: list[tuple[Node, Node]] = []
        first: dict[Any, Node] = {}
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG:
                sources = value_node.value if isinstance(value_node, SequenceNode) else [value_node]
                for source in reversed(sources):
                    if isinstance(source, MappingNode):
                        merged.extend(self.entries(source, path))
                    else:
                        self.problem(
                            source.start_mark,
                            path,
                            f"'<<' merges mappings only, not {_kind(source)}",
                        )
                continue
            explicit.append((key_node, value_node))
            key: Any = self.scalar(key_node, path) if isinstance(key_node, ScalarNode) else _INVALID
            if key is _INVALID:
                continue  # reported by build()
            earlier = first.setdefault(key, key_node)
            if earlier is not key_node:
                line = self.mark(earlier.start_mark).line
                self.problem(
                    key_node.start_mark,
                    (*path, key),
                    f"duplicate key '{key}': first at line {line}, again here "
                    "(a key may appear once in a mapping)",
                )
        return merged + explicit


_INVALID = object()


def _syntax_message(e: yaml.MarkedYAMLError, text: str) -> str:
    """PyYAML's account of a syntax error, in the words of the mistake where there are
    some: a key indented to no mapping's column, a tab."""
    message = (e.problem or e.context or "invalid YAML").removeprefix("but ")
    at, context = e.problem_mark, e.context_mark
    if (
        at is not None
        and context is not None
        and e.problem is not None
        and e.problem.startswith("expected <block end>")
        and e.context == "while parsing a block mapping"
    ):
        return (
            f"this line is indented to no mapping's keys: the mapping at line "
            f"{context.line + 1} has its keys at column {context.column + 1} (indent it as "
            "they are, or end the line above with ':' to start a mapping under it)"
        )
    keys = _item_keys_column(e, text)
    if keys is not None and context is not None:
        return (
            f"this line is indented to no mapping's keys: the list item at line "
            f"{context.line + 1} has its keys at column {keys} (indent it as they are)"
        )
    if e.problem == "mapping values are not allowed here":
        return (
            "a ':' inside a value (this line indented deeper than the keys above it, or a "
            "value holding ': ', to be quoted)"
        )
    if e.context and e.problem and context is not None:
        message += f" ({e.context} at line {context.line + 1}, column {context.column + 1})"
    if "'\\t'" in message and at is not None:
        lines = text.splitlines()
        before = lines[at.line][: at.column] if at.line < len(lines) else ""
        indenting = not before.strip()
        message += " (indent with spaces, not tabs)" if indenting else " (a space, not a tab)"
    return message


def _item_keys_column(e: yaml.MarkedYAMLError, text: str) -> int | None:
    """The column (1-based) of a list item's mapping keys when the error is a line indented
    between the item's '-' and those keys ("- name: a" then " behaviors: ..."), else None."""
    at, context = e.problem_mark, e.context_mark
    if at is None or context is None or e.context != "while parsing a block collection":
        return None
    lines = text.splitlines()
    if context.line >= len(lines) or not (e.problem or "").startswith("expected <block end>"):
        return None
    item = lines[context.line]
    if item[context.column : context.column + 2] != "- ":
        return None
    keys = len(item) - len(item[context.column + 1 :].lstrip(" "))
    return keys + 1 if context.column < at.column < keys else None


def _line_col(text: str, index: int) -> tuple[int, int]:
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def parse_text(
    text: str, file: str, *, document: bool = True, col_offset: int = 0
) -> tuple[Any, SourceMap]:
    """Parse YAML ``text`` into plain data and its :class:`SourceMap`.

    ``document``: the text is a whole file, which must be a non-empty mapping. Otherwise it
    is a value (a ``--set`` option's), ``col_offset`` characters into its source line.
    Raises :class:`MissionInvalid` with every problem found.
    """

    def fail(line: int, col: int, message: str) -> MissionInvalid:
        col += col_offset if line == 1 else 0
        return MissionInvalid([Diagnostic(file, line, col, "", message)])

    loader: SafeSourceLoader | None = None
    try:
        loader = SafeSourceLoader(text)
        node = loader.get_single_node()
        if node is None:
            if document:
                raise fail(1, 1, "the file is empty: a mission is a mapping of keys to values")
            return None, SourceMap(values={(): Mark(file, 1, 1 + col_offset)})
        builder = _Builder(loader, file, col_offset)
        data = builder.build(node, ())
    except _Stop as e:
        raise fail(e.mark.line + 1, e.mark.column + 1, e.message) from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        raise fail(line, col, _syntax_message(e, text)) from None
    except yaml.reader.ReaderError as e:
        line, col = _line_col(text, e.position)
        char = e.character if isinstance(e.character, int) else ord(e.character)
        if 0xDC80 <= char <= 0xDCFF:  # a byte the command line could not decode (PEP 383)
            raise fail(line, col, f"byte {char - 0xDC00:#04x} is not UTF-8 text") from None
        raise fail(line, col, f"control character {char:#06x} is not allowed in YAML") from None
    except RecursionError:
        raise fail(1, 1, "the document is nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()
    if builder.problems:
        raise MissionInvalid(sorted(builder.problems.values(), key=lambda d: (d.line, d.col)))
    if document and not isinstance(data, dict):
        top = builder.map.values[()]
        message = f"the top level must be a mapping of keys to values, got {describe(data)}"
        raise MissionInvalid([Diagnostic(file, top.line, top.col, "", message)])
    return data, builder.map


# UTF-32 first: its little-endian BOM starts with UTF-16's.
_BOMS = (
    (codecs.BOM_UTF32_LE, "utf-32"),
    (codecs.BOM_UTF32_BE, "utf-32"),
    (codecs.BOM_UTF16_LE, "utf-16"),
    (codecs.BOM_UTF16_BE, "utf-16"),
)


def _decode(raw: bytes, file: str) -> str:
    for bom, codec in _BOMS:
        if raw.startswith(bom):
            encoding = codec
            break
    else:
        encoding = "utf-8-sig"
    if encoding != "utf-8-sig" and len(raw) > len(bom) and b"\0" not in raw[len(bom) :]:
        # A mission's keys are ASCII, which UTF-16 and UTF-32 write with zero bytes: bytes
        # that only start like a BOM decode to nonsense (CJK, mostly), not to an error.
        message = (
            f"not {encoding.upper()} text, though its first bytes are that encoding's "
            f"byte-order mark ({' '.join(f'{b:#04x}' for b in bom)}): not a text file?"
        )
        raise MissionInvalid([Diagnostic(file, 1, 1, "", message)])
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as e:
        # utf-8-sig counts from after its BOM; the UTF-16/32 codecs from the file's start
        start = e.start + (3 if encoding == "utf-8-sig" and raw.startswith(codecs.BOM_UTF8) else 0)
        before = raw[:start].decode(encoding, "replace")  # the text up to the bad bytes
        line = before.count("\n") + 1
        col = len(before) - (before.rfind("\n") + 1) + 1
        name = "UTF-8" if encoding == "utf-8-sig" else f"{encoding.upper()} (its BOM says so)"
        message = f"not {name} text: byte {raw[start]:#04x} cannot be decoded"
        raise MissionInvalid([Diagnostic(file, line, col, "", message)]) from None


def yaml_files(directory: FsPath) -> list[FsPath]:
    """The files a directory stands for (``validate DIR``): its ``.yaml`` and ``.yml``
    files, sorted, not recursively (a run directory's resolved ``mission.yaml`` is not the
    user's). OSError if it cannot be listed."""
    return sorted(p for p in directory.iterdir() if p.suffix in (".yaml", ".yml") and p.is_file())


def read_text(path: FsPath, file: str) -> str:
    """The text of the file at ``path`` (shown as ``file``), or a diagnostic saying why not."""

    def fail(message: str) -> MissionInvalid:
        return MissionInvalid([Diagnostic(file, 1, 1, "", message)])

    try:
        if path.is_dir():  # validate reads a directory's .yaml files, when it has some
            if yaml_files(path):
                raise fail("is a directory, not a mission file")
            raise fail("is a directory with no .yaml or .yml file in it")
        with path.open("rb") as f:
            raw = f.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise fail("no such file") from None
    except PermissionError:
        raise fail("permission denied") from None
    except ValueError:  # a NUL in the name
        raise fail("not a valid file name") from None
    except OSError as e:
        raise fail(f"cannot read the file: {e.strerror or e}") from None
    if len(raw) > MAX_BYTES:
        raise fail(f"the file is larger than {MAX_BYTES // (1024 * 1024)} MiB: not a mission file")
    return _decode(raw, file)


def parse_file(path: FsPath, file: str) -> tuple[str, dict[str, Any], SourceMap]:
    """Read and parse a YAML mapping file: its text, data and marks (``file`` in the marks)."""
    text = read_text(path, file)
    data, source = parse_text(text, file)
    return text, data, source
