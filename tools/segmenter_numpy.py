"""cylrun's segmenter in numpy: the preprocessing, the two stages and the masks, written from
the README ("Segmentation from the RGB image") independently of the Rust code, so that the
training script feeds its networks what cylrun will, and a CI check can run the shipped models
in another runtime (onnxruntime) and compare masks.

`run_model(name, tensor) -> outputs` is any runtime's forward pass of `body` or `opening`: the
list of its outputs (the logits; or YOLOv8-seg's candidates and prototypes).
"""

import math

import numpy as np
from scipy import ndimage


def centre_aligned(n, cells):
    """Where each of `n` samples falls on `cells` with the pixel centres aligned: the cell
    before, the cell after and the weight of the second."""
    at = np.maximum((np.arange(n) + 0.5) * cells / n - 0.5, 0.0)
    lo = np.minimum(np.floor(at).astype(np.int64), cells - 1)
    hi = np.minimum(lo + 1, cells - 1)
    return lo, hi, np.minimum(at - lo, 1.0)


def resize(values, height, width):
    """Bilinear sampling of an (h, w, …) array at `height × width` pixel centres, float64."""
    values = np.asarray(values, dtype=np.float64)
    x0, x1, tx = centre_aligned(width, values.shape[1])
    y0, y1, ty = centre_aligned(height, values.shape[0])
    extra = (1,) * (values.ndim - 2)
    tx = tx.reshape((1, -1) + extra)
    ty = ty.reshape((-1, 1) + extra)
    top = values[y0][:, x0] + (values[y0][:, x1] - values[y0][:, x0]) * tx
    bottom = values[y1][:, x0] + (values[y1][:, x1] - values[y1][:, x0]) * tx
    return top + (bottom - top) * ty


def half_up(v):
    """Rounds half away from zero (Rust's `f64::round`) for v >= 0."""
    return int(math.floor(v + 0.5))


def placement(resize_mode, width, height, size):
    """Per axis (x, then y): (image px, input px, padding before, content px)."""
    rows, columns = size
    if resize_mode == "letterbox":
        scale = min(columns / width, rows / height)
        cw = min(max(half_up(width * scale), 1), columns)
        ch = min(max(half_up(height * scale), 1), rows)
    else:
        cw, ch = columns, rows
    pad = lambda n, c: half_up((n - c) / 2.0 - 0.1) if (n - c) / 2.0 - 0.1 > 0 else 0  # noqa: E731
    return (width, columns, pad(columns, cw), cw), (height, rows, pad(rows, ch), ch)


def input_tensor(rgb, size, mean, std, resize_mode="stretch"):
    """The model's [1, 3, H, W] float32 input from an (h, w, 3) uint8 image: stretched, or
    letterboxed (scaled to fit, centred, the rest grey 114)."""
    (w, cols, px, cw), (h, rows, py, ch) = placement(resize_mode, rgb.shape[1], rgb.shape[0], size)
    value = np.full((rows, cols, 3), 114.0, dtype=np.float32)
    value[py:py + ch, px:px + cw] = resize(rgb, ch, cw).astype(np.float32)
    x = (value / np.float32(255.0) - np.asarray(mean, np.float32)) / np.asarray(std, np.float32)
    return np.ascontiguousarray(x.transpose(2, 0, 1)[None], dtype=np.float32)


def grid_axis(axis, cells):
    """Per image pixel of one axis: the two cells of a grid of `cells` over the whole input it
    reads and the weight of the second."""
    n, size, pad, content = axis
    if pad == 0 and content == size:
        return centre_aligned(n, cells)
    at = np.maximum((pad + (np.arange(n) + 0.5) * content / n) * cells / size - 0.5, 0.0)
    lo = np.minimum(np.floor(at).astype(np.int64), cells - 1)
    return lo, np.minimum(lo + 1, cells - 1), np.minimum(at - lo, 1.0)


def grid_mask(prob, axes, threshold, bounds=None):
    """The image pixels whose bilinear probability on `prob` (a grid over the whole input) is
    above `threshold`, and whose centre is inside `bounds` (x0, y0, x1, y1; input px)."""
    (x0, x1, tx), (y0, y1, ty) = grid_axis(axes[0], prob.shape[1]), grid_axis(axes[1], prob.shape[0])
    tx, ty = tx.astype(np.float32)[None, :], ty.astype(np.float32)[:, None]
    p = prob.astype(np.float32)
    top = p[y0][:, x0] + (p[y0][:, x1] - p[y0][:, x0]) * tx
    bottom = p[y1][:, x0] + (p[y1][:, x1] - p[y1][:, x0]) * tx
    on = top + (bottom - top) * ty > np.float32(threshold)
    if bounds is not None:
        (n, _, pad, content), (m, _, pad_y, content_y) = axes
        u = pad + (np.arange(n) + 0.5) * content / n
        v = pad_y + (np.arange(m) + 0.5) * content_y / m
        bx0, by0, bx1, by1 = (float(b) for b in bounds)
        on &= ((v >= by0) & (v < by1))[:, None] & ((u >= bx0) & (u < bx1))[None, :]
    return on


