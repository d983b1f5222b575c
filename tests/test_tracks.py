"""Tests of moth.experiment.tracks and `moth tracks`: truth known by construction."""

import numpy as np
import pandas as pd
import pytest

from moth import cli
from moth.experiment.path_metrics import (
    box_dimension,
    duration,
    metrics,
    rms_acceleration,
    rms_velocity,
    spectrum,
    tortuosity,
)
from moth.experiment.tracks import (
    Track,
    load_dlc,
)

# ----------------------------------------------------------------------------- helpers


def write_dlc(path, parts, multi=False, individuals=("individual0",)):
    """Write a DeepLabCut file; ``parts`` maps bodypart -> (xy (N,2), likelihood (N,))."""
    scorer = "DLC_resnet50_mothMay1shuffle1_100000"
    cols, data = [], []
    for ind_i, ind in enumerate(individuals if multi else (None,)):
        for bp, (xy, lik) in parts.items():
            xy = np.asarray(xy) + 1000.0 * ind_i  # individuals differ
            for name, col in (("x", xy[:, 0]), ("y", xy[:, 1]), ("likelihood", lik)):
                cols.append((scorer, ind, bp, name) if multi else (scorer, bp, name))
                data.append(col)
    names = ["scorer", "individuals", "bodyparts", "coords"] if multi else [
        "scorer", "bodyparts", "coords"]
    df = pd.DataFrame(np.column_stack(data), columns=pd.MultiIndex.from_tuples(cols, names=names))
    if str(path).endswith(".h5"):
        df.to_hdf(path, key="df_with_missing", mode="w")
    else:
        df.to_csv(path)
    return path


def random_walk(n, seed, step=2.0):
    rng = np.random.default_rng(seed)
    return 100.0 + np.cumsum(rng.normal(0, step, (n, 2)), axis=0)


def koch(level):
    rot = np.array([[0.5, -np.sqrt(3) / 2], [np.sqrt(3) / 2, 0.5]])
    p = np.array([[0.0, 0.0], [1.0, 0.0]])
    for _ in range(level):
        d = (p[1:] - p[:-1]) / 3
        a = p[:-1]
        new = np.stack([a, a + d, a + d + d @ rot.T, a + 2 * d], axis=1).reshape(-1, 2)
        p = np.vstack([new, p[-1:]])
    return p


def sierpinski_arrowhead(level):
    s = "A"
    for _ in range(level):
        s = "".join({"A": "B-A-B", "B": "A+B+A"}.get(c, c) for c in s)
    ang, pts = 0.0 if level % 2 == 0 else np.pi / 3, [(0.0, 0.0)]
    for c in s:
        if c in "AB":
            x, y = pts[-1]
            pts.append((x + np.cos(ang), y + np.sin(ang)))
        else:
            ang += np.pi / 3 if c == "+" else -np.pi / 3
    p = np.array(pts)
    return p / np.ptp(p[:, 0])


def power_law_noise(n, beta, rng):
    f = np.fft.rfftfreq(n)
    spec = rng.normal(size=f.size) + 1j * rng.normal(size=f.size)
    spec[1:] *= f[1:] ** (-beta / 2)
    spec[0] = 0
    return np.fft.irfft(spec, n)


# ----------------------------------------------------------------------------- loading


@pytest.mark.parametrize("suffix", [".h5", ".csv"])
@pytest.mark.parametrize("multi", [False, True])
def test_load_dlc_roundtrip_and_masking(tmp_path, suffix, multi):
    n = 50
    rng = np.random.default_rng(3)
    head, thorax = rng.uniform(0, 640, (n, 2)), rng.uniform(0, 640, (n, 2))
    lik = rng.uniform(0.5, 1.0, n)
    lik[[0, 7, 8]] = [0.2, 0.89, 0.9]  # below, just below, exactly at the threshold
    path = write_dlc(tmp_path / f"moth{suffix}", {"head": (head, lik), "thorax": (thorax, np.ones(n))},
                     multi=multi)
    tr = load_dlc(path, bodypart="head", likelihood=0.9, fps=100, scale=0.5)
    assert isinstance(tr, Track) and tr.source == path and tr.bodypart == "head"
    keep = lik >= 0.9
    assert np.isnan(tr.xy[~keep]).all()
    np.testing.assert_allclose(tr.xy[keep], 0.5 * head[keep], rtol=1e-12)
    assert tr.likelihood == 0.9 and tr.individual == ("individual0" if multi else "individual_0")
    np.testing.assert_allclose(tr.time, np.arange(n) / 100)
    assert tr.fps == 100
    other = load_dlc(path, bodypart="thorax", likelihood=0.9, fps=100)
    np.testing.assert_allclose(other.xy, thorax)


