#!/usr/bin/env python3
"""The architecture counts of ARCHITECTURE.md, measured from the code.

    python3 scripts/architecture.py            # the report
    python3 scripts/architecture.py --json     # the same figures as JSON
    python3 scripts/architecture.py --root DIR # another checkout (e.g. an exported commit)

Standard library only. What is counted, and how:

- **Import cycles** of the core, the binding crate and the Python package: the strongly
  connected components with more than one file of the graph "file A names an item of file B";
  for the core also with the files of one module as one node (`core_modules`: a layer's
  child, e.g. `model::actuator` for everything under `model/actuator/`), so that splitting a
  module into files does not change the figure.
  For Rust, every `use` tree and every path written in code (`crate::…`, `super::…`, `self::…`,
  a child module's name), outside comments, strings and `#[cfg(test)]` items, is resolved
  through the module tree (`mod` lines) and the re-exports (`pub use`, including those of
  `lib.rs` that keep the old short paths) to the file that defines the item; a macro call goes
  to the file that defines the macro. `mod` lines themselves are not edges (a parent declaring a
  child is ownership, not use). For Python, every `import` and `from … import` of the package,
  at any depth (inside functions and `if TYPE_CHECKING:` too: a deferred import hides a cycle,
  it does not remove it), goes to the imported module, or to the package's `__init__.py` for a
  name imported from the package itself.
- **Python layers**: the imports of the package graph above that go against ``PY_LAYERS``
  (API → figures → report → cli, a layer above the API being the subpackage of its name): a
  module importing from a layer above its own, or any module importing from the package's
  front (`__init__.py`, `__main__.py`).
- **Run options**: the definitions (a Rust function signature, struct, array or string, a
  `#[pyo3(signature = …)]`; a Python function signature, class body or literal) that name at
  least ``OPTION_QUORUM`` of the run options ``RUN_OPTIONS`` (the keyword options of
  `stewart.simulate` before the options type). A copy that a test checks against the
  core's serde form (``CHECKED_COPIES``: the stub's `RunOptions`, by
  tests/test_run_options.py) is counted apart as a checked copy while that test is there.
- **Default literals**: a number equal to a default of `defaults.rs` whose nearest preceding
  option name on its line is that default's (`kappa_max=1e3`, `control_rate: float = 1000.0`,
  `number(…, "kappa_max", 1e3)`), in the core, the binding, the package and the stub, outside
  comments and docstrings; `defaults.rs` itself is counted apart.
- **Actuator-kind match sites**: the `match` expressions (or, outside a `match`, the lines) of
  the core and the binding that name a variant of the actuator enum, outside the actuator
  module's own files; and the Python comparisons with an actuator kind's name.
- **Long functions**: Rust `fn` bodies (from the `fn` line to the closing brace) and Python
  `def`s (from the `def` line to the last line), outside tests; one over 80 lines counts as
  explained when ARCHITECTURE.md names it in backticks.
- **Files a new control law (trajectory kind) touches**: the code files (core, binding,
  package, stub) that enumerate the existing ones hold sites naming at least three of the four
  laws (of kane, ramp_sine, per_axis_sine, hermite): a run of mentions at most
  ``LAW_CLUSTER_GAP`` lines apart, or, for a Rust `static`/`const` item, all its mentions
  (a registry's entries can be far apart). Python docstrings are left out, as Rust comments
  are. Each site is one of ``SITE_KINDS``, by what all its mentions are (any mix is an
  enumeration):
  - a *registry*: in a Rust `static` or `const` item (`LAWS`, `TRAJECTORIES`): one entry a new
    kind must add;
  - *definitions*: in a Rust item whose first line names that kind (`struct PdPlus`,
    `impl Law for PdPlus`, `macro!(PdPlus, …)`): the existing kinds' own code, which a new
    kind, a type of its own in its own file, leaves alone;
  - a *convenience*: a Rust `use` item (a re-export), a Python `def` named after the kind
    (the stub's named constructors: `Controller.build(kind, **params)` and
    `Trajectory.build` take any registered kind), or any mention in a Python module that reads
    the registry (`.laws()` or `.kinds()`: a kind it does not list goes through the registry,
    the others are its sugar): optional;
  - an *enumeration*: any other site (a `match` over an enum's variants, a list by hand): a
    new kind must edit it.
  A new kind touches the files with a registry or an enumeration site, plus its own file
  when the existing kinds have definitions (types of their own: the laws); kinds that are
  variants of one enum (the trajectories) are added in that enum's file, already counted.
- **Hand-written pickle lines**: the lines of the binding's `pickle.rs` (blank and comment
  lines included, as the file is read) and of every `__reduce__` method elsewhere in the
  binding (from its `fn` line to its closing brace).
"""

from __future__ import annotations

import argparse
import ast
import io
import json
import re
import sys
import tokenize
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORE = "crates/stewart-core/src"
BINDING = "crates/stewart-py/src"
PACKAGE = "python/stewart"
STUB = "python/stewart/_core.pyi"
DEFAULTS = "crates/stewart-core/src/defaults.rs"

# The keyword options of `stewart.simulate` before the options type (f12b597).
RUN_OPTIONS = (
    "control_rate substeps disturbance sensors initial_pose initial_twist kappa_max "
    "kappa_check_every current_bandwidth continuous_control check_signals model command_delay "
    "record record_every summary_window motor_scheme mechanical_substeps integrator"
).split()
OPTION_QUORUM = 10
# Copies of the run options that a test checks field by field against the core's serde form:
# (file, definition) → (test file, test function). Each counts as a checked copy, not a
# definition, while the test file defines that test.
CHECKED_COPIES = {
    (STUB, "class RunOptions"): (
        "tests/test_run_options.py",
        "test_the_stub_is_the_cores_run_options",
    ),
}

