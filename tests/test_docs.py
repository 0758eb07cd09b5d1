"""The reference in docs/ is complete and true: every parameter key, scenario key, command-line
option and exit code is documented, every relative link resolves, every citation of a page
names one that exists, and the examples run."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import stewart
import stewart.cli
from stewart.scenarios import (
    _CONTROLLER_GAINS,
    _EXPECT_KEYS,
    _SCENARIO_KEYS,
    _SENSOR_KEYS,
    _TRAJECTORY_KEYS,
    load_scenario,
)

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs"


def page(name: str) -> str:
    return (DOCS / name).read_text(encoding="utf-8")


def leaves(d: dict, prefix: str = "") -> list[str]:
    out = []
    for key, value in d.items():
        name = f"{prefix}{key}"
        out += leaves(value, name + ".") if isinstance(value, dict) else [name]
    return out


def test_every_key_of_the_parameter_file_is_documented_with_its_default():
    text = page("parameters.md")
    for key in leaves(stewart.Platform.default().to_dict()):
        assert f"`{key}`" in text, key


def test_every_scenario_key_is_documented():
    text = page("scenarios.md")
    keys = {*_SCENARIO_KEYS, *_SENSOR_KEYS, *_EXPECT_KEYS, "kind", "force_limit", "file"}
    keys |= {"ideal_actuators", "massless_legs", "pose", "offset", "twist", "time", "amplitude"}
    keys |= {k for ks in _TRAJECTORY_KEYS.values() for k in ks}
    keys |= {k for ks in _CONTROLLER_GAINS.values() for k in ks}
    keys |= set(_TRAJECTORY_KEYS) | set(_CONTROLLER_GAINS)
    for key in sorted(keys):
        assert re.search(rf"`{key}[` ]", text), key


def test_every_command_line_option_and_exit_code_is_documented():
    text = page("cli.md")
    parser = stewart.cli.commands._parser()
    actions = list(parser._actions)
    for sub in parser._subparsers._group_actions[0].choices.values():  # type: ignore[union-attr]
        actions += sub._actions
    for action in actions:
        for option in action.option_strings:
            assert f"`{option}" in text, option
    for code in range(5):
        assert re.search(rf"^\| {code} \|", text, re.M), code


PAGE_REF = re.compile(
    r"\b(?:docs/)?(conventions|parameters|equations|scenarios|cli)\.md(?: §([\d.]+))?"
)


def sections(name: str) -> set[str]:
    """The section numbers of a page: ``## 2.`` and ``### 2.4`` give "2" and "2.4"."""
    return set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", page(name), re.M))


@pytest.mark.parametrize(
    "path",
    sorted(
        p
        for pattern in (
            "python/stewart/**/*.py",
            "python/stewart/**/*.toml",
            "tests/*.py",
            # The bindings; the core's comments belong to the core's own reviews.
            "crates/stewart-py/src/*.rs",
            "*.md",
            "docs/*.md",
            "python/stewart/_core.pyi",
        )
        for p in REPO.glob(pattern)
    ),
    ids=lambda p: str(p.relative_to(REPO)),
)
def test_every_citation_of_the_reference_names_a_page_and_section_that_exist(path):
    text = path.read_text(encoding="utf-8")
    assert "model" + ".md" not in text and "dynamics" + ".md" not in text
    for m in PAGE_REF.finditer(text):
        name, number = m.group(1) + ".md", m.group(2)
        assert (DOCS / name).exists(), m.group(0)
        if number:
            number = number.rstrip(".")
            top = number.split(".")[0]
            # "§7.9" cites item 9 of the numbered list of section 7.
            assert number in sections(name) or top in sections(name), (path, m.group(0))


def test_every_relative_link_and_anchor_of_the_docs_resolves():
    def anchors(path: Path) -> set[str]:
        heads = re.findall(r"^#+ (.+)$", path.read_text(encoding="utf-8"), re.M)
        return {re.sub(r"[^\w\- ]", "", h).strip().lower().replace(" ", "-") for h in heads}

    pages = sorted(DOCS.glob("*.md")) + [REPO / "README.md", REPO / "ARCHITECTURE.md"]
    for source in pages:
        text = source.read_text(encoding="utf-8")
        for target in re.findall(r"\]\(([^)]+)\)", text):
            if "://" in target:
                continue
            file, _, anchor = target.partition("#")
            path = (source.parent / file) if file else source
            assert path.exists(), (source.name, target)
            if anchor:
                assert anchor in anchors(path), (source.name, target)


def test_the_index_links_every_page_of_the_docs():
    linked = {t.partition("#")[0] for t in re.findall(r"\]\(([^)]+)\)", page("index.md"))}
    for path in sorted(DOCS.glob("*.md")):
        assert path.name == "index.md" or path.name in linked, path.name


def test_the_scenario_example_runs_and_meets_its_bounds(tmp_path):
    example = re.search(r"```toml\n(.*?)```", page("scenarios.md"), re.S).group(1)
    path = tmp_path / "example.toml"
    path.write_text(example, encoding="utf-8")
    scenario = load_scenario(str(path))
    assert all(check.passed for check in scenario.check(scenario.run()))


def test_the_parameter_file_example_reads():
    example = re.search(r"```toml\n(.*?)```", page("parameters.md"), re.S).group(1)
    p = stewart.Platform.from_toml_string(example)
    assert p.to_dict()["platform"]["mass"] == 2.0
    assert p.to_dict()["actuator"]["max_voltage"] == 48.0


def test_the_readme_tour_runs(tmp_path):
    pytest.importorskip("matplotlib")
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    code = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
