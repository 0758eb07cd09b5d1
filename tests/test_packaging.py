"""What a user installs: the glibc check of the manylinux wheels, the one version, the changelog,
and the optional extras documented where users look for them."""

from __future__ import annotations

import importlib.util
import platform
import re
import shutil
import subprocess
import sys
import zipfile
from importlib.metadata import metadata
from pathlib import Path

import pytest

import stewart
from _toml import tomllib

REPO = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location(
    "check_wheel_glibc", REPO / "scripts/check_wheel_glibc.py"
)
assert spec is not None and spec.loader is not None
glibc_check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(glibc_check)


def cargo_version() -> str:
    with open(REPO / "Cargo.toml", "rb") as f:
        return str(tomllib.load(f)["workspace"]["package"]["version"])


def pyproject() -> dict:
    with open(REPO / "pyproject.toml", "rb") as f:
        return tomllib.load(f)


@pytest.mark.parametrize(
    ("tags", "claim"),
    [
        ("manylinux_2_28_x86_64", ((2, 28), "x86_64")),
        ("manylinux2014_aarch64.manylinux_2_17_aarch64", ((2, 17), "aarch64")),
        ("manylinux_2_24_x86_64.manylinux2010_x86_64", ((2, 12), "x86_64")),
        ("manylinux1_x86_64", ((2, 5), "x86_64")),
    ],
)
def test_the_claim_is_the_lowest_glibc_of_the_manylinux_tags(tags, claim):
    assert glibc_check.claimed(f"stewart-0.1.0-cp310-abi3-{tags}.whl") == claim


@pytest.mark.parametrize(
    "name", ["stewart-0.1.0-cp310-abi3-linux_x86_64.whl", "stewart-0.1.0-cp310-abi3-win_amd64.whl"]
)
def test_a_wheel_without_a_manylinux_tag_has_no_claim(name):
    with pytest.raises(LookupError, match="no manylinux tag"):
        glibc_check.claimed(name)


@pytest.fixture(scope="module")
def getrandom_object(tmp_path_factory) -> Path:
    """A shared object that needs GLIBC_2.25 (getrandom), built by this machine's C compiler."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None or platform.system() != "Linux":
        pytest.skip("needs a C compiler on Linux")
    where = tmp_path_factory.mktemp("elf")
    source = where / "needs_getrandom.c"
    source.write_text(
        "#include <sys/random.h>\nint f(void) { char b[4]; return (int)getrandom(b, 4, 0); }\n"
    )
    subprocess.run(
        [cc, "-shared", "-fPIC", "-o", str(where / "x.so"), str(source)], check=True, timeout=60
    )
    return where / "x.so"


def wheel_with(obj: Path, tags: str, where: Path) -> Path:
    wheel = where / f"fake-0.1-cp310-abi3-{tags}.whl"
    with zipfile.ZipFile(wheel, "w") as z:
        z.write(obj, "fake/_x.abi3.so")
    return wheel


def test_a_wheel_needing_a_newer_glibc_than_its_tag_fails_naming_the_symbol(
    getrandom_object, tmp_path, capsys
):
    machine = platform.machine()
    wheel = wheel_with(getrandom_object, f"manylinux_2_17_{machine}", tmp_path)
    failures, highest = glibc_check.check(wheel)
    assert highest >= (2, 25)
    assert any("GLIBC_2.25 > 2.17" in f and "getrandom" in f for f in failures), failures
    assert glibc_check.main([str(wheel)]) == 1
    assert "getrandom" in capsys.readouterr().err


def test_the_same_object_keeps_a_claim_at_or_above_what_it_needs(getrandom_object, tmp_path):
    machine = platform.machine()
    glibc = platform.libc_ver()[1]
    major, minor = (int(x) for x in glibc.split(".")[:2])
    wheel = wheel_with(getrandom_object, f"manylinux_{major}_{minor}_{machine}", tmp_path)
    assert glibc_check.check(wheel)[0] == []
    assert glibc_check.main([str(wheel)]) == 0


def test_an_object_for_another_processor_than_the_tag_fails(getrandom_object, tmp_path):
    other = "aarch64" if platform.machine() == "x86_64" else "x86_64"
    wheel = wheel_with(getrandom_object, f"manylinux_2_99_{other}", tmp_path)
    failures, _ = glibc_check.check(wheel)
    assert any(f"the tag says {other}" in f for f in failures), failures


def test_the_command_and_the_package_print_the_cargo_version():
    out = subprocess.run(
        [sys.executable, "-m", "stewart", "--version"],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert out.stdout.strip() == f"stewart {cargo_version()}"
    assert stewart.__version__ == cargo_version()
    assert metadata("stewart")["Version"] == cargo_version()


def test_the_changelog_has_a_section_for_the_version_and_one_for_what_is_unreleased():
    headings = re.findall(r"^## (.+)$", (REPO / "CHANGELOG.md").read_text(encoding="utf-8"), re.M)
    assert headings[0] == "Unreleased"
    assert any(h.split()[0] == cargo_version() for h in headings[1:]), headings


def test_every_optional_extra_is_listed_in_the_install_docs_with_its_packages():
    extras = pyproject()["project"]["optional-dependencies"]
    text = (REPO / "docs/packaging.md").read_text(encoding="utf-8")
    section = text[text.index("## Extras") :]
    for extra, requirements in extras.items():
        if extra == "test":
            continue
        row = re.search(rf"^\| `{extra}` \|(.*)$", section, re.M)
        assert row, f"extra {extra!r} has no row in docs/packaging.md's extras table"
        for requirement in requirements:
            name = re.match(r"[A-Za-z0-9_.-]+", requirement).group(0)
            assert name in row.group(1), (extra, name)


def test_the_license_files_are_in_the_metadata():
    files = pyproject()["project"]["license-files"]
    assert sorted(files) == ["LICENSE-APACHE", "LICENSE-MIT"]
    assert all((REPO / f).read_text(encoding="utf-8").strip() for f in files)
    assert pyproject()["project"]["license"] == "MIT OR Apache-2.0"
