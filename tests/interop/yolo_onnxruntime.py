"""A YOLOv8-seg model of Ultralytics' output layout, written by the `onnx` package (not by
cylrun's tests), gives the same masks in cylrun (tract, letterboxed input, candidates,
non-maximum suppression, prototype masks cropped to their boxes) as in onnxruntime decoded by
numpy (tools/segmenter_numpy.py, written from the README).

Usage: python yolo_onnxruntime.py CYLRUN OUT_DIR

The graph: input [1, 3, 320, 320]; its 4 prototypes [1, 4, 80, 80] computed from the image
(4 × 4 average pooling, then a 1 × 1 convolution: dark, reddish, bluish, constant); its
candidates [1, 4 + 2 + 4, 40] seeded constants, boxes of every size over the input, scores
of two classes, overlapping boxes that NMS must suppress. It serves as both stages: class 0
as the body model on the whole image, class 1 as the opening model on each region (whose
odd sizes letterbox with uneven padding). Rendered views (`cylrun render --dataset`) are
segmented by `cylrun perceive --debug` and by numpy + onnxruntime; per view: the same pipes,
regions and masks up to pixels within float rounding of the threshold (0.2 %). Then again
with the candidates first, [1, N, 4 + 2 + 4], as some end-to-end exports give them.
"""

import json
import os
import subprocess
import sys

import numpy as np
import onnx
import onnxruntime
from onnx import TensorProto, helper, numpy_helper

from checks import check
from segment_compare import compare

CYLRUN, OUT = sys.argv[1], sys.argv[2]
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import segmenter_numpy as ref  # noqa: E402

SIDE, M, CLASSES, N = 320, 4, 2, 40
VIEWS, SEED = 8, 777


def candidates(rng):
    """[1, 4 + CLASSES + M, N]: per candidate box centre and size (input px), class scores,
    mask coefficients; every fourth one a near copy of the one before (for NMS)."""
    table = np.zeros((4 + CLASSES + M, N), np.float32)
    for i in range(N):
        if i % 4 == 3:
            table[:, i] = table[:, i - 1]
            table[0:2, i] += rng.uniform(-4, 4, 2)
            table[4:4 + CLASSES, i] *= rng.uniform(0.8, 0.99)
            continue
        w, h = rng.uniform(40, 220, 2)
        table[0:4, i] = [rng.uniform(w / 2, SIDE - w / 2), rng.uniform(h / 2, SIDE - h / 2), w, h]
        table[4:4 + CLASSES, i] = rng.uniform(0.05, 0.95, CLASSES)
        table[4 + CLASSES:, i] = rng.normal(0, 1.5, M)
    return table[None]


def write_graph(path, candidates_first):
    rng = np.random.default_rng(SEED)
    table = candidates(rng)
    if candidates_first:
        table = table.transpose(0, 2, 1).copy()
    # Prototypes: 5 − 10 (R+G+B)/3, 10 (R − B), 10 (B − R), 1.
    w = np.array([[-10 / 3] * 3, [10, 0, -10], [-10, 0, 10], [0, 0, 0]], np.float32).reshape(M, 3, 1, 1)
    b = np.array([5, 0, 0, 1], np.float32)
    nodes = [
        helper.make_node("AveragePool", ["images"], ["pooled"], kernel_shape=[4, 4], strides=[4, 4]),
        helper.make_node("Conv", ["pooled", "w", "b"], ["output1"]),
        helper.make_node("Constant", [], ["output0"], value=numpy_helper.from_array(table, "table")),
    ]
    graph = helper.make_graph(
        nodes, "yolov8_seg_layout",
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, SIDE, SIDE])],
        [helper.make_tensor_value_info("output0", TensorProto.FLOAT, list(table.shape)),
         helper.make_tensor_value_info("output1", TensorProto.FLOAT, [1, M, SIDE // 4, SIDE // 4])],
        [numpy_helper.from_array(w, "w"), numpy_helper.from_array(b, "b")],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 7
    onnx.checker.check_model(model)
    onnx.save(model, path)


def main():
    views = os.path.join(OUT, "views")
    subprocess.run([CYLRUN, "render", "--dataset", str(VIEWS), "--seed", str(SEED), "--out", views], check=True)
    for layout in ["ultralytics", "candidates_first"]:
        out = os.path.join(OUT, layout)
        os.makedirs(out, exist_ok=True)
        graph = os.path.join(out, "yolov8_seg.onnx")
        write_graph(graph, layout == "candidates_first")
        stage = lambda c: {  # noqa: E731
            "path": "yolov8_seg.onnx", "input": [SIDE, SIDE], "mean": [0, 0, 0], "std": [1, 1, 1],
            "resize": "letterbox", "threshold": 0.5,
            "output": {"format": "yolov8_seg", "classes": CLASSES, "class": c, "score_min": 0.25, "nms_iou": 0.7},
        }
        settings = {"body": stage(0), "opening": stage(1), "min_area_px": 200, "roi_margin": 0.15}
        segmenter = os.path.join(out, "segmenter.json")
        with open(segmenter, "w") as f:
            json.dump(settings, f)
        session = onnxruntime.InferenceSession(graph, providers=["CPUExecutionProvider"])
        run = lambda _, x: session.run(["output0", "output1"], {"images": x})  # noqa: E731
        pipes_seen, compared, worst = compare(CYLRUN, out, views, VIEWS, segmenter, settings, run, ref)
        check(pipes_seen >= 8, f"{layout}: {pipes_seen} instances over {VIEWS} views")
        check(compared >= 16, f"{layout}: {compared} masks compared (worst {100 * worst:.3f} % of a mask's pixels differ)")


if __name__ == "__main__":
    main()