def box_iou(a, b):
    w = max(min(a[2], b[2]) - max(a[0], b[0]), np.float32(0))
    h = max(min(a[3], b[3]) - max(a[1], b[1]), np.float32(0))
    area = lambda r: max(r[2] - r[0], np.float32(0)) * max(r[3] - r[1], np.float32(0))  # noqa: E731
    either = area(a) + area(b) - w * h
    return w * h / either if either > 0 else 0.0


def yolo_instances(candidates, prototypes, output):
    """YOLOv8-seg's kept instances of `output["class"]`: (box x0, y0, x1, y1 in input px,
    probability on the prototypes' grid), the most confident first (Ultralytics'
    non_max_suppression with one label per candidate, then process_mask)."""
    c = candidates[0].astype(np.float32)
    classes, m = output["classes"], prototypes.shape[1]
    if c.shape[0] != 4 + classes + m:  # the candidates first, as some end-to-end exports give them
        c = c.T
    scores = c[4:4 + classes]
    best = np.argmax(scores, axis=0)
    score = scores[best, np.arange(c.shape[1])]
    kept = np.nonzero((best == output["class"]) & (score >= np.float32(output.get("score_min", 0.25))))[0]
    kept = sorted(kept, key=lambda i: (-score[i], i))
    half = np.float32(2.0)
    boxes = {i: (c[0, i] - c[2, i] / half, c[1, i] - c[3, i] / half,
                 c[0, i] + c[2, i] / half, c[1, i] + c[3, i] / half) for i in kept}
    chosen = []
    for i in kept:
        if len(chosen) == 300:
            break
        if all(box_iou(boxes[k], boxes[i]) <= np.float32(output.get("nms_iou", 0.7)) for k in chosen):
            chosen.append(i)
    protos = prototypes[0].astype(np.float32).reshape(m, -1)
    found = []
    for i in chosen:
        logit = c[4 + classes:4 + classes + m, i] @ protos
        prob = (1.0 / (1.0 + np.exp(-logit))).reshape(prototypes.shape[2:])
        found.append((boxes[i], prob))
    return found


def probability(logits, cls):
    """Softmax over the classes of [1, C, h, w] logits (logistic when C = 1), class `cls`."""
    logits = logits[0].astype(np.float32)
    if logits.shape[0] == 1:
        return 1.0 / (1.0 + np.exp(-logits[0]))
    return 1.0 / np.exp(logits - logits[cls]).sum(axis=0)


def enlarged(box, margin, width, height):
    """A box (x, y, w, h) grown by `margin` of its size on every side, clipped."""
    x, y, w, h = box

    def grow(at, size, limit):
        pad = int(math.floor(margin * size + 0.5))
        lo = max(at - pad, 0)
        return lo, min(at + size + pad, limit) - lo

    (x, w), (y, h) = grow(x, w, width), grow(y, h, height)
    return x, y, w, h


def instances(body, min_area):
    """8-connected components of at least `min_area` pixels, in raster order of their first
    pixel: (mask, box)."""
    labels, count = ndimage.label(body, structure=np.ones((3, 3), dtype=int))
    found = []
    for label in range(1, count + 1):
        ys, xs = np.nonzero(labels == label)
        if len(xs) < min_area:
            continue
        first = ys.min() * body.shape[1] + xs[ys == ys.min()].min()
        box = (int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1))
        found.append((first, labels == label, box))
    found.sort(key=lambda f: f[0])
    return [(m, b) for _, m, b in found]


def segment(rgb, settings, run_model):
    """Every pipe of an (h, w, 3) uint8 image: (body mask, opening mask, roi) per pipe."""
    h, w = rgb.shape[:2]

    def model_masks(name, image):
        s = settings[name]
        resize_mode = s.get("resize", "stretch")
        outputs = run_model(name, input_tensor(image, s["input"], s["mean"], s["std"], resize_mode))
        axes = placement(resize_mode, image.shape[1], image.shape[0], s["input"])
        if s["output"].get("format", "logits") == "yolov8_seg":
            found = yolo_instances(outputs[0], outputs[1], s["output"])
            return [grid_mask(p, axes, s["threshold"], box) for box, p in found]
        return [grid_mask(probability(outputs[0], s["output"]["class"]), axes, s["threshold"])]

    pipes = []
    for body in model_masks("body", rgb):
        for instance, box in instances(body, settings["min_area_px"]):
            x, y, rw, rh = enlarged(box, settings["roi_margin"], w, h)
            local = model_masks("opening", rgb[y:y + rh, x:x + rw])
            opening = np.zeros((h, w), dtype=bool)
            if local:
                opening[y:y + rh, x:x + rw] = local[0]
            pipes.append((instance, opening, (x, y, rw, rh)))
    return pipes
