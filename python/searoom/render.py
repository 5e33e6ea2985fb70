"""Videos and the on-screen window of the render modes.

``write_video(frames, path, fps)`` writes ``(H, W, 3)`` uint8 frames (what
``env.render()`` returns with ``render_mode="rgb_array"``) to an MP4 (H.264 through
imageio-ffmpeg) or an animated GIF, chosen by the file's suffix::

    import gymnasium as gym
    import searoom
    from searoom.render import write_video

    env = gym.make("searoom/HeadOn-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frames = [env.render()]
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        frames.append(env.render())
        done = terminated or truncated
    write_video(frames, "head_on.mp4", fps=env.metadata["render_fps"])

``HumanWindow`` is the pygame window of ``render_mode="human"``. Both need the ``render``
extra (``pip install 'searoom[render]'``: imageio, imageio-ffmpeg, pygame, moviepy).

``native_renderer`` is the Rust renderer an environment draws with, built from its render
arguments (it needs no extra).
"""

from __future__ import annotations

import math
import os
import pathlib
import sys
from collections.abc import Iterable
from typing import Any

import numpy as np

from searoom import _native
from searoom.exceptions import InvalidArgumentError

__all__ = [
    "RENDER_VIEWS",
    "VIDEO_SUFFIXES",
    "HumanWindow",
    "display_problem",
    "native_renderer",
    "require_display",
    "write_video",
]

RENDER_VIEWS: tuple[str, ...] = ("follow", "fit")
"""Values of `render_view`: centred on own ship, or the scenario's bounds."""

VIDEO_SUFFIXES: tuple[str, ...] = (".mp4", ".gif")
"""File suffixes `write_video` understands (case-insensitive)."""

_EXTRA = "pip install 'searoom[render]'"


def write_video(
    frames: Iterable[np.ndarray], path: str | os.PathLike[str], fps: float = 10.0
) -> int:
    """Writes `frames` to `path` and returns how many were written.

    - `frames`: any iterable (a list, or a generator, so an episode need not be kept in
      memory for MP4) of `(H, W, 3)` uint8 RGB arrays, all of one shape.
    - `path`: ends in `.mp4` (H.264, yuv420p: `H` and `W` must be even; 600 x 600, the
      default render size, is) or `.gif` (looping; every frame is held in memory until the
      file is written, so keep GIFs short). The folder must exist; an existing file is
      replaced.
    - `fps`: frames per second of playback (finite, > 0; GIF rounds each frame's duration to
      10 ms).

    Bad arguments (another suffix, no frames, a frame of another shape or dtype, a bad fps)
    raise `InvalidArgumentError`; a missing folder raises `FileNotFoundError`.
    """
    path = pathlib.Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise InvalidArgumentError(
            f"video path {str(path)!r}: the suffix must be one of {VIDEO_SUFFIXES}"
        )
    if isinstance(fps, bool) or not isinstance(fps, int | float | np.number):
        raise InvalidArgumentError(f"fps={fps!r}: must be a number")
    fps = float(fps)
    if not (math.isfinite(fps) and fps > 0):
        raise InvalidArgumentError(f"fps={fps}: must be finite and > 0")
    parent = path.parent if str(path.parent) else pathlib.Path(".")
    if not parent.is_dir():
        raise FileNotFoundError(f"cannot write {str(path)!r}: no folder {str(parent)!r}")
    try:
        import imageio.v2 as iio2
        import imageio.v3 as iio3
    except ImportError as e:
        raise ImportError(f"write_video needs imageio: {_EXTRA}") from e

    checked = _checked_frames(frames, even=suffix == ".mp4")
    count = 0
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError as e:
            raise ImportError(f"MP4 needs imageio-ffmpeg: {_EXTRA}") from e
        # macro_block_size=1: no resizing; the frames were checked to be of even size.
        writer = iio2.get_writer(
            path,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            macro_block_size=1,
            ffmpeg_log_level="error",
        )
        try:
            for frame in checked:
                writer.append_data(frame)
                count += 1
            if count == 0:
                raise InvalidArgumentError("write_video got no frames")
        except BaseException:
            # No half-written video is left behind.
            writer.close()
            path.unlink(missing_ok=True)
            raise
        writer.close()
        return count
    stack = list(checked)
    count = len(stack)
    if count == 0:
        raise InvalidArgumentError("write_video got no frames")
    duration_ms = 1000.0 / fps
    iio3.imwrite(path, np.stack(stack), extension=".gif", duration=duration_ms, loop=0)
    return count