# The defaults of `defaults.rs` whose literals are counted, with the option names they go by.
DEFAULT_NAMES = {
    "KAPPA_MAX": ("kappa_max",),
    "CONTROL_RATE": ("control_rate", "rate"),
    "KAPPA_CHECK_EVERY": ("kappa_check_every",),
    "FK_TOLERANCE": ("tolerance",),
    "FK_MAX_ITERATIONS": ("max_iterations",),
}

LAWS = {
    "pd_gravity": ("pd_gravity", "PdGravity"),
    "pd_plus": ("pd_plus", "PdPlus"),
    "slotine_li": ("slotine_li", "SlotineLi"),
    "computed_torque": ("computed_torque", "ComputedTorque"),
}
# The trajectory kinds with distinctive names (`hold`, `sum`, `sequence` are common words).
TRAJECTORIES = {
    "kane": ("kane", "Kane"),
    "ramp_sine": ("ramp_sine", "RampSine"),
    "per_axis_sine": ("per_axis_sine", "PerAxisSine"),
    "hermite": ("hermite", "Hermite"),
}
LAW_CLUSTER_GAP = 12  # lines between two mentions of one enumeration

ACTUATOR_ENUMS = ("Actuator", "ActuatorKind", "ActuatorParams")
ACTUATOR_NAMES = {"ideal", "dc_motor", "dc_motor_ball_screw"}

LONG = (60, 80, 100)


# --------------------------------------------------------------------------------------------
# Rust source: comments, strings and test items blanked out, positions kept.


TOKEN = re.compile(
    r"//[^\n]*|/\*|(?<![\w])r(#*)\"|\"(?:[^\"\\]|\\.)*\"|'(?:\\u\{[0-9a-fA-F]+\}|\\.|[^\\'\n])'",
    re.S,
)
_STRIPPED: dict[tuple[str, bool], str] = {}


def strip_rust(text: str, keep_strings: bool = False) -> str:
    """``text`` with comments (and, unless ``keep_strings``, string contents) as spaces."""
    key = (text, keep_strings)
    if key in _STRIPPED:
        return _STRIPPED[key]
    out: list[str] = []
    i, n = 0, len(text)

    def blank(a: int, b: int) -> str:
        return re.sub(r"[^\n]", " ", text[a:b])

    while i < n:
        m = TOKEN.search(text, i)
        if not m:
            out.append(text[i:])
            break
        out.append(text[i : m.start()])
        tok = m.group(0)
        if tok.startswith("//"):
            out.append(blank(m.start(), m.end()))
            i = m.end()
        elif tok == "/*":
            depth, j = 1, m.end()
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(blank(m.start(), j))
            i = j
        elif tok.startswith("r"):
            close = '"' + (m.group(1) or "")
            j = text.find(close, m.end())
            j = n if j < 0 else j
            out.append(tok)
            out.append(text[m.end() : j] if keep_strings else blank(m.end(), j))
            out.append(text[j : j + len(close)])
            i = j + len(close)
        else:  # a string or a character literal
            out.append(
                tok if keep_strings else tok[0] + blank(m.start() + 1, m.end() - 1) + tok[-1]
            )
            i = m.end()
    result = "".join(out)
    _STRIPPED[key] = result
    return result


def _ident_before(text: str, i: int) -> bool:
    return i > 0 and (text[i - 1].isalnum() or text[i - 1] == "_")


def match_close(text: str, i: int) -> int:
    """The index just past the bracket that closes the one at ``i`` (strings already blank)."""
    pairs = {"{": "}", "(": ")", "[": "]"}
    stack = [pairs[text[i]]]
    j = i + 1
    while j < len(text) and stack:
        c = text[j]
        if c in pairs:
            stack.append(pairs[c])
        elif c in ")]}":
            stack.pop()
        j += 1
    return j


def item_end(text: str, i: int) -> int:
    """The end of the item that starts at ``i``: its ``;`` or its closing brace."""
    depth = 0
    j = i
    while j < len(text):
        c = text[j]
        if c in "([":
            depth += 1
        elif c in ")]":
            depth -= 1
        elif depth == 0 and c == ";":
            return j + 1
        elif depth == 0 and c == "{":
            return match_close(text, j)
        j += 1
    return len(text)


_UNTESTED: dict[str, str] = {}


def drop_tests(code: str) -> str:
    """``code`` (comments and strings blank) with every ``#[cfg(test)]`` item blanked."""
    if code not in _UNTESTED:
        _UNTESTED[code] = _drop_tests(code)
    return _UNTESTED[code]


def _drop_tests(code: str) -> str:
    out = list(code)
    for m in re.finditer(r"#\[cfg\((?:test|all\(test[^\]]*)\)\]", code):
        j = m.end()
        while True:  # further attributes of the same item
            k = re.match(r"\s*#\[", code[j:])
            if not k:
                break
            j = match_close(code, j + k.end() - 1)
        end = item_end(code, j)
        for k in range(m.start(), end):
            if out[k] != "\n":
                out[k] = " "
    return "".join(out)


_TREES: dict[Path, ast.Module] = {}


def parse(path: Path) -> ast.Module:
    if path not in _TREES:
        _TREES[path] = ast.parse(path.read_text(encoding="utf-8"))
    return _TREES[path]


def line_of(text: str, i: int) -> int:
    return text.count("\n", 0, i) + 1


# --------------------------------------------------------------------------------------------
# The Rust module graph.


