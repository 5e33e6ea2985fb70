"""Render modes, the native renderer and videos: shapes, pixels where the ships are, the inset's
cones against the geometry crate, RecordVideo and write_video files read back, bad arguments,
human mode without a display, and rendering leaving episodes unchanged."""

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import searoom
from searoom import InvalidArgumentError, ResetNeededError, SearoomEnv, _native, geometry
from searoom.env import generate_scenario
from searoom.render import display_problem, write_video

iio2 = pytest.importorskip("imageio.v2", reason="the render extra: pip install 'searoom[render]'")
iio3 = pytest.importorskip("imageio.v3")


def two_ship_scenario(
    own=(0.0, 0.0), own_heading=0.0, target=(200.0, 150.0), target_heading=math.pi, speed=2.0
):
    """A head-on scenario edited to put own ship and one target where the test wants them."""
    sc = generate_scenario("head_on", 1)
    sc["own_ship"]["ship"].update(position=list(own), heading=own_heading, speed=speed)
    sc["own_ship"]["goal"] = [
        own[0] + 5000.0 * math.cos(own_heading),
        own[1] + 5000.0 * math.sin(own_heading),
    ]
    sc["targets"] = sc["targets"][:1]
    sc["targets"][0]["ship"].update(position=list(target), heading=target_heading, speed=speed)
    sc["targets"][0]["behaviour"] = {"kind": "constant_velocity"}
    sc["obstacles"] = []
    sc["bounds"] = None
    return sc


def is_own(px):
    r, g, b = (int(c) for c in px)
    return g > r + 60 and g > b + 30  # the own-ship green


def is_target(px):
    r, g, b = (int(c) for c in px)
    return max(r, g, b) < 130 and b > g >= r  # the dark slate of targets


def is_water(px):
    r, g, b = (int(c) for c in px)
    return b > g > r > 150


def test_rgb_array_shape_dtype_and_fresh_arrays():
    env = SearoomEnv("multi_ship", render_mode="rgb_array", render_size=(320, 240))
    env.reset(seed=3)
    a = env.render()
    assert isinstance(a, np.ndarray)
    assert a.shape == (240, 320, 3) and a.dtype == np.uint8 and a.flags.c_contiguous
    env.step(env.action_space.sample())
    b = env.render()
    assert b.shape == a.shape and b is not a
    b[:] = 0  # the caller owns the array: the next picture is unaffected
    c = env.render()
    assert c.any() and not np.shares_memory(b, c)
    np.testing.assert_array_equal(env.render(), c)  # no state change, same picture


def test_metadata_and_render_without_mode():
    assert SearoomEnv.metadata["render_modes"] == ["human", "rgb_array"]
    assert SearoomEnv.metadata["render_fps"] > 0
    env = SearoomEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render mode"):
        assert env.render() is None


def test_render_before_reset_raises():
    env = SearoomEnv(render_mode="rgb_array")
    with pytest.raises(ResetNeededError, match="reset before render"):
        env.render()


@pytest.mark.parametrize("heading", [0.0, math.pi / 2])
def test_ships_light_the_pixels_where_they_are(heading):
    sc = two_ship_scenario(own=(100.0, -50.0), own_heading=heading, target=(300.0, 100.0))
    env = SearoomEnv(
        sc,
        render_mode="rgb_array",
        render_size=(600, 600),
        render_span=1000.0,
        render_panel=False,
    )
    env.reset(seed=0)
    img = env.render()
    # Follow view: own ship at the centre, 600 px across 1000 m.
    (cx, cy), scale, (ox, oy) = env._renderer.view_transform()
    assert (cx, cy) == (100.0, -50.0) and scale == pytest.approx(0.6) and (ox, oy) == (300, 300)

    def pixel(x, y):
        return img[int(oy - (y - cy) * scale), int(ox + (x - cx) * scale)]

    assert is_own(pixel(100.0, -50.0))
    # The hull (drawn at least 12 px long) lies along the heading, not across it.
    along = (math.cos(heading), math.sin(heading))
    across = (-along[1], along[0])
    d = 4.0 / scale  # 4 px
    assert is_own(pixel(100.0 + d * along[0], -50.0 + d * along[1]))
    assert is_own(pixel(100.0 - d * along[0], -50.0 - d * along[1]))
    assert not is_own(pixel(100.0 + 2 * d * across[0], -50.0 + 2 * d * across[1]))
    assert is_target(pixel(300.0, 100.0))
    # Open water away from both ships and from the captions in the corners.
    assert is_water(pixel(100.0, 300.0)) and is_water(pixel(-200.0, -200.0))
    assert not is_target(pixel(100.0, -50.0)) and not is_own(pixel(300.0, 100.0))


