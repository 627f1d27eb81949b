"""The rgb_array frame of PathFollowEnv.render: numpy only."""

import math

import numpy as np

SIZE = 480      # [px] width and height
MARGIN = 20     # [px]
PATH_RGB = (150, 150, 150)
TRACE_RGB = (30, 90, 220)
CAR_RGB = (220, 30, 30)


def _draw_polyline(img, px, py, rgb, radius):
    """Marks every pixel within `radius` of the polyline (sampled at 0.5 px)."""
    if len(px) == 0:
        return
    if len(px) > 1:
        seg = np.hypot(np.diff(px), np.diff(py))
        s = np.concatenate([[0.0], np.cumsum(seg)])
        at = np.arange(0.0, s[-1] + 0.5, 0.5)
        px, py = np.interp(at, s, px), np.interp(at, s, py)
    h, w, _ = img.shape
    for dx in range(-radius, radius + 1):
        for dy in range(-radius, radius + 1):
            if dx * dx + dy * dy > radius * radius:
                continue
            cx = np.clip(np.round(px).astype(int) + dx, 0, w - 1)
            cy = np.clip(np.round(py).astype(int) + dy, 0, h - 1)
            img[cy, cx] = rgb


def render_rgb(path_x, path_y, trace_xy, state, wheelbase):
    """Path, trace and car (the rear-to-front axle line, heading theta), the
    path fitted into the frame with north up."""
    img = np.full((SIZE, SIZE, 3), 255, dtype=np.uint8)
    xs = np.concatenate([path_x, trace_xy[:, 0], [state[0]]])
    ys = np.concatenate([path_y, trace_xy[:, 1], [state[1]]])
    x0, y0 = xs.min(), ys.min()
    span = max(xs.max() - x0, ys.max() - y0, 1e-9)
    scale = (SIZE - 2 * MARGIN) / span

    def to_px(x, y):
        return MARGIN + (np.asarray(x) - x0) * scale, SIZE - MARGIN - (np.asarray(y) - y0) * scale

    _draw_polyline(img, *to_px(path_x, path_y), PATH_RGB, 1)
    if len(trace_xy):
        _draw_polyline(img, *to_px(trace_xy[:, 0], trace_xy[:, 1]), TRACE_RGB, 1)
    x, y, theta = state[0], state[1], state[2]
    car_len = max(wheelbase * scale, 6.0) / scale
    cx, cy = to_px([x, x + car_len * math.cos(theta)], [y, y + car_len * math.sin(theta)])
    _draw_polyline(img, cx, cy, CAR_RGB, 3)
    return img
