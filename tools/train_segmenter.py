#!/usr/bin/env python3
"""Train cylrun's two segmentation networks and export them to ONNX (README, "Retraining the
segmenter").

    python -m venv target/train-venv
    target/train-venv/bin/pip install -r tools/requirements-train.txt
    target/train-venv/bin/python tools/train_segmenter.py --out models

With no `--data`, it renders a training set with `cylrun render --dataset` (random fixtures,
poses, light, distractors and occluders) and a validation set from another seed. A labelled
set of your own has the same layout: `images/NAME.png` (RGB), `body/NAME.png` and
`opening/NAME.png` (8-bit, each pixel the 1-based index of the pipe it shows, 0 where none).

Both networks are small fully convolutional encoder–decoders (about 20 k parameters), trained
with Adam on soft per-cell targets; the export writes plain ONNX operators (Conv, Relu, Resize,
Concat) that tract and onnxruntime both run. CPU only: jax from PyPI, minutes on 2 cores.
"""

import argparse
import json
import pathlib
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper
from PIL import Image

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import segmenter_numpy as ref  # noqa: E402

# cylrun's defaults: the networks see the 0–1 values as they are.
MEAN, STD = [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]
# (input H × W, output H/2 × W/2) of each network.
BODY_INPUT, OPENING_INPUT = (120, 160), (96, 96)
MIN_AREA_PX, ROI_MARGIN = 200, 0.15
# The layers: name, output channels, kernel, stride, dilation.
LAYERS = [
    ("c1", 16, 3, 2, 1),
    ("c2", 24, 3, 2, 1),
    ("c3", 24, 3, 1, 1),
    ("c4", 24, 3, 1, 2),
    ("c5", 24, 3, 1, 4),
    ("reduce", 8, 1, 1, 1),
    ("c6", 16, 3, 1, 1),  # after the ×2 upsampling, on reduce ⊕ c1 (24 channels)
    ("logits", 2, 1, 1, 1),
]


def init(seed):
    key = jax.random.PRNGKey(seed)
    params, inputs = {}, 3
    for name, out, k, _, _ in LAYERS:
        if name == "c6":
            inputs = 8 + 16
        key, sub = jax.random.split(key)
        fan_in = inputs * k * k
        params[name] = (
            jax.random.normal(sub, (out, inputs, k, k)) * np.sqrt(2.0 / fan_in),
            jnp.zeros(out),
        )
        inputs = out
    return params