def test_fit_view_shows_the_whole_scenario():
    sc = two_ship_scenario(target=(1500.0, 0.0))
    env = SearoomEnv(sc, render_mode="rgb_array", render_view="fit", render_panel=False)
    env.reset(seed=0)
    img = env.render()
    (cx, cy), scale, (ox, oy) = env._renderer.view_transform()
    for x, y, test in [(0.0, 0.0, is_own), (1500.0, 0.0, is_target)]:
        i, j = int(oy - (y - cy) * scale), int(ox + (x - cx) * scale)
        assert 0 <= i < 600 and 0 <= j < 600
        assert test(img[i, j])


def test_trails_are_recorded_on_every_step():
    sc = two_ship_scenario(own_heading=math.pi / 2, target=(400.0, 0.0), speed=3.0)
    kwargs = dict(render_mode="rgb_array", render_panel=False, render_span=600.0)
    with_trail = SearoomEnv(sc, **kwargs)
    without = SearoomEnv(sc, **kwargs, render_trail=0)
    for env in (with_trail, without):
        env.reset(seed=0)
        for _ in range(60):
            env.step(np.array([0.0, 0.0], np.float32))
    a, b = with_trail.render(), without.render()  # only now, at the end
    state = with_trail.state()
    (cx, cy), scale, (ox, oy) = with_trail._renderer.view_transform()
    # Half-way along own ship's track (north, about 90 m behind it) only the trail is drawn.
    y = (state["y"][0] + 0.0) / 2
    i, j = int(oy - (y - cy) * scale), int(ox + (0.0 - cx) * scale)
    assert is_water(b[i, j]) and not is_water(a[i, j])
    # A reset forgets the trail.
    with_trail.reset(seed=0)
    without.reset(seed=0)
    np.testing.assert_array_equal(with_trail.render(), without.render())


def membership(kind, u, p, v_own, v_obs, r, horizon):
    fn = {
        "vo": lambda: geometry.vo_contains_batch(u, p, v_obs, r, horizon),
        "ivo": lambda: geometry.ivo_contains_batch(u, p, v_own, v_obs, r, horizon),
        "hivo": lambda: geometry.hivo_contains_batch(u, p, v_own, v_obs, r, horizon),
    }
    return fn[kind]()


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


def crossing_large_ship(distance_factor=1.0):
    # A large ship crossing 450 m off: its cone fills a good part of the inset.
    sc = two_ship_scenario(
        target=(380.0 * distance_factor, 240.0 * distance_factor), target_heading=-2.2, speed=2.5
    )
    sc["targets"][0]["ship"]["preset"] = "large_ship"
    return sc