class Crate:
    """A crate's files and module tree, its `use` bindings and the files' references."""

    def __init__(self, src: Path, follow_reexports: bool = False, base: Path | None = None) -> None:
        self.src = src
        self.base = base or src.parent
        self.follow = follow_reexports
        self.files: dict[tuple[str, ...], Path] = {}
        self.code: dict[tuple[str, ...], str] = {}
        self.children: dict[tuple[str, ...], set[str]] = defaultdict(set)
        self.bindings: dict[tuple[str, ...], dict[str, list[str]]] = defaultdict(dict)
        self.globs: dict[tuple[str, ...], list[list[str]]] = defaultdict(list)
        self.uses: dict[tuple[str, ...], list[list[str]]] = defaultdict(list)
        self.macros: dict[str, set[tuple[str, ...]]] = defaultdict(set)
        self._load((), src / "lib.rs")
        for mod, code in self.code.items():
            for name in re.findall(r"macro_rules!\s*(\w+)", code):
                self.macros[name].add(mod)
            for stmt in _use_statements(code):
                for path, alias, glob in _use_tree(stmt):
                    self.uses[mod].append(path)
                    if glob:
                        self.globs[mod].append(path)
                    else:
                        name = alias or path[-1]
                        if name == "self":
                            name = path[-2]
                            path = path[:-1]
                        if name != "_":
                            self.bindings[mod][name] = path

    def _load(self, mod: tuple[str, ...], path: Path) -> None:
        if not path.exists():
            return
        self.files[mod] = path
        code = drop_tests(strip_rust(path.read_text(encoding="utf-8")))
        self.code[mod] = code
        base = path.parent if path.name in ("lib.rs", "mod.rs") else path.parent / path.stem
        for name in re.findall(r"(?m)^[ \t]*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;", code):
            self.children[mod].add(name)
            child = base / f"{name}.rs"
            self._load(mod + (name,), child if child.exists() else base / name / "mod.rs")

    def file(self, mod: tuple[str, ...]) -> str:
        return str(self.files[mod].relative_to(self.base))

    def absolute(self, mod: tuple[str, ...], path: list[str]) -> list[str] | None:
        """``path`` as written in ``mod``, from the crate root; None for another crate."""
        head = path[0]
        if head == "crate" or head == "$crate":
            return path[1:]
        if head == "self":
            return list(mod) + path[1:]
        if head == "super":
            cur = list(mod)
            k = 0
            while k < len(path) and path[k] == "super":
                cur = cur[:-1]
                k += 1
            return cur + path[k:]
        if head in self.children[mod]:
            return list(mod) + path
        if head in self.bindings[mod] and self.bindings[mod][head] != path:
            target = self.absolute(mod, self.bindings[mod][head])
            return None if target is None else target + path[1:]
        return None

    def resolve(self, path: list[str], depth: int = 0) -> tuple[str, ...] | None:
        """The module that defines the item at absolute ``path``."""
        cur: tuple[str, ...] = ()
        for k, seg in enumerate(path):
            if seg in self.children[cur]:
                cur = cur + (seg,)
                continue
            follow = self.follow or cur == ()
            if follow and depth < 24 and seg in self.bindings[cur]:
                target = self.absolute(cur, self.bindings[cur][seg])
                if target is None:
                    return cur
                return self.resolve(target + path[k + 1 :], depth + 1)
            if follow and depth < 24:
                for glob in self.globs[cur]:
                    base = self.absolute(cur, glob)
                    if base is None:
                        continue
                    found = self.resolve(base + [seg], depth + 1)
                    if found is not None and _defines(self.code.get(found, ""), seg):
                        return self.resolve(base + path[k:], depth + 1)
            return cur
        return cur

    def edges(self) -> dict[str, set[str]]:
        graph: dict[str, set[str]] = {self.file(m): set() for m in self.files}
        for mod, code in self.code.items():
            paths = list(self.uses[mod])
            for m in re.finditer(r"(?<![\w:$])((?:\$?crate|super|self|[a-z_]\w*)(?:::\w+)+)", code):
                words = m.group(1).split("::")
                if words[0] in ("crate", "$crate", "super", "self") or (
                    words[0] in self.children[mod]
                ):
                    paths.append(words)
            targets = set()
            for path in paths:
                absolute = self.absolute(mod, path)
                if absolute is not None:
                    found = self.resolve(absolute)
                    if found is not None:
                        targets.add(found)
            for name in set(re.findall(r"\b(\w+)!", code)):
                homes = self.macros.get(name, set())
                if homes and mod not in homes:
                    targets |= homes
            graph[self.file(mod)] |= {self.file(t) for t in targets if t != mod}
        return graph


def _defines(code: str, name: str) -> bool:
    kinds = r"fn|struct|enum|trait|const|static|type|mod|union|macro_rules!"
    return re.search(rf"\b(?:{kinds})\s*{re.escape(name)}\b", code) is not None


def _use_statements(code: str) -> list[str]:
    out = []
    for m in re.finditer(r"\buse\s+", code):
        before = code[max(0, m.start() - 40) : m.start()].rstrip()
        before = re.sub(r"pub(?:\([^)]*\))?$", "", before).rstrip()
        if before and before[-1] not in ";{}":
            continue
        end = code.find(";", m.end())
        out.append(code[m.end() : end])
    return out


def _use_tree(text: str) -> list[tuple[list[str], str | None, bool]]:
    """The leaves of a use tree: (path, alias, is_glob)."""
    tokens = re.findall(r"\$?\w+|::|[{},*]", text)
    pos = 0
    leaves: list[tuple[list[str], str | None, bool]] = []

    def tree(prefix: list[str]) -> None:
        nonlocal pos
        path = list(prefix)
        while pos < len(tokens):
            tok = tokens[pos]
            if tok == "{":
                pos += 1
                while pos < len(tokens) and tokens[pos] != "}":
                    tree(path)
                    if pos < len(tokens) and tokens[pos] == ",":
                        pos += 1
                pos += 1
                return
            if tok == "*":
                pos += 1
                leaves.append((path, None, True))
                return
            if tok == "::":
                pos += 1
                continue
            if tok in (",", "}"):
                break
            path.append(tok)
            pos += 1
            if pos + 1 < len(tokens) and tokens[pos] == "as":
                leaves.append((path, tokens[pos + 1], False))
                pos += 2
                return
            if pos >= len(tokens) or tokens[pos] in (",", "}"):
                leaves.append((path, None, False))
                return

    tree([])
    return [leaf for leaf in leaves if leaf[0]]


# --------------------------------------------------------------------------------------------
# The Python import graph.