def conv(x, wb, stride, dilation):
    w, b = wb
    pad = dilation * (w.shape[2] // 2)
    y = jax.lax.conv_general_dilated(
        x, w, (stride, stride), [(pad, pad), (pad, pad)], rhs_dilation=(dilation, dilation),
        dimension_numbers=("NCHW", "OIHW", "NCHW"),
    )
    return y + b[None, :, None, None]


def forward(params, x):
    spec = {name: (s, d) for name, _, _, s, d in LAYERS}
    layer = lambda name, x: conv(x, params[name], *spec[name])  # noqa: E731
    c1 = jax.nn.relu(layer("c1", x))
    h = jax.nn.relu(layer("c2", c1))
    for name in ["c3", "c4", "c5", "reduce"]:
        h = jax.nn.relu(layer(name, h))
    up = jnp.repeat(jnp.repeat(h, 2, axis=2), 2, axis=3)
    h = jax.nn.relu(layer("c6", jnp.concatenate([up, c1], axis=1)))
    return layer("logits", h)


def loss(params, x, target):
    logp = jax.nn.log_softmax(forward(params, x), axis=1)
    return -jnp.mean(target * logp[:, 1] + (1.0 - target) * logp[:, 0])


def area(mask, height, width):
    """The fraction of each output cell a boolean mask covers."""
    image = Image.fromarray(mask.astype(np.float32), mode="F")
    return np.asarray(image.resize((width, height), Image.BOX), dtype=np.float32)


def load(folder):
    folder = pathlib.Path(folder)
    for path in sorted((folder / "images").glob("*.png")):
        rgb = np.asarray(Image.open(path).convert("RGB"))
        body = np.asarray(Image.open(folder / "body" / path.name))
        opening = np.asarray(Image.open(folder / "opening" / path.name))
        yield path.name, rgb, body, opening


def raw(rgb, size):
    """An image resized as cylrun resizes it, 0–1 scale, (3, H, W)."""
    return (ref.resize(rgb, *size) / 255.0).astype(np.float32).transpose(2, 0, 1)


def examples(folder, rng, crops):
    """The body network's (input, target) and the opening network's, from a labelled set."""
    body_x, body_t, open_x, open_t = [], [], [], []
    oh, ow = OPENING_INPUT[0] // 2, OPENING_INPUT[1] // 2
    for _, rgb, body, opening in load(folder):
        h, w = body.shape
        body_x.append(raw(rgb, BODY_INPUT))
        body_t.append(area(body > 0, BODY_INPUT[0] // 2, BODY_INPUT[1] // 2))
        for pipe in range(1, int(body.max()) + 1):
            ys, xs = np.nonzero(body == pipe)
            if len(xs) < MIN_AREA_PX:
                continue
            box = np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], dtype=np.float64)
            size = np.array([box[2] - box[0], box[3] - box[1]] * 2)
            for crop in range(crops):
                # A predicted body is never the true one: jitter every side but the first's.
                jitter = rng.normal(0.0, 0.06, 4) * size if crop else np.zeros(4)
                x0, y0, x1, y1 = np.round(box + jitter).astype(int)
                x0, y0 = max(x0, 0), max(y0, 0)
                x1, y1 = min(max(x1, x0 + 4), w), min(max(y1, y0 + 4), h)
                x, y, rw, rh = ref.enlarged((x0, y0, x1 - x0, y1 - y0), ROI_MARGIN, w, h)
                open_x.append(raw(rgb[y:y + rh, x:x + rw], OPENING_INPUT))
                open_t.append(area(opening[y:y + rh, x:x + rw] == pipe, oh, ow))
    return (np.stack(body_x), np.stack(body_t)), (np.stack(open_x), np.stack(open_t))


def augment(x, t, rng):
    """Gain, offset and colour cast, flips; normalized as cylrun normalizes."""
    n = len(x)
    gain = rng.uniform(0.7, 1.3, (n, 1, 1, 1)) * rng.uniform(0.9, 1.1, (n, 3, 1, 1))
    x = np.clip(x * gain + rng.uniform(-0.1, 0.1, (n, 1, 1, 1)), 0.0, 1.0)
    x = x + rng.normal(0.0, rng.uniform(0.0, 0.03), x.shape)
    flip = rng.random(n) < 0.5
    x[flip], t[flip] = x[flip][..., ::-1], t[flip][..., ::-1]
    flip = rng.random(n) < 0.5
    x[flip], t[flip] = x[flip][..., ::-1, :], t[flip][..., ::-1, :]
    mean, std = np.float32(MEAN[0]), np.float32(STD[0])
    return ((x - mean) / std).astype(np.float32), t.astype(np.float32)


def train(name, data, steps, batch, seed):
    x_all, t_all = data
    rng = np.random.default_rng(seed)
    params = init(seed)
    grad = jax.jit(jax.value_and_grad(loss))
    m = jax.tree_util.tree_map(jnp.zeros_like, params)
    v = jax.tree_util.tree_map(jnp.zeros_like, params)
    start = time.time()
    for step in range(1, steps + 1):
        pick = rng.integers(0, len(x_all), batch)
        x, t = augment(x_all[pick].copy(), t_all[pick].copy(), rng)
        value, g = grad(params, x, t)
        lr = 3e-3 * 0.5 * (1 + np.cos(np.pi * step / steps))
        m = jax.tree_util.tree_map(lambda m, g: 0.9 * m + 0.1 * g, m, g)
        v = jax.tree_util.tree_map(lambda v, g: 0.999 * v + 0.001 * g * g, v, g)
        params = jax.tree_util.tree_map(
            lambda p, m, v: p - lr * (m / (1 - 0.9**step)) / (jnp.sqrt(v / (1 - 0.999**step)) + 1e-8),
            params, m, v,
        )
        if step % 100 == 0 or step in (1, steps):
            print(f"{name}: step {step}/{steps}, loss {float(value):.4f}, {time.time() - start:.0f} s", flush=True)
    return params, time.time() - start


def export(params, size, path):
    """The network as ONNX operators, opset 13, float32."""
    spec = {name: (s, d) for name, _, _, s, d in LAYERS}
    inits, nodes = [], []

    def conv_node(name, x):
        w, b = (np.asarray(a, np.float32) for a in params[name])
        stride, dilation = spec[name]
        pad = dilation * (w.shape[2] // 2)
        inits.extend([numpy_helper.from_array(w, f"{name}.w"), numpy_helper.from_array(b, f"{name}.b")])
        nodes.append(helper.make_node(
            "Conv", [x, f"{name}.w", f"{name}.b"], [name], strides=[stride] * 2,
            dilations=[dilation] * 2, pads=[pad] * 4, kernel_shape=list(w.shape[2:]),
        ))
        return name

    def relu(x):
        nodes.append(helper.make_node("Relu", [x], [x + ".relu"]))
        return x + ".relu"

    c1 = relu(conv_node("c1", "image"))
    h = relu(conv_node("c2", c1))
    for name in ["c3", "c4", "c5", "reduce"]:
        h = relu(conv_node(name, h))
    inits.append(numpy_helper.from_array(np.array([1, 1, 2, 2], np.float32), "scales"))
    nodes.append(helper.make_node(
        "Resize", [h, "", "scales"], ["up"], mode="nearest",
        coordinate_transformation_mode="asymmetric", nearest_mode="floor",
    ))
    nodes.append(helper.make_node("Concat", ["up", c1], ["cat"], axis=1))
    conv_node("logits", relu(conv_node("c6", "cat")))
    height, width = size
    graph = helper.make_graph(
        nodes, path.stem,
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, height, width])],
        [helper.make_tensor_value_info("logits", TensorProto.FLOAT, [1, 2, height // 2, width // 2])],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)], producer_name="cylrun train_segmenter.py")
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, path)


def settings():
    model = lambda path, size: {  # noqa: E731
        "path": path, "input": list(size), "mean": MEAN, "std": STD, "threshold": 0.5,
        "output": {"format": "logits", "classes": 2, "class": 1},
    }
    return {
        "body": model("body.onnx", BODY_INPUT),
        "opening": model("opening.onnx", OPENING_INPUT),
        "min_area_px": MIN_AREA_PX,
        "roi_margin": ROI_MARGIN,
    }


def iou(a, b):
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 1.0


def validate(folder, out):
    """IoU per class of the exported models, run by onnxruntime through the two stages."""
    import onnxruntime

    sessions = {n: onnxruntime.InferenceSession(str(out / f"{n}.onnx")) for n in ["body", "opening"]}
    run = lambda name, x: sessions[name].run(None, {"image": x})  # noqa: E731
    s = settings()
    body_iou, opening_iou, times = [], [], []
    for _, rgb, body, opening in load(folder):
        start = time.time()
        pipes = ref.segment(rgb, s, run)
        times.append(time.time() - start)
        found_body = np.zeros(body.shape, bool)
        found_opening = np.zeros(body.shape, bool)
        for b, o, _ in pipes:
            found_body |= b
            found_opening |= o
        body_iou.append(iou(found_body, body > 0))
        opening_iou.append(iou(found_opening, opening > 0))
    return {
        "views": len(times),
        "body_iou_mean": float(np.mean(body_iou)),
        "opening_iou_mean": float(np.mean(opening_iou)),
        "opening_iou_p10": float(np.quantile(opening_iou, 0.1)),
        "onnxruntime_ms_per_view": 1000 * float(np.mean(times)),
    }


def model_card(out):
    """models/README.md from training.json: what the models are, what they saw, what they score."""
    card = json.loads((out / "training.json").read_text())
    v, nets = card["validation"], card["networks"]
    rows = "\n".join(
        f"| `{name}.onnx` | 1×3×{n['input'][0]}×{n['input'][1]} | 1×2×{n['input'][0] // 2}×{n['input'][1] // 2} | {n['parameters']:,} | {n['train_s']} s |"
        for name, n in nets.items()
    )
    fixture = card.get("fixture")
    fixture_note = (
        f"\n  ({card['images'] - fixture['views']} random fixtures, and {fixture['views']} views of `{fixture['spec']}`'s own fixture\n"
        f"  from random viewpoints, `--fixture --seed {fixture['seed']}`: the models have seen that fixture, not from\n"
        f"  the mission's postures)"
        if fixture else ""
    )
    (out / "README.md").write_text(f"""# cylrun's segmentation models (model card)

Two networks for cylrun's two-stage segmenter (README, "Segmentation from the RGB image"):
`body.onnx` finds every pipe's body in the whole image, `opening.onnx` finds the opening in one
body's region of interest. `segmenter.json` is the settings file `cylrun perceive --segmenter`
takes; a mission names the models in `perception.segmenter`.

| model | input | output (logits: background, class) | parameters | training time (2 cores) |
|---|---|---|---:|---:|
{rows}

- **Architecture:** a fully convolutional encoder–decoder: two stride-2 3×3 convolutions
  (16, 24 channels), three 3×3 convolutions at 1/4 resolution with dilations 1, 2, 4, a 1×1
  reduction, ×2 nearest upsampling concatenated with the first layer, a 3×3 convolution and
  1×1 logits at half the input's resolution. ONNX opset 13, float32.
- **Input:** RGB resized by bilinear sampling at pixel centres, values / 255 (mean 0, std 1).
- **Training data:** {card['images']} views rendered by `cylrun render --dataset … --seed {card['seed']}`{fixture_note}
  (random fixtures of 1–5 pipes, boards, tables, walls, distractors and occluders, random
  camera distance, angle and roll, random light; the simulated D435i colour stream's noise
  and sRGB response), {card['opening_crops']} opening crops from them (each pipe's true box, and
  twice jittered by 6 % of its size per side, enlarged by the 15 % margin). Augmented with
  gain, offset, colour cast, noise and flips. Soft targets: the fraction of each output cell
  the label covers.
- **Training:** Adam, learning rate 3·10⁻³ with cosine decay, {card['steps']} steps per network
  (batches of 12 images, 32 crops), jax on the CPU, seed {card['seed']}.
- **Validation** ({v['views']} views from another seed, `{v['set']}`, run by onnxruntime
  through both stages): body IoU {v['body_iou_mean']:.3f} mean, opening IoU {v['opening_iou_mean']:.3f}
  mean ({v['opening_iou_p10']:.3f} at the 10th percentile); a view without any pipe counts 1 when
  nothing is found. {v['onnxruntime_ms_per_view']:.0f} ms per view in onnxruntime.
- **Limits:** trained on renders only, never on a real camera's images; pipes of one look
  (grey, a white end face); it does not say which pipe is which target.

Reproduce: `target/train-venv/bin/python tools/train_segmenter.py{card.get('arguments', '')} --out models` (README,
"Retraining the segmenter").
""")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=pathlib.Path, help="a labelled set (rendered when absent)")
    parser.add_argument("--validation", type=pathlib.Path, help="a labelled set to measure on")
    parser.add_argument("--cylrun", default="target/release/cylrun")
    parser.add_argument("--views", type=int, default=600, help="views to render for training")
    parser.add_argument("--seed", type=int, default=1, help="seed of the rendered training set")
    parser.add_argument("--fixture", type=pathlib.Path, help="a spec whose own fixture to render too (render --fixture)")
    parser.add_argument("--fixture-views", type=int, default=300)
    parser.add_argument("--fixture-seed", type=int, default=11)
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("models"))
    parser.add_argument("--card", action="store_true", help="only write the model card from training.json")
    args = parser.parse_args()
    if args.card:
        model_card(args.out)
        return
    work = pathlib.Path("target/segmenter-data")
    if args.data is None:
        args.data = work / f"train-{args.seed}"
        subprocess.run([args.cylrun, "render", "--dataset", str(args.views), "--seed", str(args.seed), "--out", str(args.data)], check=True)
    if args.fixture is not None:
        fixture = work / f"fixture-{args.fixture.stem}-{args.fixture_seed}"
        subprocess.run([args.cylrun, "render", str(args.fixture), "--dataset", str(args.fixture_views), "--fixture",
                        "--seed", str(args.fixture_seed), "--out", str(fixture)], check=True)
        mixed = work / f"{args.data.name}+{fixture.name}"
        for folder in ["images", "body", "opening"]:
            (mixed / folder).mkdir(parents=True, exist_ok=True)
            for prefix, source in [("", args.data), ("f", fixture)]:
                for path in (source / folder).glob("*.png"):
                    (mixed / folder / f"{prefix}{path.name}").write_bytes(path.read_bytes())
        args.data = mixed
    if args.validation is None:
        args.validation = work / f"validation-{args.seed + 1000}"
        subprocess.run([args.cylrun, "render", "--dataset", "100", "--seed", str(args.seed + 1000), "--out", str(args.validation)], check=True)
    rng = np.random.default_rng(args.seed)
    body_data, opening_data = examples(args.data, rng, crops=3)
    print(f"{len(body_data[0])} images, {len(opening_data[0])} opening crops", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    card = {"training_set": str(args.data), "seed": args.seed, "images": len(body_data[0]),
            "opening_crops": len(opening_data[0]), "steps": args.steps, "networks": {}}
    if args.fixture is not None:
        card["fixture"] = {"spec": str(args.fixture), "views": args.fixture_views, "seed": args.fixture_seed}
        card["arguments"] = f" --fixture {args.fixture}"
    for name, data, size, batch in [("body", body_data, BODY_INPUT, 12), ("opening", opening_data, OPENING_INPUT, 32)]:
        params, seconds = train(name, data, args.steps, batch, args.seed)
        export(params, size, args.out / f"{name}.onnx")
        count = sum(int(np.prod(a.shape)) for wb in params.values() for a in wb)
        card["networks"][name] = {"input": list(size), "parameters": count, "train_s": round(seconds)}
    card["validation"] = {"set": str(args.validation), **validate(args.validation, args.out)}
    (args.out / "segmenter.json").write_text(json.dumps(settings(), indent=2) + "\n")
    (args.out / "training.json").write_text(json.dumps(card, indent=2) + "\n")
    model_card(args.out)
    print(json.dumps(card, indent=2))


if __name__ == "__main__":
    main()
