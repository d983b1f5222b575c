"""moth animate: the frames (count, size, rate), the drawing convention of the bodies and
controls, the view, the output formats and the refusals."""

import math

import numpy as np
import pytest

from moth import animation, cli
from moth.flight import Flight, save_flight
from moth.model import params


def moving_flight(n=40, treatment="fa", box="paper-text"):
    """A made-up flight of n re-plans (5 ms each) that turns, climbs and uses every control."""
    t = np.arange(n + 1) * 0.005
    states = np.zeros((n + 1, 8))
    states[:, 0] = 0.5 * np.sin(3 * t)
    states[:, 1] = 2.0 * t
    states[:, 2] = math.pi / 2 + 2.0 * t
    states[:, 3] = 3 * math.pi / 2 + 1.0 * t
    rng = np.random.default_rng(0)
    controls = np.column_stack([rng.uniform(0, 44300, n), rng.uniform(0, 2 * math.pi, n),
                                rng.uniform(-1e5, 1e5, n), rng.uniform(-1e5, 1e5, n)])
    goal = np.zeros((n, 8))
    goal[:, 1] = np.sin(2 * math.pi * (t[:-1] + 0.02))
    z = np.zeros(n)
    return Flight(times=t, states=states, controls=controls, predicted=states[1:], goal=goal,
                  loss=z, diverged=z.astype(np.int64), refined=np.full(n, 3),
                  tracking_error=z + 0.1, work=z + 1.0, cost_of_transport=z + 2.0,
                  params=params(treatment), settings={"horizon": 0.02, "box": box}, seed=7)


def test_gif_has_one_frame_per_step_of_the_flight_at_the_rate_asked(tmp_path):
    from PIL import Image

    f = moving_flight(40)                               # 0.2 s of flight
    res = animation.animate(f, tmp_path / "f.gif", fps=20, speed=0.1, progress=False)
    assert res.frames == 41                             # 0.2 s / (0.1 / 20 s) + the first
    with Image.open(tmp_path / "f.gif") as im:
        assert im.n_frames == 41
        assert im.size == res.size == (800, 560)
        assert im.info["duration"] == 50                # ms per frame at 20 frames/s
        im.seek(0)
        first = np.asarray(im.convert("RGB"))
        im.seek(40)
        last = np.asarray(im.convert("RGB"))
    assert (first != last).any(axis=-1).mean() > 0.002  # the moth moved
    assert list(tmp_path.iterdir()) == [tmp_path / "f.gif"]  # no temporary left


def test_real_time_and_slow_motion_frame_counts():
    assert animation.frame_times(0.0, 10.0, fps=20, speed=1.0).size == 201
    assert animation.frame_times(0.0, 10.0, fps=20, speed=0.25).size == 801
    np.testing.assert_allclose(np.diff(animation.frame_times(0.0, 0.5, fps=25, speed=0.5)), 0.02)


def test_geometry_follows_the_model_convention():
    """Centres L1 along θ and L2 along φ, the force at L3 along θ + α, arcs ∝ τ (derive/model.py)."""
    p = params("fs")                                    # force point shifted: L3 != L1
    th, ph, alpha = 0.3, 4.0, 1.1
    y = [1.0, -2.0, th, ph, 9, 9, 9, 9]
    u = [22150.0, alpha, -5e4, 1e5]
    g = animation.geometry(p, y, u, f_max=44300.0, tau_max={"tau_wing": 1e5, "tau_abdo": 1e5},
                           arrow_max=4.0)
    joint = np.array([1.0, -2.0])
    np.testing.assert_allclose(g["head"]["centre"], joint + p.L1 * np.array([math.cos(th), math.sin(th)]))
    np.testing.assert_allclose(g["abdomen"]["centre"], joint + p.L2 * np.array([math.cos(ph), math.sin(ph)]))
    assert g["head"]["angle_deg"] == pytest.approx(math.degrees(th))
    assert g["head"]["semi_axes"] == (p.a1, p.b1) and g["abdomen"]["semi_axes"] == (p.a2, p.b2)
    tail = joint + p.L3 * np.array([math.cos(th), math.sin(th)])
    np.testing.assert_allclose(g["force"]["tail"], tail)
    np.testing.assert_allclose(g["force"]["tip"], tail + 2.0 * np.array([math.cos(th + alpha),
                                                                         math.sin(th + alpha)]))
    assert g["tau_wing"]["sweep"] == pytest.approx(math.radians(animation.ARC_AT_MAX_DEG))
    assert g["tau_abdo"]["sweep"] == pytest.approx(-0.5 * math.radians(animation.ARC_AT_MAX_DEG))
    np.testing.assert_allclose(g["tau_abdo"]["centre"], joint)
    np.testing.assert_allclose(g["tau_wing"]["centre"], g["head"]["centre"])


