"""Top-down drawing of a race with pygame-ce (imported lazily).

Works headless: with ``SDL_VIDEODRIVER=dummy``, ``rgb_array`` frames are drawn on an
offscreen surface and are real images (highway-env's viewer returns black frames
there, its issue #384; this one does not).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from benchmarks.errors import MissingExtraError
from racing.track import Track

CAR_COLOURS = [(220, 40, 40), (40, 110, 230), (250, 200, 20), (40, 180, 80), (200, 80, 220), (250, 130, 30)]
GRASS, RUNOFF, ASPHALT, INFIELD = (60, 140, 60), (150, 150, 140), (70, 70, 75), (85, 160, 80)
WALL, INNER_WALL, BUILDING, PIT = (240, 240, 240), (230, 60, 60), (150, 110, 80), (80, 90, 140)


def _pygame() -> Any:
    try:
        import pygame
    except ImportError as exc:
        raise MissingExtraError(
            "'pygame' (pygame-ce) is not installed, and rendering needs it. Install it with: pip install pygame-ce"
        ) from exc
    return pygame


class Renderer:
    """Draws a :class:`racing.env.RacingEnv` frame by frame.

    Args:
        track: the track (fixes the camera: the whole track in view).
        human: open a window (else draw offscreen for ``rgb_array``).
        fps: frame rate of the window.
        width: image width [px]; the height follows the track's aspect ratio.
    """

    def __init__(self, track: Track, human: bool = False, fps: int = 20, width: int = 900) -> None:
        pg = self.pg = _pygame()
        pg.init()
        lo = track.outer_border.min(axis=0) - 10.0
        hi = track.outer_border.max(axis=0) + 10.0
        self.scale = width / float(hi[0] - lo[0])  # [px/m]
        self.size = (width, int(round((hi[1] - lo[1]) * self.scale)) + 40)
        self.origin = lo
        self.top = hi[1]
        self.human = human
        self.fps = fps
        self.track = track
        self.window = pg.display.set_mode(self.size) if human else None
        if human:
            pg.display.set_caption(f"drivebench racing: {track.name}")
        self.clock = pg.time.Clock()
        self.surface = pg.Surface(self.size)
        self.font = pg.font.Font(None, 22)
        self.background = self._draw_track()

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        """World [m] to screen [px] (y up becomes y down; 40 px HUD on top)."""
        xy = np.atleast_2d(xy)
        return np.stack([(xy[:, 0] - self.origin[0]) * self.scale, (self.top - xy[:, 1]) * self.scale + 40], axis=1)

    def _poly(self, surface: Any, colour: tuple[int, int, int], pts: np.ndarray, width: int = 0) -> None:
        self.pg.draw.polygon(surface, colour, [tuple(p) for p in self.to_px(pts)], width)

    def _draw_track(self) -> Any:
        pg, t = self.pg, self.track
        bg = pg.Surface(self.size)
        bg.fill(GRASS)
        from racing.track import _offset

        self._poly(bg, RUNOFF, t.outer_border)
        for quad in t.pit_zone:
            self._poly(bg, PIT, quad)
        self._poly(bg, ASPHALT, _offset(t.centreline, -t.half_width))
        self._poly(bg, INFIELD, t.infield)
        pg.draw.lines(bg, WALL, True, [tuple(p) for p in self.to_px(t.outer_border)], 2)
        for line in t.inner_borders:
            pg.draw.lines(bg, INNER_WALL, False, [tuple(p) for p in self.to_px(line)], 2)
        for b in t.buildings:
            self._poly(bg, BUILDING, b.corners())
        for cp in t.checkpoints:
            c = cp.corners()
            colour = (255, 255, 255) if cp.index == 0 else (200, 200, 90)
            pg.draw.line(
                bg,
                colour,
                tuple(self.to_px((c[0] + c[1]) / 2)[0]),
                tuple(self.to_px((c[2] + c[3]) / 2)[0]),
                3 if cp.index == 0 else 1,
            )
        return bg

    def draw(self, env: Any) -> np.ndarray | None:
        """Draw the current state; return an (H, W, 3) uint8 frame unless in human mode."""
        pg, surf = self.pg, self.surface
        surf.blit(self.background, (0, 0))
        state = env.world.state()
        if env.config.render_rays:
            from racing.sensors import CAR_RAY_ANGLES, OBSTACLE_RAY_ANGLES

            obs = env._observe(state)
            for i in np.nonzero(env.world.active)[0]:
                x, y, h = state[i, :3]
                for angles, offset, rng, colour in (
                    (OBSTACLE_RAY_ANGLES, 0, env.config.obstacle_range, (255, 255, 255)),
                    (CAR_RAY_ANGLES, 17, env.config.car_range, (255, 120, 0)),
                ):
                    for j, a in enumerate(angles):
                        d = obs[i, offset + j] * rng
                        end = np.array([x + d * np.cos(h + a), y + d * np.sin(h + a)])
                        pg.draw.line(surf, colour, tuple(self.to_px(np.array([x, y]))[0]), tuple(self.to_px(end)[0]), 1)
        car = env.car
        local = np.array(
            [
                [car.length / 2, car.width / 2],
                [-car.length / 2, car.width / 2],
                [-car.length / 2, -car.width / 2],
                [car.length / 2, -car.width / 2],
            ]
        )
        for i in range(env.config.num_agents):
            if not env.world.active[i]:
                continue
            x, y, h = state[i, :3]
            rot = np.array([[np.cos(h), -np.sin(h)], [np.sin(h), np.cos(h)]])
            corners = local @ rot.T + np.array([x, y])
            self._poly(surf, CAR_COLOURS[i % len(CAR_COLOURS)], corners)
            nose = np.array([x, y]) + rot @ np.array([car.length / 2, 0.0])
            pg.draw.circle(surf, (255, 255, 255), tuple(self.to_px(nose)[0]), 2)
        pg.draw.rect(surf, (20, 20, 20), (0, 0, self.size[0], 40))
        x = 8
        for i in range(env.config.num_agents):
            label = (
                f"car_{i}: lap {min(env.laps[i] + 1, env.config.laps)}/{env.config.laps}"
                if not env.finished[i]
                else f"car_{i}: P{env.finish_rank[i]}"
            )
            text = self.font.render(label, True, CAR_COLOURS[i % len(CAR_COLOURS)])
            surf.blit(text, (x, 12))
            x += text.get_width() + 18
        if self.human:
            self.window.blit(surf, (0, 0))
            pg.event.pump()
            pg.display.flip()
            self.clock.tick(self.fps)
            return None
        return np.transpose(pg.surfarray.array3d(surf), (1, 0, 2)).copy()

    def close(self) -> None:
        """Close the window."""
        if self.window is not None:
            self.pg.display.quit()
            self.window = None
