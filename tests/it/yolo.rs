//! YOLOv8-seg's instance output and letterboxed input (`format: yolov8_seg`, `resize:
//! letterbox`) on an ONNX graph of that layout written here from tract-onnx's protobuf types.
//! Its prototypes come from the image (prototype 0 is high where the image is dark: 5 − 10 R),
//! its candidates are constants, so the masks it must give are known: candidate 0 and 2 frame
//! the two dark discs of a 640 × 480 image letterboxed into 320 × 320 (scale ½, 40 px of grey
//! above and below); candidate 1 overlaps 0 and scores less (suppressed); 3 scores below the
//! threshold; 4 and 5 are of the other class.

use std::path::{Path, PathBuf};

use super::common::scratch;
use super::segment::{ints, iou, output_misfit, tensor, value, write_graph};
use cylrun::segment::{Model, Segmenter};
use cylrun::settings::{ModelSettings, OutputLayout, Resize, SegmenterSettings};
use image::{Rgb, RgbImage};
use tract_onnx::pb::{GraphProto, NodeProto, attribute_proto};

const SIDE: i64 = 320;
const COEFFICIENTS: usize = 4;
/// Per candidate: box centre x, y, width, height (input px), the two classes' scores, the
/// mask coefficients.
const CANDIDATES: [[f32; 10]; 6] = [
    [100.0, 130.0, 100.0, 100.0, 0.90, 0.01, 1.0, 0.0, 0.0, 0.0],
    [102.0, 128.0, 100.0, 100.0, 0.80, 0.01, 1.0, 0.0, 0.0, 0.0],
    [230.0, 190.0, 100.0, 100.0, 0.85, 0.02, 1.0, 0.0, 0.0, 0.0],
    [300.0, 60.0, 20.0, 20.0, 0.20, 0.01, 0.0, 10.0, 0.0, 0.0],
    [160.0, 160.0, 320.0, 320.0, 0.05, 0.95, 1.0, 0.0, 0.0, 0.0],
    [230.0, 190.0, 100.0, 100.0, 0.30, 0.60, 0.0, 1.0, 0.0, 0.0],
];
/// The discs in the 640 × 480 image: centre, radius, px.
const DISCS: [((f64, f64), f64); 2] = [((200.0, 180.0), 80.0), ((460.0, 300.0), 80.0)];

fn write_yolo(dir: &Path) -> PathBuf {
    write_yolo_as(dir, false)
}

/// The graph with output 0 as Ultralytics exports it, `[1, 4 + C + M, N]`, or with the
/// candidates first, `[1, N, 4 + C + M]` (`candidates_first`).
fn write_yolo_as(dir: &Path, candidates_first: bool) -> PathBuf {
    let m = COEFFICIENTS as i64;
    let mut weights = vec![0.0; COEFFICIENTS * 3];
    weights[0] = -10.0;
    let mut biases = vec![0.0; COEFFICIENTS];
    (biases[0], biases[1]) = (5.0, 1.0);
    let rows = CANDIDATES[0].len();
    // Ultralytics' output 0 is [1, rows, candidates]: the table above, transposed.
    let (table, shape): (Vec<f32>, _) = if candidates_first {
        let table = CANDIDATES.iter().flatten().copied().collect();
        (table, [1, CANDIDATES.len() as i64, rows as i64])
    } else {
        let table = (0..rows)
            .flat_map(|r| CANDIDATES.iter().map(move |c| c[r]))
            .collect();
        (table, [1, rows as i64, CANDIDATES.len() as i64])
    };
    let constant = tensor("table", &shape, table);
    let node = vec![
        NodeProto {
            input: vec!["image".into()],
            output: vec!["pooled".into()],
            op_type: "AveragePool".into(),
            attribute: vec![ints("kernel_shape", &[4, 4]), ints("strides", &[4, 4])],
            ..Default::default()
        },
        NodeProto {
            input: vec!["pooled".into(), "w".into(), "b".into()],
            output: vec!["output1".into()],
            op_type: "Conv".into(),
            ..Default::default()
        },
        NodeProto {
            output: vec!["output0".into()],
            op_type: "Constant".into(),
            attribute: vec![tract_onnx::pb::AttributeProto {
                name: "value".into(),
                r#type: attribute_proto::AttributeType::Tensor as i32,
                t: Some(constant),
                ..Default::default()
            }],
            ..Default::default()
        },
    ];
    let graph = GraphProto {
        name: "yolov8_seg".into(),
        node,
        initializer: vec![
            tensor("w", &[m, 3, 1, 1], weights),
            tensor("b", &[m], biases),
        ],
        input: vec![value("image", &[Some(1), Some(3), Some(SIDE), Some(SIDE)])],
        output: vec![
            value("output0", &shape.map(Some)),
            value(
                "output1",
                &[Some(1), Some(m), Some(SIDE / 4), Some(SIDE / 4)],
            ),
        ],
        ..Default::default()
    };
    let name = if candidates_first {
        "yolov8_seg_candidates_first.onnx"
    } else {
        "yolov8_seg.onnx"
    };
    write_graph(&dir.join(name), graph)
}