def python_edges(
    package: Path, base: Path | None = None
) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """(every import, module-level imports only) as file → files, relative to ``base``."""
    modules: dict[str, Path] = {}
    # A compiled module is known by its stub (`_core.pyi`).
    stubs = [p for p in package.rglob("*.pyi") if not p.with_suffix(".py").exists()]
    for path in sorted([*package.rglob("*.py"), *stubs]):
        rel = path.relative_to(package.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    name = package.name
    rel_root = base or package.parent

    def target(mod: str) -> str | None:
        while mod and mod not in modules:
            mod = mod.rpartition(".")[0]
        return mod or None

    every: dict[str, set[str]] = {}
    top: dict[str, set[str]] = {}
    for mod, path in modules.items():
        tree = parse(path)
        is_package = path.name == "__init__.py"
        key = str(path.relative_to(rel_root))
        every[key], top[key] = set(), set()
        module_level = {id(n) for n in tree.body}
        for node in _module_level_imports(tree):
            module_level.add(id(node))
        for node in ast.walk(tree):
            found: set[str] = set()
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.split(".")[0] == name:
                        found.add(alias.name)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = mod if is_package else mod.rpartition(".")[0]
                    for _ in range(node.level - 1):
                        base = base.rpartition(".")[0]
                    source = f"{base}.{node.module}" if node.module else base
                elif node.module and node.module.split(".")[0] == name:
                    source = node.module
                else:
                    continue
                for alias in node.names:
                    sub = f"{source}.{alias.name}"
                    found.add(sub if sub in modules else source)
            for dep in found:
                t = target(dep)
                if t is None or t == mod:
                    continue
                dest = str(modules[t].relative_to(rel_root))
                every[key].add(dest)
                if id(node) in module_level:
                    top[key].add(dest)
    return every, top


def _module_level_imports(tree: ast.Module) -> list[ast.AST]:
    """Imports that run when the module is imported (also under module-level if/try)."""
    out: list[ast.AST] = []
    stack: list[ast.AST] = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out.append(node)
        elif isinstance(node, (ast.If, ast.Try)):
            stack.extend(getattr(node, "body", []))
            stack.extend(getattr(node, "orelse", []))
            stack.extend(getattr(node, "finalbody", []))
            for handler in getattr(node, "handlers", []):
                stack.extend(handler.body)
    return out


# --------------------------------------------------------------------------------------------
# Strongly connected components (Tarjan, iterative).


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, it = work[-1]
            advanced = False
            for nxt in it:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(graph.get(nxt, ())))))
                    advanced = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == node:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return sorted(out, key=lambda c: (-len(c), c))


def cycle_report(graph: dict[str, set[str]]) -> dict[str, object]:
    comps = cycles(graph)
    return {
        "files": len(graph),
        "cycles": len(comps),
        "files_in_cycles": sum(len(c) for c in comps),
        "components": comps,
    }


def module_of(src: str, file: str) -> str:
    """The module a core file belongs to: its layer and the layer's child (`model::actuator`
    for `model/actuator/mod.rs` and `model/actuator/drive.rs`), or the root file's name."""
    parts = list(Path(file).relative_to(src).with_suffix("").parts)
    if parts[-1] == "mod" and len(parts) > 1:
        parts = parts[:-1]
    return "::".join(parts[:2])


def by_module(graph: dict[str, set[str]], src: str) -> dict[str, set[str]]:
    """``graph`` with the files of one module (see `module_of`) as one node."""
    out: dict[str, set[str]] = defaultdict(set)
    for file, targets in graph.items():
        node = module_of(src, file)
        out[node] |= {module_of(src, t) for t in targets} - {node}
    return dict(out)


# The Python package's layers, lowest first: a module imports only from its own layer and the
# ones below it. A layer above the API is a subpackage of that name; every other module is the
# API. The package's front (`__init__.py`, `__main__.py`) imports from any layer, and no module
# imports from it.
PY_LAYERS = ("api", "figures", "report", "cli")
PY_FRONT = ("__init__.py", "__main__.py")


def python_layer(package: str, file: str) -> str:
    """The layer of a package file (``package`` as the file's path begins): one of
    ``PY_LAYERS``, or ``"front"``."""
    parts = Path(file).relative_to(package).parts
    if len(parts) == 1 and parts[0] in PY_FRONT:
        return "front"
    return parts[0] if len(parts) > 1 and parts[0] in PY_LAYERS else "api"


def layer_report(graph: dict[str, set[str]], package: str) -> dict[str, object]:
    """The imports of ``graph`` (`python_edges`) against the direction of ``PY_LAYERS``, and
    the files of each layer."""
    against = []
    files: dict[str, int] = defaultdict(int)
    for file, targets in sorted(graph.items()):
        layer = python_layer(package, file)
        files[layer] += 1
        for t in sorted(targets):
            to = python_layer(package, t)
            if to == "front" or (layer != "front" and PY_LAYERS.index(to) > PY_LAYERS.index(layer)):
                against.append(f"{file} ({layer}) -> {t} ({to})")
    return {"files": dict(files), "against": against}


# --------------------------------------------------------------------------------------------
# Run options, default literals, actuator sites, long functions, laws.


def rust_files(root: Path, *dirs: str) -> list[Path]:
    return sorted(p for d in dirs for p in (root / d).rglob("*.rs"))


def python_files(root: Path) -> list[Path]:
    return sorted((root / PACKAGE).rglob("*.py")) + [root / STUB]


def rel(root: Path, path: Path) -> str:
    return str(path.relative_to(root))


def option_lists(root: Path) -> list[dict[str, object]]:
    """The definitions that list the run options (checked copies left out)."""
    return [o for o in _option_sites(root) if _checked_by(root, o) is None]


def checked_option_copies(root: Path) -> list[dict[str, object]]:
    """The lists of the run options that a test of ``CHECKED_COPIES`` checks."""
    out = []
    for o in _option_sites(root):
        by = _checked_by(root, o)
        if by is not None:
            out.append({**o, "checked_by": by})
    return out