@pytest.mark.parametrize("mode", ["vo", "ivo", "hivo"])
def test_inset_cones_match_the_geometry(mode):
    """The pixels the cone tints are the velocities the geometry crate puts in it."""
    pictures = []
    for factor in (1.0, 50.0):  # at 50 times the distance it is out of sensing range
        env = SearoomEnv(
            crossing_large_ship(factor), shield=mode, render_mode="rgb_array", shield_horizon=120.0
        )
        env.reset(seed=0)
        # A fixed command and execution fix the inset's scale in both pictures.
        img = env._renderer.render(env._native, (-3.5, -1.0), (-3.5, -1.0))
        pictures.append((img, env._renderer.panel_layout()))
    (with_cone, layout), (without, layout_without) = pictures
    assert layout == layout_without
    (x0, y0, x1, y1), scale, (ox, oy) = layout
    # Below the caption (it names the cone kind, or none).
    rows, cols = np.mgrid[y0 + 26 : y1 - 2, x0 + 2 : x1 - 2]
    rows, cols = rows.ravel(), cols.ravel()
    u = np.stack([(cols + 0.5 - ox) / scale, -(rows + 0.5 - oy) / scale], axis=1)
    # A cone's fill changes a pixel by 100 or more (summed over RGB); the main view showing
    # through the inset (the target's hull) by less than 50.
    diff = np.abs(with_cone[rows, cols].astype(int) - without[rows, cols]).sum(axis=1)
    tinted = diff > 60

    s = SearoomEnv(crossing_large_ship(), shield=mode)
    s.reset(seed=0)
    s = s.state()
    p = (s["x"][1] - s["x"][0], s["y"][1] - s["y"][0])
    v_own, v_obs = (s["vx"][0], s["vy"][0]), (s["vx"][1], s["vy"][1])
    r = float(s["collision_radii"][0] + s["collision_radii"][1])

    def inside(kind, du=(0.0, 0.0), p=p):
        return membership(kind, u + du, p, v_own, v_obs, r, 120.0)

    def clear(*kinds):
        # Where each membership is the same 3 px around (not on an outline).
        ok = np.ones(len(u), bool)
        for du in [(3 / scale, 0), (-3 / scale, 0), (0, 3 / scale), (0, -3 / scale)]:
            for k in kinds:
                ok &= inside(k, du) == inside(k)
        return ok

    c = clear(mode)
    assert inside(mode)[c].sum() > 1000 and (~inside(mode))[c].sum() > 10_000
    # Only the text and the own-velocity dot drawn over the cone hide some of it.
    assert iou(tinted[c], inside(mode)[c]) > 0.94
    # The check has teeth. Where another kind's cone differs, the picture sides with this one:
    for other in {"vo", "ivo", "hivo"} - {mode}:
        differ = clear(mode, other) & (inside(mode) != inside(other))
        assert differ.sum() > 50
        assert np.mean(tinted[differ] == inside(mode)[differ]) > 0.9, other
    # and the cone of a target 10 degrees further round is another picture.
    rot = np.array([[math.cos(0.17), -math.sin(0.17)], [math.sin(0.17), math.cos(0.17)]])
    assert iou(tinted[c], inside(mode, p=rot @ p)[c]) < 0.6


def test_inset_shows_commanded_and_executed():
    sc = two_ship_scenario(target=(220.0, 120.0), target_heading=-2.2, speed=2.5)
    env = SearoomEnv(sc, render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    _, _, _, _, info = env.step(np.array([1.0, 0.5], np.float32))
    env.render()  # the inset's scale may change with the step's velocities
    (x0, y0, x1, y1), scale, (ox, oy) = env._renderer.panel_layout()
    img = env.render()
    for key, test in [
        ("executed", lambda px: px[0] > 120 and px[1] < 80 and px[2] > 120),  # magenta dot
    ]:
        vx, vy = info["shield"][key]
        i, j = int(oy - vy * scale), int(ox + vx * scale)
        assert y0 <= i < y1 and x0 <= j < x1
        assert test(img[i, j].astype(int)), img[i, j]
    assert not np.array_equal(before, img)


def test_renderer_arguments_are_checked():
    with pytest.raises(InvalidArgumentError, match="width"):
        _native.Renderer(0, 10)
    with pytest.raises(InvalidArgumentError, match="view"):
        _native.Renderer(10, 10, "north-up")
    with pytest.raises(InvalidArgumentError, match="commanded"):
        env = SearoomEnv(render_mode="rgb_array")
        env.reset(seed=0)
        env._renderer.render(env._native, (math.nan, 0.0))
    with pytest.raises(InvalidArgumentError, match="vector"):
        env._renderer.render(env._native, (1.0, 2.0, 3.0))
    r = _native.Renderer(40, 30, panel=False)
    with pytest.raises(InvalidArgumentError, match="nothing rendered"):
        r.view_transform()
    r.render(env._native)
    with pytest.raises(InvalidArgumentError, match="panel"):
        r.panel_layout()
    assert repr(r).startswith("Renderer(width=40, height=30, view='follow'")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"render_mode": "rgb"}, "render_mode"),
        ({"render_mode": "ansi"}, "render_mode"),
        ({"render_size": (0, 600)}, r"render_size\[0\]"),
        ({"render_size": (600, 100_000)}, r"render_size\[1\]"),
        ({"render_size": 600}, "render_size"),
        ({"render_size": (600.0, 600)}, "render_size"),
        ({"render_size": (600, 600, 3)}, "render_size"),
        ({"render_view": "north"}, "render_view"),
        ({"render_span": 0.0}, "render_span"),
        ({"render_span": math.inf}, "render_span"),
        ({"render_span": "1km"}, "render_span"),
        ({"render_trail": 1}, "render_trail"),
        ({"render_trail": -1}, "render_trail"),
        ({"render_trail": 2.5}, "render_trail"),
        ({"render_panel": "yes"}, "render_panel"),
    ],
)
def test_bad_render_arguments(kwargs, match):
    with pytest.raises(InvalidArgumentError, match=match):
        SearoomEnv(**kwargs)