def test_arcs_scale_to_the_flights_box():
    """The same torque sweeps ten times less under authors-code's ±1e6 dyn·cm abdominal box."""
    from matplotlib.patches import Ellipse

    f = moving_flight(4, box="authors-code")
    f.controls[:] = [0.0, 0.0, 1e5, 0.0]
    fig = animation.snapshot(f, 0.0)
    ax = fig.axes[0]
    ellipses = sorted((p for p in ax.patches if isinstance(p, Ellipse)), key=lambda e: e.width)
    assert [e.width for e in ellipses] == [2 * f.params.a1, 2 * f.params.a2]
    assert ellipses[0].angle == pytest.approx(90.0) and ellipses[1].angle == pytest.approx(270.0)
    arcs = [line for line in ax.lines if line.get_color() in ("C2", "#2ca02c") and len(line.get_xdata()) > 2]
    (arc,) = arcs
    x, y = arc.get_xdata(), arc.get_ydata()
    angles = np.unwrap(np.arctan2(y - f.states[0, 1], x - f.states[0, 0]))
    assert math.degrees(angles[-1] - angles[0]) == pytest.approx(0.1 * animation.ARC_AT_MAX_DEG)
    text = " ".join(t.get_text() for t in fig.legends[0].get_texts())
    assert "1,000,000 dyn·cm" in text and "control box authors-code" in fig.get_suptitle()


def test_snapshot_labels_and_corner_text(tmp_path):
    fig = animation.snapshot(moving_flight(), 0.1, path=tmp_path / "frame.png")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x [cm]" and ax.get_ylabel() == "y [cm]"
    corner = [t.get_text() for t in ax.texts if t.get_text().startswith("t =")]
    assert corner == ["t =  0.100 s (real time)\ntracking error 0.1 body lengths"]
    assert (tmp_path / "frame.png").read_bytes()[:4] == b"\x89PNG"


def test_view_follows_a_flight_that_spans_far():
    f = moving_flight(40)
    f.states[:, 0] = np.linspace(0, 500, 41)            # 5 m in 0.2 s: far past 15 body lengths
    fig = animation.snapshot(f, 0.1)
    (x0, x1) = fig.axes[0].get_xlim()
    assert x0 < 250 < x1 and x1 - x0 == pytest.approx(2 * animation.FOLLOW_HALF_WIDTH * f.params.body_length)
    fixed = animation.snapshot(f, 0.1, view="fixed").axes[0].get_xlim()
    assert fixed[0] < 0 and fixed[1] > 500


def test_a_diverged_flight_animates_up_to_its_last_finite_state(tmp_path):
    f = moving_flight(40)
    f.states[30:] = np.nan
    res = animation.animate(f, tmp_path / "d.gif", fps=20, speed=0.1, progress=False)
    assert res.frames == 30 and res.flight_time == pytest.approx(0.145)


def test_mp4_when_imageio_ffmpeg_is_installed(tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    res = animation.animate(moving_flight(20), tmp_path / "f.mp4", fps=20, speed=0.1,
                            progress=False)
    frames, _secs = imageio_ffmpeg.count_frames_and_secs(str(res.path))
    assert frames == res.frames == 21


def test_mp4_without_imageio_ffmpeg_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setattr(animation, "video_formats", lambda: {".gif": True, ".mp4": False})
    with pytest.raises(ValueError, match=r"path: writing \.mp4 needs the imageio-ffmpeg package"):
        animation.animate(moving_flight(4), tmp_path / "f.mp4")
    assert not (tmp_path / "f.mp4").exists()


@pytest.mark.parametrize("kw, message", [
    ({"fps": 0}, r"fps: expected an integer in \[1, 50\], got 0"),
    ({"fps": 2.5}, r"fps: expected an integer in \[1, 50\], got 2.5"),
    ({"speed": 0}, r"speed: expected a number of flight seconds per second in \[0.001, 1000\]"),
    ({"speed": float("nan")}, r"speed: expected a number of flight seconds per second"),
    ({"speed": 1e-3}, (r"speed: 0.2 s of flight at ×0.001 and 20 frames/s is 4,001 frames; "
                      r"expected at most 3,000")),
    ({"view": "zoom"}, r"view: expected one of auto, fixed, follow, got 'zoom'"),
])
def test_bad_arguments_are_named(tmp_path, kw, message):
    with pytest.raises(ValueError, match=message):
        animation.animate(moving_flight(), tmp_path / "f.gif", progress=False, **kw)
    assert not list(tmp_path.iterdir())


def test_a_flight_without_replans_is_refused(tmp_path):
    f = moving_flight(0)
    with pytest.raises(ValueError, match="flight: it has no re-plans; nothing to animate"):
        animation.animate(f, tmp_path / "f.gif")


def test_cli_writes_the_gif_beside_the_file_by_default(tmp_path, capsys):
    from PIL import Image

    nc = save_flight(moving_flight(20), tmp_path / "F.nc")
    assert cli.main(["animate", str(nc), "--speed", "0.1", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"wrote {tmp_path / 'F.gif'}: 21 frames at 20 frames/s")
    with Image.open(tmp_path / "F.gif") as im:
        assert im.n_frames == 21