def _checked_frames(frames: Iterable[np.ndarray], even: bool) -> Iterable[np.ndarray]:
    shape: tuple[int, ...] | None = None
    if isinstance(frames, np.ndarray) and frames.ndim == 4:
        frames = list(frames)
    for k, frame in enumerate(frames):
        if not (isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.ndim == 3):
            raise InvalidArgumentError(
                f"frame {k}: expected an (H, W, 3) uint8 array, got {_describe(frame)}"
            )
        if frame.shape[2] != 3 or frame.shape[0] == 0 or frame.shape[1] == 0:
            raise InvalidArgumentError(
                f"frame {k}: expected an (H, W, 3) uint8 array, got shape {frame.shape}"
            )
        if shape is None:
            shape = frame.shape
            if even and (shape[0] % 2 or shape[1] % 2):
                raise InvalidArgumentError(
                    f"frame {k}: MP4 (H.264, yuv420p) needs an even width and height, got "
                    f"{shape[1]} x {shape[0]}; render at an even size or write a GIF"
                )
        elif frame.shape != shape:
            raise InvalidArgumentError(
                f"frame {k}: shape {frame.shape} differs from the first frame's {shape}"
            )
        yield np.ascontiguousarray(frame)


def _describe(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    return type(value).__name__


def display_problem() -> str | None:
    """Why no window can be opened here, or None when a display seems to exist: on Linux and
    the BSDs a window needs an X11 or Wayland display (`DISPLAY` or `WAYLAND_DISPLAY`), and
    SDL's `dummy`/`offscreen` video drivers show nothing."""
    driver = os.environ.get("SDL_VIDEODRIVER", "").lower()
    if driver in ("dummy", "offscreen"):
        return f"SDL_VIDEODRIVER={driver!r} draws to no screen"
    if sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")) and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return "no display: neither DISPLAY nor WAYLAND_DISPLAY is set"
    return None


def require_display() -> None:
    """Raises `InvalidArgumentError` saying why when `display_problem()` finds one."""
    problem = display_problem()
    if problem is not None:
        raise InvalidArgumentError(
            f"render_mode='human' needs a window, and {problem}; use "
            "render_mode='rgb_array' (and searoom.render.write_video) to record instead"
        )


class HumanWindow:
    """A pygame window showing `(H, W, 3)` uint8 frames at `fps` frames per second at most.

    Raises `InvalidArgumentError` when there is no display (see `display_problem`) or pygame
    is missing or cannot open a window. Closing the window by hand ends showing (later frames
    are dropped); `close()` closes it.
    """

    def __init__(self, width: int, height: int, fps: float, title: str = "searoom") -> None:
        require_display()
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        try:
            import pygame
        except ImportError as e:
            raise InvalidArgumentError(f"render_mode='human' needs pygame: {_EXTRA}") from e
        self._pygame = pygame
        try:
            pygame.display.init()
            self._screen = pygame.display.set_mode((width, height))
        except pygame.error as e:
            pygame.display.quit()
            raise InvalidArgumentError(
                f"render_mode='human': pygame could not open a window ({e}); use "
                "render_mode='rgb_array' to record instead"
            ) from None
        pygame.display.set_caption(title)
        self._clock = pygame.time.Clock()
        self._fps = fps
        self.size = (width, height)
        self.open = True

    def show(self, frame: np.ndarray) -> None:
        """Shows one frame, then waits so that frames come at most `fps` per second."""
        if not self.open:
            return
        pg = self._pygame
        for event in pg.event.get():
            if event.type == pg.QUIT:
                self.close()
                return
        h, w = frame.shape[:2]
        surface = pg.image.frombuffer(np.ascontiguousarray(frame).tobytes(), (w, h), "RGB")
        self._screen.blit(surface, (0, 0))
        pg.display.flip()
        self._clock.tick(self._fps)

    def close(self) -> None:
        """Closes the window (idempotent)."""
        if self.open:
            self._pygame.display.quit()
            self.open = False


def native_renderer(size: Any, view: Any, span: Any, trail: Any, panel: Any) -> _native.Renderer:
    """The native renderer of `SearoomEnv`'s render arguments (`render_size`, `render_view`,
    `render_span`, `render_trail`, `render_panel`), each checked; it holds no image until the
    first picture, so every environment has one."""
    if (
        isinstance(size, str | bytes)
        or not hasattr(size, "__len__")
        or len(size) != 2
        or not all(_is_int(v) for v in size)
    ):
        raise InvalidArgumentError(f"render_size={size!r}: expected (width, height), two ints")
    if view not in RENDER_VIEWS:
        raise InvalidArgumentError(f"render_view={view!r}: expected one of {RENDER_VIEWS}")
    if isinstance(span, bool) or not isinstance(span, int | float | np.number):
        raise InvalidArgumentError(f"render_span={span!r}: expected a number (m)")
    if not _is_int(trail):
        raise InvalidArgumentError(f"render_trail={trail!r}: expected an int")
    if not isinstance(panel, bool | np.bool_):
        raise InvalidArgumentError(f"render_panel={panel!r}: expected a bool")
    try:
        return _native.Renderer(
            int(size[0]), int(size[1]), view, float(span), int(trail), bool(panel)
        )
    except InvalidArgumentError as e:
        # The native message names its own arguments; name the environment's.
        names = {
            "width*height": "render_size[0]*render_size[1]",
            "width": "render_size[0]",
            "height": "render_size[1]",
            "span": "render_span",
            "trail_length": "render_trail",
        }
        msg = str(e)
        for native, public in names.items():
            if msg.startswith(native + "="):
                msg = public + msg[len(native) :]
        raise InvalidArgumentError(msg) from None


def _is_int(value: Any) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