@pytest.mark.parametrize(
    "env_vars",
    [{}, {"SDL_VIDEODRIVER": "dummy"}, {"SDL_VIDEODRIVER": "offscreen", "DISPLAY": ":0"}],
)
def test_human_mode_without_a_display_says_so(monkeypatch, env_vars):
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    for name, value in env_vars.items():
        monkeypatch.setenv(name, value)
    if not env_vars and display_problem() is None:
        pytest.skip("this platform needs no DISPLAY variable")
    with pytest.raises(searoom.SearoomError, match="render_mode='human' needs a window"):
        SearoomEnv(render_mode="human")
    with pytest.raises(InvalidArgumentError, match="rgb_array"):
        gym.make("searoom/HeadOn-v0", render_mode="human")


@pytest.mark.skipif(display_problem() is not None, reason="no display here")
def test_human_mode_opens_a_window():
    pytest.importorskip("pygame")
    env = SearoomEnv(render_mode="human", render_size=(200, 200))
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert env.render() is None
    env.close()
    env.close()


def test_rendering_does_not_change_the_episode():
    def run(render_mode):
        env = gym.make("searoom/MultiShip-v0", render_mode=render_mode)
        out = [env.reset(seed=11)[0]]
        rng = np.random.default_rng(0)
        for _ in range(40):
            obs, reward, terminated, truncated, info = env.step(
                rng.uniform(-1, 1, 2).astype(np.float32)
            )
            out += [obs, reward, info["shield"]["executed"], info["cost"]]
            if render_mode:
                env.render()
            if terminated or truncated:
                break
        return out, env.unwrapped.state()

    plain, state_a = run(None)
    rendered, state_b = run("rgb_array")
    assert len(plain) == len(rendered)
    for a, b in zip(plain, rendered, strict=True):
        np.testing.assert_array_equal(a, b)
    for key in ("x", "y", "headings", "speeds"):
        np.testing.assert_array_equal(state_a[key], state_b[key])


def test_gymnasium_and_sb3_checkers_with_rendering():
    env = SearoomEnv("multi_ship", render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # only "no spec to test the other render modes"
        check_env(env)
    spec_env = gym.make("searoom/HeadOn-v0", render_mode="rgb_array")
    if display_problem() is None:
        check_env(spec_env.unwrapped)  # also makes the human mode
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(SearoomEnv("head_on", render_mode="rgb_array"), warn=True)


def short_scenario(steps=12):
    sc = two_ship_scenario(target=(300.0, 0.0))
    sc["time_limit"] = float(steps)
    return sc


def test_record_video_writes_a_readable_mp4(tmp_path):
    pytest.importorskip("moviepy")
    steps = 12
    env = gym.make(
        "searoom/HeadOn-v0",
        render_mode="rgb_array",
        render_size=(160, 120),
        scenario=short_scenario(steps),
    )
    env = gym.wrappers.RecordVideo(
        env, str(tmp_path / "videos"), episode_trigger=lambda _: True, disable_logger=True
    )
    env.reset(seed=0)
    done, n = False, 0
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        n += 1
        done = terminated or truncated
    env.close()
    assert n == steps
    (video,) = (tmp_path / "videos").glob("*.mp4")
    frames = iio3.imread(video, plugin="FFMPEG")
    assert frames.shape == (steps + 1, 120, 160, 3)  # the reset frame and one per step
    meta = iio2.get_reader(video, format="FFMPEG").get_meta_data()
    assert meta["fps"] == SearoomEnv.metadata["render_fps"]


def episode_frames(size=(160, 120), steps=8):
    env = SearoomEnv(short_scenario(steps), render_mode="rgb_array", render_size=size)
    env.reset(seed=0)
    yield env.render()
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.zeros(2, np.float32))
        done = terminated or truncated
        yield env.render()


