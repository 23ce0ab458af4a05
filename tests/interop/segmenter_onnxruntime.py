"""The shipped segmentation models in onnxruntime (Microsoft's runtime, not cylrun's tract) give
the same masks as `cylrun perceive` does on the same images.

Usage: python segmenter_onnxruntime.py CYLRUN OUT_DIR

Renders views the models never saw (`cylrun render --dataset`, another seed than training),
runs `cylrun perceive --image … --debug` without masks (so tract segments), and runs the same
two stages in numpy + onnxruntime (tools/segmenter_numpy.py, written from the README). Per
view: the same pipes, the same regions of interest, and each body and opening mask the same
up to pixels whose probability sits within float rounding of the threshold (at most 0.2 % of a
mask's pixels). Exits non-zero on the first failed check.
"""

import json
import os
import subprocess
import sys

import onnxruntime

from checks import check
from segment_compare import compare

CYLRUN, OUT = sys.argv[1], sys.argv[2]
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import segmenter_numpy as ref  # noqa: E402

VIEWS, SEED = 12, 4242
MODELS = os.path.join(ROOT, "models")


def main():
    views = os.path.join(OUT, "views")
    subprocess.run([CYLRUN, "render", "--dataset", str(VIEWS), "--seed", str(SEED), "--out", views], check=True)
    with open(os.path.join(MODELS, "segmenter.json")) as f:
        settings = json.load(f)
    sessions = {
        name: onnxruntime.InferenceSession(os.path.join(MODELS, settings[name]["path"]), providers=["CPUExecutionProvider"])
        for name in ["body", "opening"]
    }
    run = lambda name, x: sessions[name].run(None, {sessions[name].get_inputs()[0].name: x})  # noqa: E731
    segmenter = os.path.join(MODELS, "segmenter.json")
    _, compared, worst = compare(CYLRUN, OUT, views, VIEWS, segmenter, settings, run, ref)
    check(compared >= 10, f"{compared} masks compared (worst {100 * worst:.3f} % of a mask's pixels differ)")


if __name__ == "__main__":
    main()