def _checked_by(root: Path, site: dict[str, object]) -> str | None:
    test = CHECKED_COPIES.get((str(site["file"]), str(site["what"])))
    if test is None:
        return None
    path = root / test[0]
    if path.exists() and re.search(rf"(?m)^def {test[1]}\(", path.read_text(encoding="utf-8")):
        return f"{test[0]}::{test[1]}"
    return None


def _option_sites(root: Path) -> list[dict[str, object]]:
    wanted = set(RUN_OPTIONS)
    found = []

    def note(path: Path, line: int, what: str, names: set[str]) -> None:
        if len(names & wanted) >= OPTION_QUORUM:
            found.append(
                {
                    "file": rel(root, path),
                    "line": line,
                    "what": what,
                    "options": len(names & wanted),
                }
            )

    for path in rust_files(root, CORE, BINDING):
        raw = path.read_text(encoding="utf-8")
        code = drop_tests(strip_rust(raw))
        with_strings = strip_rust(raw, keep_strings=True)
        for m in re.finditer(r"#\[pyo3\(\s*signature\s*=", code):
            end = match_close(code, m.start() + 1)
            note(path, line_of(code, m.start()), "pyo3 signature", _words(code[m.start() : end]))
        for m in re.finditer(r"\bfn\s+(\w+)", code):
            j = m.end()
            while j < len(code) and code[j] not in "{;":
                j = match_close(code, j) if code[j] in "([" else j + 1
            note(path, line_of(code, m.start()), f"fn {m.group(1)}", _words(code[m.start() : j]))
        for m in re.finditer(r"\b(?:struct|enum)\s+(\w+)[^;{]*\{", code):
            end = match_close(code, m.end() - 1)
            names = _words(code[m.end() : end])
            note(path, line_of(code, m.start()), f"struct {m.group(1)}", names)
        for m in re.finditer(r"\b(?:const|static)\s+(\w+)[^=;]*=\s*&?\[", code):
            end = match_close(with_strings, m.end() - 1)
            names = set(re.findall(r'"(\w+)"', with_strings[m.end() : end]))
            note(path, line_of(code, m.start()), f"const {m.group(1)}", names)
        for m in re.finditer(r'"((?:[^"\\]|\\.)*)"', with_strings):
            if (
                code[m.start()] == '"'
                and "text_signature" in with_strings[m.start() - 40 : m.start()]
            ):
                note(path, line_of(code, m.start()), "text signature", _words(m.group(1)))
    for path in python_files(root):
        tree = parse(path)
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                a = node.args
                names = {x.arg for x in a.posonlyargs + a.args + a.kwonlyargs}
                note(path, node.lineno, f"def {node.name}", names)
            elif isinstance(node, ast.ClassDef):
                names = set()
                for stmt in node.body:
                    if isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name):
                        names.add(stmt.target.id)
                    elif isinstance(stmt, ast.Assign):
                        names |= {t.id for t in stmt.targets if isinstance(t, ast.Name)}
                note(path, node.lineno, f"class {node.name}", names)
            elif isinstance(node, (ast.Dict, ast.Set, ast.Tuple, ast.List)):
                elts = node.keys if isinstance(node, ast.Dict) else node.elts
                names = {
                    e.value
                    for e in elts
                    if isinstance(e, ast.Constant) and isinstance(e.value, str)
                }
                note(path, node.lineno, type(node).__name__.lower() + " literal", names)
    return found


def _words(text: str) -> set[str]:
    return set(re.findall(r"[A-Za-z_]\w*", text))


NUMBER = re.compile(
    r"(?<![\w.])(\d[\d_]*(?:\.\d[\d_]*)?(?:[eE][+-]?\d+)?)(?:_?[fiu]\d+|_?usize)?\b"
)


def _number(text: str) -> float | None:
    try:
        return float(text.replace("_", ""))
    except ValueError:
        return None


def defaults(root: Path) -> dict[str, float]:
    text = strip_rust((root / DEFAULTS).read_text(encoding="utf-8"))
    out = {}
    for name, value in re.findall(r"pub const (\w+)\s*:\s*\w+\s*=\s*([\d._eE+-]+)\s*;", text):
        if name in DEFAULT_NAMES and _number(value) is not None:
            out[name] = _number(value)
    return out


def default_literals(root: Path) -> dict[str, object]:
    values = defaults(root)
    owner = {n: const for const, names in DEFAULT_NAMES.items() for n in names}
    names_re = re.compile(r"\b(" + "|".join(sorted(owner, key=len, reverse=True)) + r")\b", re.I)
    hits: dict[str, list[str]] = {c: [] for c in values}

    def attribute(path: Path, line: int, before: str, literal: float) -> None:
        names = names_re.findall(before)
        if not names:
            return
        const = owner[names[-1].lower()]
        if const in values and values[const] == literal:
            hits[const].append(f"{rel(root, path)}:{line}")

    for path in rust_files(root, CORE, BINDING):
        code = drop_tests(strip_rust(path.read_text(encoding="utf-8"), keep_strings=True))
        for n, line in enumerate(code.splitlines(), 1):
            last = 0
            for m in NUMBER.finditer(line):
                value = _number(m.group(1))
                if value is not None:
                    attribute(path, n, line[max(last, m.start() - 60) : m.start()], value)
                last = m.end()
    for path in python_files(root):
        src = path.read_text(encoding="utf-8")
        names: list[str] = []
        for tok in tokenize.generate_tokens(io.StringIO(src).readline):
            if tok.type == tokenize.NEWLINE:
                names = []
            elif tok.type == tokenize.NAME:
                names.append(tok.string)
            elif tok.type == tokenize.NUMBER:
                value = _number(tok.string)
                if value is not None:
                    attribute(path, tok.start[0], " ".join(names[-3:]), value)
                names = []
    out: dict[str, object] = {}
    for const, where in hits.items():
        outside = [w for w in where if not w.startswith(DEFAULTS + ":")]
        stub = [w for w in outside if w.startswith(STUB + ":")]
        out[const] = {
            "value": values[const],
            "outside_defaults": len(outside),
            "in_stub": len(stub),
            "sites": outside,
        }
    return out