fn yolo(path: &Path, class: u32) -> ModelSettings {
    ModelSettings {
        path: path.to_owned(),
        input: None,
        mean: [0.0; 3],
        std: [1.0; 3],
        resize: Resize::Letterbox,
        threshold: 0.5,
        output: OutputLayout::Yolov8Seg {
            classes: 2,
            class,
            score_min: 0.25,
            nms_iou: 0.7,
        },
    }
}

fn in_disc(x: u32, y: u32, ((cx, cy), r): ((f64, f64), f64)) -> bool {
    (f64::from(x) + 0.5 - cx).hypot(f64::from(y) + 0.5 - cy) <= r
}

/// Two dark discs on a light grey.
fn scene() -> RgbImage {
    RgbImage::from_fn(640, 480, |x, y| {
        if DISCS.iter().any(|&d| in_disc(x, y, d)) {
            Rgb([40, 40, 40])
        } else {
            Rgb([200, 200, 200])
        }
    })
}

#[test]
fn yolov8_seg_instances_are_kept_suppressed_and_cropped_as_ultralytics_does() {
    let dir = scratch("yolo-instances");
    let model = Model::load(&yolo(&write_yolo(&dir), 0), Path::new("/")).expect("loads");
    let masks = model.masks(&scene()).expect("runs");
    assert_eq!(
        masks.len(),
        2,
        "candidates 0 and 2; 1 is suppressed, 3 below the score, 4 and 5 of the other class"
    );
    for (mask, (&disc, candidate)) in masks.iter().zip(DISCS.iter().zip([0, 2])) {
        let found = iou(mask, |x, y| in_disc(x, y, disc));
        assert!(found > 0.97, "IoU {found:.3} with the disc at {:?}", disc.0);
        // The box, back in the image: (input − padding) / scale.
        let [cx, cy, w, h] = [0, 1, 2, 3].map(|i| f64::from(CANDIDATES[candidate][i]));
        let (x0, x1) = ((cx - w / 2.0) * 2.0, (cx + w / 2.0) * 2.0);
        let (y0, y1) = ((cy - h / 2.0 - 40.0) * 2.0, (cy + h / 2.0 - 40.0) * 2.0);
        let outside = mask.enumerate_pixels().filter(|(x, y, p)| {
            let (u, v) = (f64::from(*x) + 0.5, f64::from(*y) + 0.5);
            p[0] > 0 && !((x0..x1).contains(&u) && (y0..y1).contains(&v))
        });
        assert_eq!(
            outside.count(),
            0,
            "candidate {candidate}'s mask stays in its box"
        );
    }
}

#[test]
fn yolov8_seg_candidates_first_give_the_same_masks() {
    let dir = scratch("yolo-candidates-first");
    let masks = |path: PathBuf| {
        let model = Model::load(&yolo(&path, 0), Path::new("/")).expect("loads");
        model.masks(&scene()).expect("runs")
    };
    let (usual, first) = (
        masks(write_yolo_as(&dir, false)),
        masks(write_yolo_as(&dir, true)),
    );
    assert_eq!(
        first.len(),
        2,
        "candidates 0 and 2, as in Ultralytics' layout"
    );
    assert!(usual == first, "the same masks, pixel for pixel");
}

#[test]
fn a_two_stage_segmenter_runs_on_yolov8_seg_models() {
    let dir = scratch("yolo-segmenter");
    let path = write_yolo(&dir);
    let settings = SegmenterSettings {
        body: yolo(&path, 0),
        opening: yolo(&path, 1),
        min_area_px: 200,
        roi_margin: 0.15,
    };
    let segmenter = Segmenter::load(&settings, Path::new("/")).expect("loads");
    let pipes = segmenter.segment(&scene()).expect("runs");
    assert_eq!(pipes.len(), 2);
    for (pipe, &disc) in pipes.iter().zip(&DISCS) {
        let body = iou(&pipe.body, |x, y| in_disc(x, y, disc));
        // The opening model's first instance (candidate 4) spans its whole region.
        let opening = iou(&pipe.opening, |x, y| in_disc(x, y, disc));
        assert!(body > 0.97 && opening > 0.95, "{body:.3}, {opening:.3}");
    }
}

#[test]
fn a_yolov8_seg_model_of_other_classes_is_an_error_naming_both_layouts() {
    let dir = scratch("yolo-shapes");
    let mut three = yolo(&write_yolo(&dir), 0);
    three.output = OutputLayout::Yolov8Seg {
        classes: 3,
        class: 0,
        score_min: 0.25,
        nms_iou: 0.7,
    };
    let message = output_misfit(Model::load(&three, Path::new("/")).expect_err("an error"));
    assert!(
        message.contains("1×10×6 and 1×4×80×80") && message.contains("1×(4+3+M)×N or 1×N×(4+3+M)"),
        "{message}"
    );
    // The YOLOv8-seg graph read as logits: its first output is not [1, C, h, w].
    let mut logits = yolo(&write_yolo(&dir), 0);
    logits.output = OutputLayout::Logits {
        classes: 2,
        class: 1,
    };
    let error = Model::load(&logits, Path::new("/")).expect_err("an error");
    assert!(error.to_string().contains("1×10×6"), "{error}");
}
