"""The import graphs of ARCHITECTURE.md's "Counts", measured by scripts/architecture.py: the
counter finds the cycles it should on small crates and packages, and on the project no change
adds an import cycle that grows what the cycles hold (the core's modules, the binding's and the
package's files)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("architecture", REPO / "scripts" / "architecture.py")
assert _spec is not None and _spec.loader is not None
arch = importlib.util.module_from_spec(_spec)
sys.modules["architecture"] = arch
_spec.loader.exec_module(arch)

# The import cycles when this test last moved: (cycles, what they hold), the core counted by
# module (a layer's child, e.g. `model::actuator`, so that splitting a module into files
# changes nothing) and by file (no file of a module imports one that imports it back), the
# binding and the package by file. A change fails when it adds a cycle
# and grows what the cycles hold; removing an edge can split one cycle into two, and a new
# module can join a cycle that is already there, so either alone passes. When the figures
# fall, lower them here and in ARCHITECTURE.md's "Counts".
CEILING = {"core": (0, 0), "core files": (0, 0), "binding": (0, 0), "python": (0, 0)}


@pytest.fixture(scope="module")
def graphs() -> dict[str, dict[str, set[str]]]:
    every, _ = arch.python_edges(REPO / arch.PACKAGE, REPO)
    return {
        "core files": arch.Crate(REPO / arch.CORE, base=REPO).edges(),
        "binding": arch.Crate(REPO / arch.BINDING, base=REPO).edges(),
        "python": every,
    }


@pytest.mark.parametrize("name", sorted(CEILING))
def test_the_import_cycles_do_not_grow(graphs, name):
    graph = arch.by_module(graphs["core files"], arch.CORE) if name == "core" else graphs[name]
    report = arch.cycle_report(graph)
    cycles, caught = report["cycles"], report["files_in_cycles"]
    most_cycles, most_caught = CEILING[name]
    assert cycles <= most_cycles or caught <= most_caught, (
        f"{name}: {cycles} import cycles holding {caught}, more than the {most_cycles} "
        f"holding {most_caught} of ARCHITECTURE.md: {report['components']}"
    )


def test_the_module_tree_holds_every_source_file(graphs):
    for name, src in (("core files", arch.CORE), ("binding", arch.BINDING)):
        found = set(graphs[name])
        on_disk = {str(p.relative_to(REPO)) for p in (REPO / src).rglob("*.rs")}
        # Only modules declared under #[cfg(test)] are left out of the graph.
        assert all(Path(f).stem.startswith("test") for f in on_disk - found), on_disk - found
        assert found <= on_disk
    py = {str(p.relative_to(REPO)) for p in (REPO / arch.PACKAGE).rglob("*.py")}
    assert py <= set(graphs["python"])


def write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


CRATE = {
    "lib.rs": "pub mod a;\npub mod layer;\n#[cfg(test)]\nmod test_only;\n"
    "pub use layer::b;\npub use a::Alpha;\n",
    "a.rs": (
        "//! Uses [`crate::layer::c`] in a comment only.\n"
        "use crate::b::Beta;\n"
        'const TEXT: &str = "crate::layer::c::Gamma \\\n { not a brace";\n'
        "pub struct Alpha(Beta);\n"
        "#[cfg(test)]\nmod tests {\n    use crate::layer::c::Gamma;\n}\n"
    ),
    "layer/mod.rs": "pub mod b;\npub mod c;\n",
    "layer/b.rs": "pub struct Beta;\npub fn f() -> Option<crate::Alpha> { None }\n",
    "layer/c.rs": "use super::b::Beta;\npub struct Gamma(Beta);\n",
    "test_only.rs": "use crate::a::Alpha;\n",
}


def test_a_crate_with_one_loop_through_a_re_export_has_one_cycle(tmp_path):
    write(tmp_path / "src", CRATE)
    graph = arch.Crate(tmp_path / "src").edges()
    report = arch.cycle_report(graph)
    a, b, c = (str(Path("src", f)) for f in ("a.rs", "layer/b.rs", "layer/c.rs"))
    # `crate::Alpha` (lib.rs's re-export) is `a`, `crate::b` is `layer::b`; the comment, the
    # string and the test module name `c` without using it.
    assert graph[a] == {b} and graph[b] == {a} and graph[c] == {b}
    assert report["components"] == [sorted([a, b])]
    assert str(Path("src", "test_only.rs")) not in graph


def test_removing_the_upward_use_leaves_no_cycle(tmp_path):
    files = dict(CRATE)
    files["layer/b.rs"] = "pub struct Beta;\n"
    write(tmp_path / "src", files)
    assert arch.cycle_report(arch.Crate(tmp_path / "src").edges())["cycles"] == 0


def test_a_re_export_counts_as_its_module_unless_followed(tmp_path):
    files = {
        "lib.rs": "pub mod low;\npub mod high;\n",
        "low/mod.rs": "pub mod event;\npub use event::Event;\n",
        "low/event.rs": "pub struct Event;\npub fn up() { crate::high::run(); }\n",
        "high.rs": "pub fn run() {}\npub fn g(_: crate::low::Event) {}\n",
    }
    write(tmp_path / "src", files)
    high, event = str(Path("src", "high.rs")), str(Path("src", "low", "event.rs"))
    as_written = arch.Crate(tmp_path / "src").edges()
    followed = arch.Crate(tmp_path / "src", follow_reexports=True).edges()
    assert as_written[high] == {str(Path("src", "low", "mod.rs"))}
    assert followed[high] == {event}
    assert arch.cycle_report(as_written)["cycles"] == 1
    assert arch.cycle_report(followed)["components"] == [sorted([event, high])]


def test_the_files_of_one_module_are_one_node(tmp_path):
    src = "crates/x/src"
    graph = {
        f"{src}/model/actuator/mod.rs": {f"{src}/model/actuator/drive.rs"},
        f"{src}/model/actuator/drive.rs": {f"{src}/model/actuator/mod.rs", f"{src}/error.rs"},
        f"{src}/error.rs": {f"{src}/model/platform.rs"},
        f"{src}/model/platform.rs": {f"{src}/model/actuator/drive.rs"},
    }
    modules = arch.by_module(graph, src)
    assert modules == {
        "model::actuator": {"error"},
        "error": {"model::platform"},
        "model::platform": {"model::actuator"},
    }
    assert arch.cycle_report(modules)["components"] == [
        ["error", "model::actuator", "model::platform"]
    ]


def test_a_deferred_import_still_closes_a_cycle(tmp_path):
    write(
        tmp_path / "pkg",
        {
            "__init__.py": "from .x import f\n",
            "x.py": "from pkg.y import g\n\ndef f():\n    return g()\n",
            "y.py": "def g():\n    from . import x\n    return x\n",
            "z.py": "import pkg.x\n",
        },
    )
    every, top = arch.python_edges(tmp_path / "pkg")
    x, y = str(Path("pkg", "x.py")), str(Path("pkg", "y.py"))
    assert arch.cycle_report(every)["components"] == [sorted([x, y])]
    assert arch.cycle_report(top)["cycles"] == 0
    assert every[str(Path("pkg", "z.py"))] == {x}


def test_the_python_api_imports_neither_the_figures_nor_the_report_nor_the_cli(graphs):
    # Every import of the package, deferred ones included, goes down the layers: the API
    # imports only the API, the figures the API, the report those two, the command line all
    # three; nothing imports the package's front (`stewart/__init__.py`).
    layers = arch.layer_report(graphs["python"], arch.PACKAGE)
    assert layers["against"] == [], layers["against"]
    files = layers["files"]
    assert all(files.get(layer, 0) > 0 for layer in arch.PY_LAYERS), files


def test_an_import_against_the_layers_is_found(tmp_path):
    write(
        tmp_path / "pkg",
        {
            "__init__.py": "from pkg.api import f\nimport pkg.figures.draw\n",
            "__main__.py": "from pkg.cli.main import main\n",
            "api.py": "def f():\n    from pkg.report import page\n    return page\n",
            "figures/__init__.py": "",
            "figures/draw.py": "from pkg import api\n",
            "report/__init__.py": "",
            "report/page.py": "from pkg.figures import draw\nfrom pkg.api import f\n",
            "cli/__init__.py": "",
            "cli/main.py": "from pkg.report import page\nfrom pkg import f\n",
        },
    )
    every, _ = arch.python_edges(tmp_path / "pkg")
    layers = arch.layer_report(every, "pkg")
    assert layers["files"] == {"front": 2, "api": 1, "figures": 2, "report": 2, "cli": 2}
    api, page = str(Path("pkg", "api.py")), str(Path("pkg", "report", "page.py"))
    main, front = str(Path("pkg", "cli", "main.py")), str(Path("pkg", "__init__.py"))
    assert layers["against"] == [
        f"{api} (api) -> {page} (report)",
        f"{main} (cli) -> {front} (front)",
    ]


# The run-option lists and the default literals when this test last moved (ARCHITECTURE.md,
# "Counts"): a change may not list the run options again nor write a named default again.
# The one list: the core's `RunOptions`; the stub's `RunOptions` is a checked copy (its test in
# tests/test_run_options.py checks it against the core's serde form), not a definition.
OPTION_LISTS = 1
LITERALS = {
    "KAPPA_MAX": 0,
    "CONTROL_RATE": 0,
    "KAPPA_CHECK_EVERY": 0,
    "FK_TOLERANCE": 0,
    "FK_MAX_ITERATIONS": 0,
}


def test_the_run_options_are_not_listed_again_nor_their_defaults_written_again():
    lists = arch.option_lists(REPO)
    assert len(lists) <= OPTION_LISTS, lists
    literals = arch.default_literals(REPO)
    for name, most in LITERALS.items():
        found = literals[name]
        assert found["outside_defaults"] <= most, (name, found["sites"])


def test_a_copy_of_the_options_counts_apart_only_while_its_test_is_there(tmp_path):
    stub_file, what = next(iter(arch.CHECKED_COPIES))
    test_file, test = arch.CHECKED_COPIES[(stub_file, what)]
    fields = "".join(f"    {name}: int\n" for name in arch.RUN_OPTIONS)
    write(tmp_path, {stub_file: f"{what}:\n{fields}"})
    assert [o["what"] for o in arch.option_lists(tmp_path)] == [what]
    assert arch.checked_option_copies(tmp_path) == []
    write(tmp_path, {test_file: f"def {test}() -> None:\n    pass\n"})
    assert arch.option_lists(tmp_path) == []
    assert [o["checked_by"] for o in arch.checked_option_copies(tmp_path)] == [
        f"{test_file}::{test}"
    ]


def test_no_actuator_kind_is_matched_outside_the_actuator_module():
    # The actuator itself answers (ARCHITECTURE.md, "Counts"): no `match` on its variants
    # outside `model/actuator/`, no comparison with a kind's name in the package.
    sites = arch.actuator_sites(REPO)
    assert sites["rust_sites"] == 0 and sites["python_sites"] == 0, (sites["rust"], sites["python"])


# The registries' figures when this test last moved (ARCHITECTURE.md's "Counts"): the files a
# new law or trajectory kind touches (the registry and enumeration sites it must edit, plus its
# own file for a law), and the hand-written pickle lines. When they fall, lower them here and
# there.
ENUMERATION_CEILING = {"new_law": 2, "new_trajectory": 2}
PICKLE_LINES_CEILING = 132


@pytest.mark.parametrize("key", sorted(ENUMERATION_CEILING))
def test_the_enumerations_of_laws_and_kinds_do_not_grow(key):
    e = arch.enumerations(REPO, arch.LAWS if key == "new_law" else arch.TRAJECTORIES)
    assert e["new_touches"] <= ENUMERATION_CEILING[key], e["where"]


def test_a_registry_and_an_enumeration_must_be_edited_definitions_and_conveniences_not(tmp_path):
    # Laws that are types of their own: their definitions, a registry, a re-export, the
    # stub's named constructors and a reader of the registry; and one hand-written list.
    core, stub = tmp_path / arch.CORE, tmp_path / arch.STUB
    write(
        core,
        {
            "lib.rs": "pub mod laws;\npub use laws::{PdGravity, PdPlus, SlotineLi};\n",
            "laws.rs": "pub struct PdGravity;\npub struct PdPlus;\npub struct SlotineLi;\n"
            'impl Law for PdGravity {\n    const NAME: &str = "pd_gravity";\n}\n'
            'impl Law for PdPlus {\n    const NAME: &str = "pd_plus";\n}\n'
            'impl Law for SlotineLi {\n    const NAME: &str = "slotine_li";\n}\n'
            + "pub static LAWS: &[Entry] = &[\n    Entry::of::<PdGravity>(),\n"
            + "\n" * 20
            + "    Entry::of::<PdPlus>(),\n    Entry::of::<SlotineLi>(),\n];\n",
        },
    )
    write(
        stub.parent,
        {
            "_core.pyi": "class Controller:\n    def pd_gravity(self) -> None: ...\n"
            "    def pd_plus(self) -> None: ...\n    def slotine_li(self) -> None: ...\n",
            "scenarios.py": '"""pd_gravity, pd_plus and slotine_li are read."""\n'
            "LAWS = Controller.laws()\nSUGAR = ('pd_gravity', 'pd_plus', 'slotine_li')\n",
        },
    )
    e = arch.enumerations(tmp_path, arch.LAWS)
    assert e["sites_by_file"] == {
        f"{arch.CORE}/laws.rs": {"registry": 1, "definitions": 1},
        f"{arch.CORE}/lib.rs": {"convenience": 1},
        f"{arch.PACKAGE}/scenarios.py": {"convenience": 1},
        arch.STUB: {"convenience": 1},
    }
    assert e["must_edit"] == [f"{arch.CORE}/laws.rs"] and e["own_file"]
    assert e["new_touches"] == 2
    # A list of the laws by hand, beside the others, is an enumeration a new law must edit.
    write(core, {"table.rs": "fn labels() -> [&str; 3] {\n"
                 "    [\"pd_gravity\", \"pd_plus\", \"slotine_li\"]\n}\n"})  # fmt: skip
    e = arch.enumerations(tmp_path, arch.LAWS)
    assert e["sites_by_file"][f"{arch.CORE}/table.rs"] == {"enumeration": 1}
    assert e["new_touches"] == 3


def test_kinds_that_are_variants_of_one_enum_are_added_in_its_file(tmp_path):
    variants = "Kane { t: f64 },\n    RampSine { a: f64 },\n    Hermite(H),\n"
    arms = "".join(f'            Self::{v} {{ .. }} => "{v}",\n' for v in ("Kane", "RampSine"))
    write(
        tmp_path / arch.CORE,
        {
            "lib.rs": "pub mod trajectory;\n",
            "trajectory.rs": f"pub enum Trajectory {{\n    {variants}}}\n"
            "impl Trajectory {\n    fn name(&self) -> &str {\n        match self {\n"
            f'{arms}            Self::Hermite(_) => "hermite",\n        }}\n    }}\n}}\n',
        },
    )
    write(tmp_path, {arch.STUB: ""})
    e = arch.enumerations(tmp_path, arch.TRAJECTORIES)
    assert e["sites_by_file"] == {f"{arch.CORE}/trajectory.rs": {"enumeration": 1}}
    assert not e["own_file"] and e["new_touches"] == 1


def test_the_hand_written_pickle_lines_do_not_grow():
    p = arch.pickle_lines(REPO)
    assert p["total"] <= PICKLE_LINES_CEILING, p["where"]


def test_the_pickle_lines_are_pickle_rs_and_the_reduce_methods(tmp_path):
    write(
        tmp_path / arch.BINDING,
        {
            "lib.rs": "mod pickle;\nmod a;\n",
            "pickle.rs": "// restore\npub fn restore() {}\n\n",
            "a.rs": "struct A;\nimpl A {\n    fn __reduce__(&self) {\n        todo!()\n    }\n"
            "    fn other(&self) {}\n}\n",
        },
    )
    p = arch.pickle_lines(tmp_path)
    assert (p["pickle_rs"], p["reduce_methods"], p["reduce_lines"], p["total"]) == (3, 1, 3, 6)