def actuator_sites(root: Path) -> dict[str, object]:
    core = root / CORE
    enums: dict[str, set[str]] = {}
    for path in rust_files(root, CORE):
        code = strip_rust(path.read_text(encoding="utf-8"))
        for m in re.finditer(r"\benum\s+(" + "|".join(ACTUATOR_ENUMS) + r")\b[^{]*\{", code):
            body = code[m.end() : match_close(code, m.end() - 1) - 1]
            body = re.sub(r"#\[[^\]]*\]", "", body)
            variants = re.findall(r"(?m)^[ \t]*([A-Z]\w*)", body)
            enums.setdefault(m.group(1), set()).update(variants)
    home = [core / "model" / "actuator", core / "model" / "actuator.rs", core / "actuator"]
    home += [core / "actuator.rs"]
    sites: dict[str, list[int]] = defaultdict(list)
    if enums:
        # A variant is a CamelCase name after the enum's (the variants may be macro-generated).
        pattern = re.compile(r"\b(?:" + "|".join(enums) + r")::([A-Z][a-z]\w*)\b")
        for path in rust_files(root, CORE, BINDING):
            if any(path == h or h in path.parents for h in home):
                continue
            code = drop_tests(strip_rust(path.read_text(encoding="utf-8")))
            matches = [
                (m.start(), m.end(), match_close(code, m.end() - 1))
                for m in re.finditer(r"\bmatch\b[^{;]*\{", code)
            ]
            seen: set[object] = set()
            for m in pattern.finditer(code):
                inside = [s for s in matches if s[1] <= m.start() < s[2]]
                site = ("match", max(inside)[0]) if inside else ("line", line_of(code, m.start()))
                if site not in seen:
                    seen.add(site)
                    sites[rel(root, path)].append(
                        line_of(code, site[1]) if site[0] == "match" else site[1]
                    )
    py_sites: dict[str, list[int]] = defaultdict(list)
    for path in python_files(root):
        if path.name == "_core.pyi":
            continue
        tree = parse(path)
        for node in ast.walk(tree):
            if isinstance(node, ast.Compare):
                consts = []
                for e in [node.left, *node.comparators]:
                    items = e.elts if isinstance(e, (ast.Tuple, ast.List, ast.Set)) else [e]
                    consts += [i.value for i in items if isinstance(i, ast.Constant)]
                if ACTUATOR_NAMES & {c for c in consts if isinstance(c, str)}:
                    py_sites[rel(root, path)].append(node.lineno)
    return {
        "enums": {k: sorted(v) for k, v in enums.items()},
        "rust_sites": sum(len(v) for v in sites.values()),
        "rust_files": len(sites),
        "rust": dict(sites),
        "python_sites": sum(len(v) for v in py_sites.values()),
        "python_files": len(py_sites),
        "python": dict(py_sites),
    }


def rust_functions(path: Path) -> list[tuple[str, int, int]]:
    code = drop_tests(strip_rust(path.read_text(encoding="utf-8")))
    impls = []
    for m in re.finditer(r"\bimpl\b", code):
        j = m.end()
        while j < len(code) and code[j] not in "{;":
            j = match_close(code, j) if code[j] in "([" else j + 1
        if j < len(code) and code[j] == "{":
            head = re.sub(r"<[^<>]*(?:<[^<>]*>[^<>]*)*>", "", code[m.end() : j])
            head = head.split(" where ")[0]
            ty = head.split(" for ")[-1].strip()
            name = re.findall(r"\w+", ty)
            impls.append((j, match_close(code, j), name[-1] if name else "?"))
    out = []
    for m in re.finditer(r"\bfn\s+(\w+)", code):
        j = m.end()
        while j < len(code) and code[j] not in "{;":
            j = match_close(code, j) if code[j] in "([" else j + 1
        if j >= len(code) or code[j] == ";":
            continue
        end = match_close(code, j)
        owner = [i for i in impls if i[0] < m.start() < i[1]]
        name = f"{max(owner)[2]}::{m.group(1)}" if owner else m.group(1)
        first, last = line_of(code, m.start()), line_of(code, end - 1)
        out.append((name, first, last - first + 1))
    return out


def python_functions(path: Path) -> list[tuple[str, int, int]]:
    tree = parse(path)
    out = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = prefix + child.name
                out.append(
                    (name, child.lineno, (child.end_lineno or child.lineno) - child.lineno + 1)
                )
                visit(child, name + ".")
            elif isinstance(child, ast.ClassDef):
                visit(child, prefix + child.name + ".")
            else:
                visit(child, prefix)

    visit(tree, "")
    return out


def long_functions(root: Path) -> dict[str, object]:
    groups = {
        "core": [(p, rust_functions(p)) for p in rust_files(root, CORE)],
        "binding": [(p, rust_functions(p)) for p in rust_files(root, BINDING)],
        "python": [(p, python_functions(p)) for p in sorted((root / PACKAGE).rglob("*.py"))],
    }
    # A function is explained when ARCHITECTURE.md names it in backticks (`Plant::new` or `new`).
    doc = root / "ARCHITECTURE.md"
    named = (
        set(re.findall(r"`([\w:.]+)`", doc.read_text(encoding="utf-8"))) if doc.exists() else set()
    )
    out: dict[str, object] = {}
    for group, files in groups.items():
        rows = [(rel(root, p), name, first, n) for p, fns in files for name, first, n in fns]
        counts = {f"over_{k}": sum(1 for r in rows if r[3] > k) for k in LONG}
        over = sorted((r for r in rows if r[3] > 80), key=lambda r: -r[3])
        listed = [
            {
                "file": f,
                "name": nm,
                "line": ln,
                "lines": n,
                "in_architecture_md": nm in named
                or nm.rpartition("::")[2].rpartition(".")[2] in named,
            }
            for f, nm, ln, n in over
        ]
        out[group] = {
            **counts,
            "functions": len(rows),
            "over_80_unexplained": sum(1 for r in listed if not r["in_architecture_md"]),
            "over_80_list": listed,
        }
    return out