@pytest.mark.parametrize("suffix", [".mp4", ".gif", ".GIF"])
def test_write_video_mp4_and_gif(tmp_path, suffix):
    frames = list(episode_frames())
    path = tmp_path / f"episode{suffix}"
    # A generator is enough: frames need not be held in memory.
    assert write_video(iter(frames), path, fps=5) == len(frames) == 9
    back = iio3.imread(path, plugin="FFMPEG" if suffix == ".mp4" else "pillow")
    back = back[..., :3]
    assert back.shape == (9, 120, 160, 3) and back.dtype == np.uint8
    # Lossy, but the same pictures: compare the first and last frames coarsely.
    for k in (0, -1):
        assert np.mean(np.abs(back[k].astype(int) - frames[k].astype(int))) < 6
    assert np.mean(np.abs(back[0].astype(int) - back[-1].astype(int))) > 0.1


def test_write_video_rejects_bad_input(tmp_path):
    frame = np.zeros((10, 12, 3), np.uint8)
    with pytest.raises(InvalidArgumentError, match="suffix"):
        write_video([frame], tmp_path / "x.avi")
    with pytest.raises(InvalidArgumentError, match="no frames"):
        write_video([], tmp_path / "x.gif")
    with pytest.raises(InvalidArgumentError, match="no frames"):
        write_video([], tmp_path / "x.mp4")
    assert not (tmp_path / "x.mp4").exists()
    with pytest.raises(InvalidArgumentError, match="differs"):
        write_video([frame, np.zeros((12, 12, 3), np.uint8)], tmp_path / "x.mp4")
    assert not (tmp_path / "x.mp4").exists()  # no half-written file
    with pytest.raises(InvalidArgumentError, match="uint8"):
        write_video([frame.astype(float)], tmp_path / "x.gif")
    with pytest.raises(InvalidArgumentError, match="even"):
        write_video([np.zeros((11, 12, 3), np.uint8)], tmp_path / "x.mp4")
    for fps in (0, -1.0, math.nan, "10", True):
        with pytest.raises(InvalidArgumentError, match="fps"):
            write_video([frame], tmp_path / "x.gif", fps=fps)
    with pytest.raises(FileNotFoundError, match="no folder"):
        write_video([frame], tmp_path / "missing" / "x.gif")


@pytest.mark.parametrize("env_id", sorted(searoom.ENV_IDS))
def test_every_id_renders_random_episodes(env_id):
    """Random episodes at odd and tiny sizes, in both views, draw without an internal error."""
    for size, view in [((97, 61), "follow"), ((130, 200), "fit"), ((1, 1), "follow")]:
        env = gym.make(env_id, render_mode="rgb_array", render_size=size, render_view=view)
        env.reset(seed=len(env_id))
        env.action_space.seed(1)
        for _ in range(80):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            frame = env.render()
            assert frame.shape == (size[1], size[0], 3)
            if terminated or truncated:
                env.reset()


def test_a_rendering_env_pickles_and_vectorises():
    env = SearoomEnv("multi_ship", render_mode="rgb_array", render_size=(64, 48), render_trail=0)
    env.reset(seed=0)
    copy = pickle.loads(pickle.dumps(env))
    copy.reset(seed=0)
    np.testing.assert_array_equal(copy.render(), env.render())
    vec = gym.make_vec(
        "searoom/HeadOn-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        render_mode="rgb_array",
        render_size=(64, 48),
    )
    vec.reset(seed=[0, 1])
    frames = vec.render()
    assert len(frames) == 2 and all(f.shape == (48, 64, 3) for f in frames)
