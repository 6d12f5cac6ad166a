"""Videos and Rerun recordings land whole or not at all, and check their input up front."""

from __future__ import annotations

import dataclasses
import gc

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from experiments.episodes import make_policy, run_episode

NOISY = {"randomize": {"depth_noise": (0.01, 0.02)}, "max_episode_steps": 4}
"""A short episode whose depth camera is noisy."""


def _episode(env_id: str = "UavRestrictedArea-v1", case: str = "1.2", **kwargs: object):
    env = gym.make(env_id, case=case, **kwargs)
    try:
        return run_episode(env, make_policy("baseline", env, seed=0), 0, case)
    finally:
        env.close()


@pytest.fixture(scope="module")
def short():
    """A 3-step episode of case 1.2."""
    return _episode(max_episode_steps=3)


def test_a_noisy_episode_is_logged_to_rerun(tmp_path):
    """capture() needs no rng of the caller's: the noisy episode logs, and flies as evaluated."""
    pytest.importorskip("rerun")
    from experiments.rerun_log import log_episodes

    result = _episode(**NOISY)
    path = tmp_path / "noisy.rrd"
    assert log_episodes(path, [(result, "1.2")], "UavRestrictedArea-v1", "baseline",
                        env_kwargs=NOISY) == path  # fmt: skip
    assert path.stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["noisy.rrd"]


def test_a_failed_rerun_log_leaves_no_file(tmp_path, short):
    pytest.importorskip("rerun")
    from experiments.rerun_log import log_episodes

    result = short
    wrong = dataclasses.replace(result, path=result.path + 1.0)  # not the path it flies
    path = tmp_path / "run.rrd"
    with pytest.raises(RuntimeError, match="flew differently when logged"):
        log_episodes(path, [(result, "1.2"), (wrong, "1.2")], "UavRestrictedArea-v1",
                     "baseline", env_kwargs={"max_episode_steps": 3})  # fmt: skip
    assert list(tmp_path.iterdir()) == []
    path.write_bytes(b"an older recording")
    with pytest.raises(RuntimeError, match="flew differently when logged"):
        log_episodes(path, [(wrong, "1.2")], "UavRestrictedArea-v1", "baseline",
                     env_kwargs={"max_episode_steps": 3})  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]
    assert path.read_bytes() == b"an older recording"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"size": (95, 64)}, r"size must be two even ints \(width, height\) in \[16, 4096\], got "
                             r"\(95, 64\)"),
        ({"size": (96, 63)}, r"got \(96, 63\)"),
        ({"size": (8, 8)}, r"got \(8, 8\)"),
        ({"size": (4098, 64)}, r"got \(4098, 64\)"),
        ({"size": (96.0, 64)}, r"got \(96.0, 64\)"),
        ({"size": 96}, "got 96"),
        ({"size": (96, 64, 3)}, r"got \(96, 64, 3\)"),
        ({"view": "side"}, r"view must be one of \['chase', 'overview', 'top'\], got 'side'"),
    ],
)  # fmt: skip
def test_record_video_checks_its_size_and_view_before_flying(tmp_path, monkeypatch, short,
                                                              kwargs, message):  # fmt: skip
    from experiments import video

    def no_flight(*args: object, **kw: object) -> None:
        raise AssertionError("flew before checking its input")

    monkeypatch.setattr(video.gym, "make", no_flight)
    with pytest.raises(ValueError, match=message):
        video.record_video(short, "UavRestrictedArea-v1", "baseline", tmp_path / "v.mp4",
                           case="1.2", **kwargs)  # type: ignore[arg-type]  # fmt: skip
    assert list(tmp_path.iterdir()) == []


def test_a_failed_video_leaves_no_file_and_a_good_one_is_whole(tmp_path, monkeypatch, short):
    iio = pytest.importorskip("imageio.v3")
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2

    from experiments import video

    kwargs = {"max_episode_steps": 3}
    result = short
    path = tmp_path / "v.mp4"
    assert video.record_video(result, "UavRestrictedArea-v1", "baseline", path, case="1.2",
                              size=(64, 48), env_kwargs=kwargs) == path  # fmt: skip
    assert iio.imread(path, plugin="FFMPEG").shape == (4, 48, 64, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]

    real = imageio.v2.get_writer

    def failing_writer(uri: object, **kw: object) -> object:
        writer = real(uri, **kw)
        frames = [0]

        def append(frame: np.ndarray) -> None:
            frames[0] += 1
            if frames[0] == 2:
                raise OSError("[Errno 32] Broken pipe")
            type(writer).append_data(writer, frame)

        writer.append_data = append  # type: ignore[method-assign]
        return writer

    monkeypatch.setattr(imageio.v2, "get_writer", failing_writer)
    other = tmp_path / "w.mp4"
    with pytest.raises(OSError, match="Broken pipe") as failure:
        video.record_video(result, "UavRestrictedArea-v1", "baseline", other, case="1.2",
                           size=(64, 48), env_kwargs=kwargs)  # fmt: skip
    del failure  # its traceback holds the writer: once collected, an open one writes its file
    gc.collect()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]