# What a site of an enumeration is: a new kind must edit a `registry` and an `enumeration`; the
# existing kinds' `definitions` are their own code (a new kind is its own file); a
# `convenience` (a re-export, a named constructor, a reader's sugar over the registry) is
# optional.
SITE_KINDS = ("registry", "enumeration", "definitions", "convenience")
REQUIRED_SITES = ("registry", "enumeration")


def _rust_items(code: str) -> list[int]:
    """For each line of ``code`` (comments and strings blank), the line (1-based) that starts
    the top-level item holding it."""
    heads, depth, head = [], 0, 1
    for n, line in enumerate(code.splitlines(), 1):
        if depth == 0 and line.strip():
            head = n
        heads.append(head)
        opened = sum(line.count(c) for c in "{([")
        closed = sum(line.count(c) for c in "})]")
        depth = max(0, depth + opened - closed)
    return heads


def _python_sites(path: Path, aliases: dict[str, set[str]]) -> tuple[set[int], dict[int, str]]:
    """(the lines of docstrings, each line inside a `def` named after a kind -> that kind)."""
    tree = parse(path)
    docs: set[int] = set()
    own: dict[int, str] = {}
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            value = body[0].value
            if isinstance(value, ast.Constant) and isinstance(value.value, str):
                docs.update(range(value.lineno, (value.end_lineno or value.lineno) + 1))
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for kind, forms in aliases.items():
                if node.name in forms:
                    for n in range(node.lineno, (node.end_lineno or node.lineno) + 1):
                        own[n] = kind
    return docs, own


def enumerations(root: Path, kinds: dict[str, tuple[str, ...]]) -> dict[str, object]:
    """The code files that enumerate ``kinds`` (sites naming at least three of them), each
    site of one of ``SITE_KINDS``, and the files a new kind must touch."""
    forms = {alias: kind for kind, aliases in kinds.items() for alias in aliases}
    aliases = {kind: set(a) for kind, a in kinds.items()}
    pattern = re.compile(r"\b(" + "|".join(forms) + r")\b")
    files: dict[str, int] = {}
    where: dict[str, dict[str, int]] = {}
    paths = rust_files(root, CORE, BINDING) + python_files(root)
    for path in paths:
        raw = path.read_text(encoding="utf-8")
        # (line, kind, what the mention is) for each mention of a kind
        found: list[tuple[int, str, str]] = []
        if path.suffix == ".rs":
            lines = drop_tests(strip_rust(raw, keep_strings=True)).splitlines()
            heads = _rust_items(drop_tests(strip_rust(raw)))
            for n, line in enumerate(lines, 1):
                head = lines[heads[n - 1] - 1]
                for m in pattern.finditer(line):
                    kind = forms[m.group(1)]
                    if re.match(r"\s*(pub(\([^)]*\))?\s+)?(static|const)\s", head):
                        what = "registry"
                    elif re.match(r"\s*(pub(\([^)]*\))?\s+)?use\s", head):
                        what = "convenience"
                    elif aliases[kind] & set(re.findall(r"\w+", head)):
                        what = "definitions"
                    else:
                        what = "enumeration"
                    found.append((n, kind, what))
        else:
            heads = []
            docs, own = _python_sites(path, aliases)
            sugar = re.search(r"\.(kinds|laws)\(\)", raw) is not None
            for n, line in enumerate(raw.splitlines(), 1):
                if n in docs:
                    continue  # documentation, like the comments of Rust
                for m in pattern.finditer(line):
                    what = "convenience" if n in own or sugar else "enumeration"
                    found.append((n, forms[m.group(1)], what))
        # A site: the mentions of one top-level item for a registry (its entries can be far
        # apart), else a run of mentions at most LAW_CLUSTER_GAP lines apart.
        sites: dict[str, int] = defaultdict(int)
        registries: dict[int, set[str]] = defaultdict(set)
        for n, kind, what in found:
            if what == "registry":
                registries[heads[n - 1]].add(kind)
        sites["registry"] = sum(len(k) >= 3 for k in registries.values())
        cluster: list[tuple[str, str]] = []
        last = -(10**9)
        rest = [(n, k, w) for n, k, w in found if w != "registry"]
        for n, kind, what in rest + [(10**9, "", "")]:
            if n - last > LAW_CLUSTER_GAP:
                if len({k for k, _ in cluster}) >= 3:
                    # The site is what its mentions are; an enumeration if they differ.
                    whats = {w for _, w in cluster}
                    sites[whats.pop() if len(whats) == 1 else "enumeration"] += 1
                cluster = []
            if kind:
                cluster.append((kind, what))
            last = n
        sites = {k: v for k, v in sites.items() if v}
        if sites:
            files[rel(root, path)] = sum(sites.values())
            where[rel(root, path)] = {k: sites[k] for k in SITE_KINDS if k in sites}
    required = sorted(f for f, s in where.items() if any(k in s for k in REQUIRED_SITES))
    # Kinds that are types of their own (definitions) get a new file each; kinds that are the
    # variants of one enum are added in the enum's file, which the required ones hold.
    own_file = any("definitions" in s for s in where.values())
    return {
        "files_enumerating": len(files),
        "sites": sum(files.values()),
        "by_kind": {k: sum(s.get(k, 0) for s in where.values()) for k in SITE_KINDS},
        "must_edit": required,
        "own_file": own_file,
        "new_touches": len(required) + own_file,
        "where": files,
        "sites_by_file": where,
    }


