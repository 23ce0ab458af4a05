"""cylrun's segmenter in numpy: the preprocessing, the two stages and the masks, written from
the README ("Segmentation from the RGB image") independently of the Rust code, so that the
training script feeds its networks what cylrun will, and a CI check can run the shipped models
in another runtime (onnxruntime) and compare masks.

`run_model(name, tensor) -> logits` is any runtime's forward pass of `body` or `opening`.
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


def input_tensor(rgb, size, mean, std):
    """The model's [1, 3, H, W] float32 input from an (h, w, 3) uint8 image."""
    value = resize(rgb, *size).astype(np.float32)
    x = (value / np.float32(255.0) - np.asarray(mean, np.float32)) / np.asarray(std, np.float32)
    return np.ascontiguousarray(x.transpose(2, 0, 1)[None], dtype=np.float32)


def probability(logits, cls):
    """Softmax over the classes of [1, C, h, w] logits (logistic when C = 1), class `cls`."""
    logits = logits[0].astype(np.float32)
    if logits.shape[0] == 1:
        return 1.0 / (1.0 + np.exp(-logits[0]))
    return 1.0 / np.exp(logits - logits[cls]).sum(axis=0)


def mask(prob, height, width, threshold):
    """The pixels of a `height × width` image above `threshold`, the grid sampled bilinearly."""
    return resize(prob.astype(np.float32), height, width) > threshold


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

    def model_mask(name, image, height, width):
        s = settings[name]
        logits = run_model(name, input_tensor(image, s["input"], s["mean"], s["std"]))
        return mask(probability(logits, s["output"]["class"]), height, width, s["threshold"])

    body = model_mask("body", rgb, h, w)
    pipes = []
    for instance, box in instances(body, settings["min_area_px"]):
        x, y, rw, rh = enlarged(box, settings["roi_margin"], w, h)
        local = model_mask("opening", rgb[y:y + rh, x:x + rw], rh, rw)
        opening = np.zeros((h, w), dtype=bool)
        opening[y:y + rh, x:x + rw] = local
        pipes.append((instance, opening, (x, y, rw, rh)))
    return pipes
