"""Each figure of `stewart.figures.plotting` is returned and written as a non-empty image;
matplotlib stays optional."""

from __future__ import annotations

import subprocess
import sys

import pytest

from stewart.figures import plotting
from stewart.scenarios import load_scenario

pytest.importorskip("matplotlib")

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run():
    scenario = load_scenario("case2_disturbed")
    return scenario, scenario.run()


def assert_png(path, min_bytes=10_000):
    data = path.read_bytes()
    assert data[:8] == PNG, path
    assert len(data) > min_bytes, (path, len(data))


@pytest.mark.parametrize(
    "figure",
    [
        plotting.leg_lengths,
        plotting.leg_speeds,
        plotting.tracking_errors,
        plotting.actuator_forces,
        plotting.lyapunov_energy,
    ],
    ids=lambda f: f.__name__,
)
def test_each_time_history_figure_is_written_as_a_png(figure, run, tmp_path):
    _, result = run
    path = tmp_path / "sub" / f"{figure.__name__}.png"
    fig = figure(result, path)
    assert fig.axes
    assert_png(path)


def test_leg_speeds_mark_published_values(run, tmp_path):
    _, result = run
    claimed = [0.43, 0.49, 0.48, 0.50, 0.50, 0.49]
    plotting.leg_speeds(result, tmp_path / "s.png", claimed=claimed, claimed_time=0.6)
    assert_png(tmp_path / "s.png")
    with pytest.raises(ValueError, match="six speeds"):
        plotting.leg_speeds(result, tmp_path / "bad.png", claimed=[0.4])


def test_error_comparison_is_written(run, tmp_path):
    _, result = run
    path = tmp_path / "cmp.png"
    plotting.error_comparison({"disturbed": result}, path, reference_lines={"paper": 0.006})
    assert_png(path)


def test_the_platform_is_drawn_at_chosen_instants(run, tmp_path):
    scenario, result = run
    path = tmp_path / "platform.png"
    fig = plotting.platform_drawing(result, scenario.platform, path, times=(0.0, 0.25, 0.5, 1.0))
    assert len(fig.axes) == 4
    assert_png(path)


def test_the_animation_is_written_when_a_writer_exists(run, tmp_path):
    writer = plotting.animation_writer()
    if writer is None:
        pytest.skip("neither pillow nor ffmpeg is available to matplotlib")
    scenario, result = run
    path = plotting.animation(result, scenario.platform, tmp_path / "anim.gif", frames=4)
    assert path.suffix == writer[1]
    data = path.read_bytes()
    assert len(data) > 5_000
    if writer[0] == "pillow":
        assert data[:6] in (b"GIF87a", b"GIF89a")
        from PIL import Image

        with Image.open(path) as image:
            assert image.n_frames == 4


def test_importing_plotting_does_not_import_matplotlib():
    code = (
        "import sys, stewart.figures.plotting, stewart.cli, stewart.report, stewart.scenarios; "
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
