"""What the segmenter interop scripts share: segment rendered views in cylrun (`perceive
--debug`, tract) and in numpy + another runtime (tools/segmenter_numpy.py), and require the
same pipes, the same regions and masks that differ in at most 0.2 % of their pixels."""

import json
import os
import subprocess

import numpy as np
from PIL import Image

from checks import check


def compare(cylrun, out, views, count, segmenter, settings, run, ref):
    """Compares the two runtimes on `count` views rendered into `views`; returns the number
    of pipes and of masks compared and the worst share of differing pixels."""
    compared, pipes_seen, worst = 0, 0, 0.0
    for index in range(count):
        name = f"{index:05}"
        image = os.path.join(views, "images", f"{name}.png")
        debug = os.path.join(out, name)
        # Perception may fail on a view (no pipe, a rim cut off): the masks are written first.
        subprocess.run(
            [cylrun, "perceive", "--image", image, "--camera", os.path.join(views, "camera.json"),
             "--diameter", "50mm", "--segmenter", segmenter, "--debug", debug],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        with open(os.path.join(debug, "segment", "pipes.json")) as f:
            tract_pipes = json.load(f)
        rgb = np.asarray(Image.open(image).convert("RGB"))
        pipes = ref.segment(rgb, settings, run)
        check(len(pipes) == len(tract_pipes), f"view {name}: {len(pipes)} pipe(s) in both runtimes")
        pipes_seen += len(pipes)
        for i, (body, opening, roi) in enumerate(pipes, start=1):
            r = tract_pipes[i - 1]["roi"]
            check((r["x"], r["y"], r["width"], r["height"]) == roi, f"view {name} pipe {i}: the same region {roi}")
            for what, mine in [("body", body), ("opening", opening)]:
                theirs = np.asarray(Image.open(os.path.join(debug, "segment", f"{what}_{i}.png"))) > 0
                differ = int((mine != theirs).sum())
                share = differ / max(int(mine.sum()), 1)
                worst = max(worst, share)
                check(share <= 0.002, f"view {name} pipe {i} {what}: {differ} of {int(mine.sum())} px differ")
                compared += 1
    return pipes_seen, compared, worst