@pytest.mark.parametrize("suffix", [".h5", ".csv"])
def test_multi_animal_needs_an_individual(tmp_path, suffix):
    n = 10
    xy = np.arange(2 * n, dtype=float).reshape(n, 2)
    path = write_dlc(tmp_path / f"two{suffix}", {"head": (xy, np.ones(n))}, multi=True,
                     individuals=("ind1", "ind2"))
    with pytest.raises(ValueError, match=r"two.*ind1, ind2"):
        load_dlc(path)
    np.testing.assert_allclose(load_dlc(path, individual="ind2", fps=100).xy, xy + 1000)
    with pytest.raises(ValueError, match="no individual 'ind3'"):
        load_dlc(path, individual="ind3")


@pytest.mark.parametrize("suffix", [".h5", ".csv"])
def test_missing_bodypart_lists_available(tmp_path, suffix):
    n = 5
    path = write_dlc(tmp_path / f"m{suffix}", {"thorax": (np.ones((n, 2)), np.ones(n)),
                                               "abdomen": (np.ones((n, 2)), np.ones(n))})
    with pytest.raises(ValueError, match=rf"m{suffix}.*no bodypart 'head'.*thorax, abdomen"):
        load_dlc(path, bodypart="head")


def test_malformed_headers_name_the_file(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("frame,x,y\n0,1,2\n1,2,3\n")
    with pytest.raises(ValueError, match=r"bad\.csv.*malformed DeepLabCut header"):
        load_dlc(bad)
    bad2 = tmp_path / "bad2.csv"
    bad2.write_text("scorer,s,s,s\nbodyparts,head,head,head\nframe,x,y,z\n0,1,2,3\n")
    with pytest.raises(ValueError, match=r"bad2\.csv.*malformed DeepLabCut header"):
        load_dlc(bad2)
    bad3 = tmp_path / "bad3.csv"
    bad3.write_text("scorer,s,s,s\nbodyparts,head,head,head\ncoords,x,y,z\n0,1,2,3\n")
    with pytest.raises(ValueError, match=r"bad3\.csv.*coords"):
        load_dlc(bad3)
    h5 = tmp_path / "bad.h5"
    pd.DataFrame(np.ones((3, 2)), columns=["a", "b"]).to_hdf(h5, key="df_with_missing")
    with pytest.raises(ValueError, match=r"bad\.h5.*malformed"):
        load_dlc(h5)
    with pytest.raises(ValueError, match=r"\.txt.*expected \.h5 or \.csv"):
        (tmp_path / "x.txt").write_text("")
        load_dlc(tmp_path / "x.txt")
    with pytest.raises(FileNotFoundError, match="nope.h5"):
        load_dlc(tmp_path / "nope.h5")


def test_all_nan_and_too_short_name_the_file(tmp_path):
    n = 20
    low = write_dlc(tmp_path / "low.csv", {"head": (np.ones((n, 2)), np.full(n, 0.1))})
    with pytest.raises(ValueError, match=r"low\.csv.*NaN in every frame"):
        load_dlc(low, fps=100)
    short = write_dlc(tmp_path / "short.h5", {"head": (random_walk(n, 0), np.ones(n))})
    tr = load_dlc(short, fps=100)
    with pytest.raises(ValueError, match=r"short\.h5.*too short for one window: 20 frames < window 40"):
        tr.metrics(window=40)


# ----------------------------------------------------------------------------- metrics


def test_straight_line_tortuosity_one_and_dimension_one():
    t = np.linspace(0, 1, 500)
    line = np.column_stack([3 * t, -2 * t])
    tort = tortuosity(line, window=40)
    assert tort.shape == (500 - 40 + 1,)
    np.testing.assert_allclose(tort, 1.0, rtol=1e-12)
    dim, r2 = box_dimension(line)
    assert abs(dim - 1) < 0.05 and r2 > 0.99


def test_tortuosity_of_circular_arcs_is_arc_over_chord():
    delta, w = 0.05, 40  # rad per frame, frames per window
    phi = delta * np.arange(300)
    xy = 7.0 * np.column_stack([np.cos(phi), np.sin(phi)])
    expected = (w - 1) * np.sin(delta / 2) / np.sin((w - 1) * delta / 2)
    np.testing.assert_allclose(tortuosity(xy, window=w), expected, rtol=1e-10)


def test_tortuosity_nan_rules():
    xy = np.column_stack([np.arange(100.0), np.zeros(100)])
    xy[50] = np.nan
    tort = tortuosity(xy, window=10)
    assert np.isnan(tort[41:51]).all()  # every window containing frame 50
    assert np.isfinite(tort[:41]).all() and np.isfinite(tort[51:]).all()
    still = np.ones((30, 2))
    assert np.isnan(tortuosity(still, window=10)).all()  # no displacement
    back = np.concatenate([np.arange(10.0), np.arange(10.0)[::-1][1:]])  # out and back
    loop = np.column_stack([back, np.zeros_like(back)])
    assert np.isnan(tortuosity(loop, window=len(loop))[0])
    zig = np.column_stack([np.arange(12.0), np.tile([0.0, 1.0], 6)])
    assert np.isnan(tortuosity(zig, window=12, min_displacement=100.0)).all()
    np.testing.assert_allclose(tortuosity(zig, window=12)[0], 11 * np.sqrt(2) / np.hypot(11, 1))


def test_filled_square_has_dimension_two():
    d = 1 / 400  # raster line spacing, far below the smallest box
    ys = np.arange(0, 1 + d / 2, d)
    xs = np.where(np.arange(ys.size) % 2 == 0, 0.0, 1.0)
    path = np.column_stack([np.column_stack([xs, 1 - xs]).ravel(), np.repeat(ys, 2)])
    dim, r2 = box_dimension(path, sizes=np.geomspace(1 / 4, 4 * d, 8))
    assert abs(dim - 2) < 0.05 and r2 > 0.99


def test_sierpinski_and_koch_dimensions():
    dim, _ = box_dimension(sierpinski_arrowhead(8), sizes=np.geomspace(2.0**-1, 2.0**-7, 10))
    assert abs(dim - np.log(3) / np.log(2)) < 0.05
    # boxes from 1/9 of the extent down to the level-7 segment length
    dim, _ = box_dimension(koch(7), sizes=np.geomspace(3.0**-2, 3.0**-7, 10))
    assert abs(dim - np.log(4) / np.log(3)) < 0.05


def test_box_dimension_is_scale_invariant_and_validates():
    xy = random_walk(300, 1)
    dim, _ = box_dimension(xy)
    assert box_dimension(xy * 25.4)[0] == pytest.approx(dim, abs=1e-9)
    with pytest.raises(ValueError, match="three distinct"):
        box_dimension(xy, sizes=[1.0, 2.0])


def test_circular_motion_rms_velocity_and_acceleration():
    fps, radius, omega = 100.0, 50.0, 2 * np.pi * 1.5
    t = np.arange(1000) / fps
    xy = radius * np.column_stack([np.cos(omega * t), np.sin(omega * t)])
    wh = omega / fps
    # central differences: |v| = wR sinc(wh), |a| = w^2 R sinc(wh)^2 inside, 2nd-order ends
    v_err = rms_velocity(xy, fps) / (omega * radius) - 1
    a_err = rms_acceleration(xy, fps) / (omega**2 * radius) - 1
    assert -(wh**2) / 6 * 1.01 < v_err < 0
    assert -(wh**2) / 3 * 1.01 < a_err < 0
    assert abs(v_err) < 2e-3 and abs(a_err) < 3e-3


def test_rms_skips_missing_frames():
    xy = np.column_stack([np.arange(50.0) * 2, np.zeros(50)])  # 2 units/frame
    xy[[10, 30]] = np.nan
    assert rms_velocity(xy, 10.0) == pytest.approx(20.0)
    assert rms_acceleration(xy, 10.0) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("beta", [1.0, 2.0])
def test_power_law_noise_spectral_slope(beta):
    rng = np.random.default_rng(int(beta * 10))
    n = 2**14
    xy = np.column_stack([power_law_noise(n, beta, rng), power_law_noise(n, beta, rng)])
    assert spectrum(xy, 100.0, window=256).slope == pytest.approx(-beta, abs=0.05)
    res = spectrum(xy, 100.0)  # the paper's 40-frame window
    assert res.slope == pytest.approx(-beta, abs=0.1)
    assert res.window == 40 and res.overlap == 20 and res.detrend == "linear"
    assert res.freq[1] == pytest.approx(2.5) and res.band == (2.5, 50.0)


def test_white_noise_spectrum_integrates_to_variance():
    rng = np.random.default_rng(7)
    sigma, fps = 3.0, 100.0
    res = spectrum(rng.normal(0, sigma, (20000, 2)), fps, window=64)
    assert abs(res.slope) < 0.1
    total = np.sum(res.power) * (res.freq[1] - res.freq[0])  # both axes
    assert total == pytest.approx(2 * sigma**2 * (1 - 1 / 64), rel=0.05)  # minus the detrend


def test_duration_and_metrics():
    xy = random_walk(300, 4)
    xy[:5] = np.nan
    xy[-10:] = np.nan
    xy[100] = np.nan
    assert duration(xy, 100.0) == pytest.approx(285 / 100)
    m = metrics(xy, 100.0)
    assert set(m) >= {"rms_velocity", "rms_acceleration", "tortuosity", "box_dimension",
                      "spectral_slope", "spectral_intercept", "duration"}
    assert m["duration"] == pytest.approx(2.85) and m["n_missing"] == 16
    assert 1 <= m["box_dimension"] <= 2
    # the per-track tortuosity: mean and median over the 40-frame windows with no missing frame,
    # counted here by brute force (56 windows in frames 5-99, 150 in frames 101-289)
    windows = [xy[i:i + 40] for i in range(len(xy) - 39) if np.isfinite(xy[i:i + 40]).all()]
    per = [np.hypot(*np.diff(w, axis=0).T).sum() / np.hypot(*(w[-1] - w[0])) for w in windows]
    assert len(windows) == 56 + 150
    assert m["tortuosity"] == pytest.approx(np.mean(per), rel=1e-12)
    assert m["tortuosity_median"] == pytest.approx(np.median(per), rel=1e-12)


def test_metric_input_errors():
    with pytest.raises(ValueError, match="all-NaN"):
        metrics(np.full((100, 2), np.nan), 100.0)
    with pytest.raises(ValueError, match="too short for one window: 39 frames < window 40"):
        tortuosity(random_walk(39, 0))
    with pytest.raises(ValueError, match="too short for one window"):
        spectrum(random_walk(39, 0), 100.0)
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        rms_velocity(np.zeros((10, 3)), 100.0)
    with pytest.raises(ValueError, match="fps"):
        rms_velocity(np.zeros((10, 2)), 0.0)


# ----------------------------------------------------------------------------- CLI


@pytest.fixture
def only(monkeypatch):
    def _only(name):
        monkeypatch.setattr(cli, "COMMANDS", [f"moth.commands.{name}"])
    return _only


def test_commands_registered():
    for name in ("tracks", "incidence", "stiffness", "blind", "unblind", "synthetic"):
        assert f"moth.commands.{name}" in cli.COMMANDS


def test_cli_tracks_two_subfolders(tmp_path, only, capsys):
    from scipy.stats import mannwhitneyu

    only("tracks")
    src = tmp_path / "tracks"
    for g, seeds in (("sham", (1, 2, 3)), ("restricted", (4, 5, 6))):
        (src / g).mkdir(parents=True)
        for s in seeds:
            n = 120 + 20 * s
            suffix = ".h5" if s % 2 else ".csv"
            write_dlc(src / g / f"m{s}{suffix}", {"head": (random_walk(n, s), np.ones(n))})
    write_dlc(src / "sham" / "m1.csv", {"head": (np.zeros((9, 2)), np.ones(9))})  # .h5 wins
    out = tmp_path / "out"
    assert cli.main(["tracks", str(src), "--out", str(out), "--scale", "0.1", "--fps", "100"]) == 0
    table = pd.read_csv(out / "metrics.csv")
    assert len(table) == 6 and sorted(set(table["treatment"])) == ["restricted", "sham"]
    row = table[table["file"].str.endswith("m2.csv")].iloc[0]
    assert row["duration [s]"] == pytest.approx(160 / 100)
    tests = pd.read_csv(out / "tests.csv")
    for r in tests.itertuples():
        a = table.loc[table["treatment"] == "restricted", r.metric]
        b = table.loc[table["treatment"] == "sham", r.metric]
        assert r.p == pytest.approx(mannwhitneyu(a, b, method="exact").pvalue)
    assert (out / "tracks.png").stat().st_size > 0 and (out / "metrics.png").stat().st_size > 0
    assert [p.name for p in out.glob(".*")] == [".moth-outputs.json"]  # no temporary files left
    assert "exact Wilcoxon" in capsys.readouterr().out


def test_cli_tracks_manifest_and_errors(tmp_path, only, capsys):
    only("tracks")
    for i in range(4):
        write_dlc(tmp_path / f"t{i}.csv", {"head": (random_walk(80, i), np.ones(80))})
    man = tmp_path / "manifest.csv"
    man.write_text("file,treatment\n" + "".join(f"t{i}.csv,{'ab'[i % 2]}\n" for i in range(4)))
    out = tmp_path / "out"
    assert cli.main(["tracks", str(man), "--out", str(out), "--fps", "100"]) == 0
    assert len(pd.read_csv(out / "tests.csv")) == 7
    assert cli.main(["tracks", str(man), "--out", str(out), "--fps", "100", "--bodypart", "tail"]) == 2
    err = capsys.readouterr().err
    assert "all 4 tracks: no bodypart 'tail'; available: head" in err  # said once, not per file
    assert err.count("no bodypart") == 1
    assert cli.main(["tracks", str(man), "--out", str(out), "--fps", "100", "--window", "100"]) == 2
    assert "too short for one window" in capsys.readouterr().err


def _two_groups(src, sizes=(("sham", 1.0), ("restricted", 6.0)), n=3, frames=120):
    """Two groups of random walks with different step sizes (so different extents)."""
    for g, step in sizes:
        (src / g).mkdir(parents=True)
        for i in range(n):
            write_dlc(src / g / f"{g}{i}.csv",
                      {"head": (random_walk(frames, 10 * i + len(g), step), np.ones(frames))})
    return src


def test_a_problem_every_track_shares_is_said_once(tmp_path, only, capsys):
    only("tracks")
    src = _two_groups(tmp_path / "tracks")
    assert cli.main(["tracks", str(src), "--out", str(tmp_path / "out")]) == 2  # no --fps
    err = capsys.readouterr().err
    assert err.count("no frame rate") == 1 and "all 6 tracks: no frame rate" in err, err
    assert err.count("\n") == 1 and "sham0.csv" not in err


def test_a_problem_some_tracks_share_is_said_once_and_skipped_csv_lists_each(
        tmp_path, only, capsys):
    only("tracks")
    src = _two_groups(tmp_path / "tracks")
    for i in range(3):  # three tracks too short for the 40-frame window, one problem
        write_dlc(src / "sham" / f"short{i}.csv", {"head": (random_walk(30, i), np.ones(30))})
    out = tmp_path / "out"
    assert cli.main(["tracks", str(src), "--out", str(out), "--fps", "100"]) == 0
    printed = capsys.readouterr().out
    lines = [ln for ln in printed.splitlines() if "skipped" in ln and "too short" in ln]
    assert len(lines) == 1, printed
    assert "3 tracks (short0.csv, short1.csv, short2.csv): track too short" in lines[0]
    skipped = pd.read_csv(out / "skipped.csv")
    assert sorted(pd.Series(skipped["file"]).map(lambda f: f.rsplit("/", 1)[1])) == [
        "short0.csv", "short1.csv", "short2.csv"]
    assert list(skipped.columns) == ["file", "treatment", "reason"]


def test_skipped_csv_is_written_when_nothing_is_skipped(tmp_path, only):
    only("tracks")
    src = _two_groups(tmp_path / "tracks")
    out = tmp_path / "out"
    assert cli.main(["tracks", str(src), "--out", str(out), "--fps", "100"]) == 0
    assert (out / "skipped.csv").read_text().strip() == "file,treatment,reason"
    assert pd.read_csv(out / "skipped.csv").empty


def test_both_groups_are_drawn_on_one_axis_range(tmp_path):
    from moth.experiment.compare import compare_tracks, figures

    src = _two_groups(tmp_path / "tracks")  # restricted spreads six times as far as sham
    res = compare_tracks(src, fps=100)
    fig, _ = figures(res)
    axes = [ax for ax in fig.axes if ax.get_title()]
    assert len(axes) == 2
    (x0, y0), (x1, y1) = ((ax.get_xlim(), ax.get_ylim()) for ax in axes)
    assert x0 == pytest.approx(x1) and y0 == pytest.approx(y1)
    assert y0[0] > y0[1]  # image coordinates: y grows downwards
    every = np.vstack([tr.xy for tr, _ in res.tracks])
    assert min(x0) <= every[:, 0].min() and every[:, 0].max() <= max(x0)
    assert min(y0) <= every[:, 1].min() and every[:, 1].max() <= max(y0)
    sham = np.vstack([tr.xy for tr, g in res.tracks if g == "sham"])
    assert np.ptp(sham[:, 0]) < 0.5 * (max(x0) - min(x0))  # sham's own range would be narrower


def test_cli_synthetic_writes_tracks_moth_tracks_reads(tmp_path, only, capsys):
    only("synthetic")
    out = tmp_path / "example"
    assert cli.main(["synthetic", "--out", str(out), "--per-group", "3", "--frames", "120"]) == 0
    assert "6 DeepLabCut tracks" in capsys.readouterr().out
    files = sorted(p.relative_to(out).as_posix() for p in (out / "tracks").rglob("*.csv"))
    assert files == [f"tracks/{g}/{g}-0{i}.csv" for g in ("restricted", "sham") for i in (1, 2, 3)]
    tr = load_dlc(out / "tracks" / "sham" / "sham-01.csv", fps=100)
    assert tr.xy.shape == (120, 2) and np.isfinite(tr.xy).all()
    assert (out / "lever" / "trials.csv").is_file()
    only("tracks")
    assert cli.main(["tracks", str(out / "tracks"), "--fps", "100", "--out",
                     str(tmp_path / "out")]) == 0
    table = pd.read_csv(tmp_path / "out" / "metrics.csv")
    med = table.groupby("treatment")["rms_velocity [px/s]"].median()
    assert med["restricted"] > 1.5 * med["sham"]  # 4 px against 2 px steps per frame
    only("synthetic")
    assert cli.main(["synthetic", "--out", str(out)]) == 2  # never over files
    assert "is not empty" in capsys.readouterr().err


def test_cli_synthetic_lever_trials_give_their_kappa(tmp_path, only, capsys):
    only("synthetic")
    out = tmp_path / "example"
    assert cli.main(["synthetic", "--out", str(out), "--kappa", "30000", "--per-group", "1"]) == 0
    from moth.experiment.stiffness import analyse_directory

    _, fit = analyse_directory(out / "lever")
    assert fit.ci[0] < 30000 < fit.ci[1] and fit.kappa == pytest.approx(30000, rel=0.02)