def pickle_lines(root: Path) -> dict[str, object]:
    """The binding's hand-written pickling: ``pickle.rs`` and the ``__reduce__`` methods."""
    module = root / BINDING / "pickle.rs"
    in_module = len(module.read_text(encoding="utf-8").splitlines()) if module.exists() else 0
    reduces = {
        f"{rel(root, path)}:{line}": n
        for path in rust_files(root, BINDING)
        if path != module
        for name, line, n in rust_functions(path)
        if name.rpartition("::")[2] == "__reduce__"
    }
    return {
        "pickle_rs": in_module,
        "reduce_methods": len(reduces),
        "reduce_lines": sum(reduces.values()),
        "total": in_module + sum(reduces.values()),
        "where": reduces,
    }


def measure(root: Path) -> dict[str, object]:
    every, top = python_edges(root / PACKAGE, root)
    core = Crate(root / CORE, base=root).edges()
    return {
        "cycles": {
            "core": cycle_report(core),
            "core_modules": cycle_report(by_module(core, CORE)),
            "core_to_defining_file": cycle_report(Crate(root / CORE, True, root).edges()),
            "binding": cycle_report(Crate(root / BINDING, base=root).edges()),
            "python": cycle_report(every),
            "python_module_level_only": cycle_report(top),
        },
        "python_layers": layer_report(every, PACKAGE),
        "option_lists": option_lists(root),
        "option_copies": checked_option_copies(root),
        "default_literals": default_literals(root),
        "actuator_sites": actuator_sites(root),
        "long_functions": long_functions(root),
        "new_law": enumerations(root, LAWS),
        "new_trajectory": enumerations(root, TRAJECTORIES),
        "pickle_lines": pickle_lines(root),
    }


def report(m: dict[str, object]) -> str:
    lines = []
    cyc = m["cycles"]
    assert isinstance(cyc, dict)
    lines.append("Import cycles (strongly connected components of more than one file)")
    for name, c in cyc.items():
        unit = "modules" if name.endswith("modules") else "files"
        lines.append(
            f"  {name}: {c['cycles']} cycle(s), {c['files_in_cycles']} of {c['files']} {unit}"
        )
        for comp in c["components"]:
            lines.append(f"    - {len(comp)} {unit}: {', '.join(comp)}")
    layers = m["python_layers"]
    assert isinstance(layers, dict)
    count = ", ".join(f"{k} {v}" for k, v in layers["files"].items())
    lines.append(
        f"Python layers ({' -> '.join(PY_LAYERS)}; files: {count}): "
        f"{len(layers['against'])} imports against the direction"
    )
    for a in layers["against"]:
        lines.append(f"    - {a}")
    opts = m["option_lists"]
    assert isinstance(opts, list)
    files = sorted({str(o["file"]) for o in opts})
    lines.append(
        f"Run options listed (>= {OPTION_QUORUM} of the {len(RUN_OPTIONS)} options): "
        f"{len(opts)} definitions in {len(files)} files"
    )
    for o in opts:
        lines.append(f"    - {o['file']}:{o['line']} {o['what']} ({o['options']})")
    copies = m["option_copies"]
    assert isinstance(copies, list)
    lines.append(f"  and {len(copies)} checked copies (a test checks each against the core)")
    for o in copies:
        lines.append(
            f"    - {o['file']}:{o['line']} {o['what']} ({o['options']}), by {o['checked_by']}"
        )
    lits = m["default_literals"]
    assert isinstance(lits, dict)
    lines.append("Default literals outside defaults.rs")
    for const, d in lits.items():
        lines.append(
            f"  {const} = {d['value']:g}: {d['outside_defaults']} (in the stub {d['in_stub']})"
        )
        for s in d["sites"]:
            lines.append(f"    - {s}")
    act = m["actuator_sites"]
    assert isinstance(act, dict)
    enum_text = "; ".join(f"{k}: {' '.join(v)}" for k, v in act["enums"].items())
    lines.append(
        f"Actuator-kind match sites outside the actuator module: {act['rust_sites']} in "
        f"{act['rust_files']} Rust files, {act['python_sites']} in {act['python_files']} "
        f"Python files (enum {enum_text})"
    )
    for group in ("rust", "python"):
        for f, where in act[group].items():
            lines.append(f"    - {f}: lines {', '.join(map(str, where))}")
    longf = m["long_functions"]
    assert isinstance(longf, dict)
    lines.append("Long functions (lines, outside tests)")
    for group, d in longf.items():
        lines.append(
            f"  {group}: {d['functions']} functions; > 60: {d['over_60']}, > 80: {d['over_80']} "
            f"({d['over_80_unexplained']} not named in ARCHITECTURE.md), > 100: {d['over_100']}"
        )
        for r in d["over_80_list"]:
            mark = "" if r["in_architecture_md"] else "  [not in ARCHITECTURE.md]"
            lines.append(f"    - {r['lines']:4d}  {r['name']}  ({r['file']}:{r['line']}){mark}")
    for key, what in (("new_law", "control law"), ("new_trajectory", "trajectory kind")):
        e = m[key]
        assert isinstance(e, dict)
        own = " plus its own file" if e["own_file"] else ""
        lines.append(
            f"A new {what}: {e['files_enumerating']} files enumerate the existing ones "
            f"({e['sites']} sites); a new one must edit {len(e['must_edit'])}{own}, so it "
            f"touches {e['new_touches']} files"
        )
        for f, s in e["sites_by_file"].items():
            must = " (must edit)" if f in e["must_edit"] else ""
            lines.append(f"    - {f}: {', '.join(f'{n} {k}' for k, n in s.items())}{must}")
    pk = m["pickle_lines"]
    assert isinstance(pk, dict)
    lines.append(
        f"Hand-written pickle lines: {pk['total']} (pickle.rs {pk['pickle_rs']}, "
        f"{pk['reduce_methods']} __reduce__ methods {pk['reduce_lines']})"
    )
    for f, n in pk["where"].items():
        lines.append(f"    - {f}: {n}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--root", type=Path, default=ROOT, help="the checkout to measure")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args(argv)
    m = measure(args.root.resolve())
    print(json.dumps(m, indent=1) if args.json else report(m))
    return 0


if __name__ == "__main__":
    sys.exit(main())
