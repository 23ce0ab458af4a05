//! The learned segmentation front end (`cylrun::segment`) on ONNX models written here from
//! tract-onnx's protobuf types: 1 × 1 convolutions whose logits pick the colours a test image
//! is drawn in, so the masks it must give are known. Two bodies and a speck; the speck is below
//! the minimum area. Then models whose shapes disagree with their settings, a missing file, and
//! settings that cannot work.

use std::path::{Path, PathBuf};

use super::common::scratch;
use cylrun::segment::{SegmentError, Segmenter};
use cylrun::settings::{ModelSettings, OutputLayout, Resize, SegmenterSettings};
use image::{GrayImage, Rgb, RgbImage};
use prost::Message;
use tract_onnx::pb::tensor_shape_proto::{Dimension, dimension};
use tract_onnx::pb::{
    AttributeProto, GraphProto, ModelProto, NodeProto, OperatorSetIdProto, TensorProto,
    TensorShapeProto, TypeProto, ValueInfoProto, attribute_proto, type_proto,
};

const FLOAT: i32 = 1;

pub(super) fn value(name: &str, dims: &[Option<i64>]) -> ValueInfoProto {
    let dim = |d: &Option<i64>| Dimension {
        value: Some(match d {
            Some(n) => dimension::Value::DimValue(*n),
            None => dimension::Value::DimParam("n".into()),
        }),
        ..Default::default()
    };
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            value: Some(type_proto::Value::TensorType(type_proto::Tensor {
                elem_type: FLOAT,
                shape: Some(TensorShapeProto {
                    dim: dims.iter().map(dim).collect(),
                }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

pub(super) fn tensor(name: &str, dims: &[i64], data: Vec<f32>) -> TensorProto {
    TensorProto {
        name: name.into(),
        dims: dims.to_vec(),
        data_type: FLOAT,
        float_data: data,
        ..Default::default()
    }
}

pub(super) fn ints(name: &str, values: &[i64]) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: attribute_proto::AttributeType::Ints as i32,
        ints: values.to_vec(),
        ..Default::default()
    }
}

/// A model: per class, logit = w · (r, g, b) + b over the normalized input (a 1 × 1
/// convolution), then a 2 × 2 average pool when `pool`; its input declared as `input`.
fn write_model(
    dir: &Path,
    name: &str,
    input: [Option<i64>; 4],
    classes: &[([f32; 3], f32)],
    pool: bool,
) -> PathBuf {
    let c = classes.len() as i64;
    let weights = classes.iter().flat_map(|(w, _)| *w).collect();
    let biases = classes.iter().map(|(_, b)| *b).collect();
    let conv_out = if pool { "conv" } else { "logits" };
    let mut node = vec![NodeProto {
        input: vec!["image".into(), "w".into(), "b".into()],
        output: vec![conv_out.into()],
        op_type: "Conv".into(),
        ..Default::default()
    }];
    if pool {
        node.push(NodeProto {
            input: vec!["conv".into()],
            output: vec!["logits".into()],
            op_type: "AveragePool".into(),
            attribute: vec![ints("kernel_shape", &[2, 2]), ints("strides", &[2, 2])],
            ..Default::default()
        });
    }
    let graph = GraphProto {
        name: name.into(),
        node,
        initializer: vec![
            tensor("w", &[c, 3, 1, 1], weights),
            tensor("b", &[c], biases),
        ],
        input: vec![value("image", &input)],
        output: vec![value("logits", &[Some(1), Some(c), None, None])],
        ..Default::default()
    };
    write_graph(&dir.join(format!("{name}.onnx")), graph)
}

/// Writes `graph` as an ONNX model (IR 7, opset 13) to `path`.
pub(super) fn write_graph(path: &Path, graph: GraphProto) -> PathBuf {
    let model = ModelProto {
        ir_version: 7,
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: 13,
        }],
        graph: Some(graph),
        ..Default::default()
    };
    std::fs::write(path, model.encode_to_vec()).expect("the model is written");
    path.to_owned()
}

const GREY: Rgb<u8> = Rgb([128, 128, 128]);
const BODY: Rgb<u8> = Rgb([200, 40, 40]);
const OPENING: Rgb<u8> = Rgb([90, 0, 0]);
const CENTRES: [(f64, f64); 2] = [(45.0, 60.0), (115.0, 60.0)];
const BODY_R: f64 = 25.0;
const OPENING_R: f64 = 12.0;

fn inside(x: u32, y: u32, (cx, cy): (f64, f64), r: f64) -> bool {
    (f64::from(x) - cx).hypot(f64::from(y) - cy) <= r
}

/// Two pipes seen end on (a red body, a dark opening), and a 3 × 3 red speck.
fn scene() -> RgbImage {
    RgbImage::from_fn(160, 120, |x, y| {
        if CENTRES.iter().any(|&c| inside(x, y, c, OPENING_R)) {
            OPENING
        } else if CENTRES.iter().any(|&c| inside(x, y, c, BODY_R)) || (x < 3 && y < 3) {
            BODY
        } else {
            GREY
        }
    })
}

pub(super) fn iou(mask: &GrayImage, truth: impl Fn(u32, u32) -> bool) -> f64 {
    let (mut both, mut either) = (0, 0);
    for (x, y, p) in mask.enumerate_pixels() {
        let (m, t) = (p[0] > 0, truth(x, y));
        both += usize::from(m && t);
        either += usize::from(m || t);
    }
    both as f64 / either as f64
}

/// The body model: class 1 where red outweighs blue (bodies and openings), on a half-size
/// input; the opening model: class 1 where the region is dark, pooled to a quarter of its
/// input.
fn settings(dir: &Path, body_classes: &[([f32; 3], f32)]) -> SegmenterSettings {
    let any = [Some(1), Some(3), None, None];
    let body = write_model(dir, "body", any, body_classes, false);
    let dark = [([0.0; 3], 0.0), ([-20.0 / 3.0; 3], 5.0)];
    let opening = write_model(
        dir,
        "opening",
        [Some(1), Some(3), Some(32), Some(32)],
        &dark,
        true,
    );
    let model = |path: PathBuf, input: [u32; 2], classes: usize| ModelSettings {
        path,
        input: Some(input),
        mean: [0.0; 3],
        std: [1.0; 3],
        resize: Resize::Stretch,
        threshold: 0.5,
        output: OutputLayout::Logits {
            classes: classes as u32,
            class: classes as u32 - 1,
        },
    };
    SegmenterSettings {
        body: model(body, [60, 80], body_classes.len()),
        opening: model(opening, [32, 32], 2),
        min_area_px: 200,
        roi_margin: 0.15,
    }
}

/// The message of an error that must be an output shape mismatch.
pub(super) fn output_misfit(error: SegmentError) -> String {
    let message = error.to_string();
    assert!(
        matches!(error, SegmentError::Shape { what: "output", .. }),
        "{message}"
    );
    message
}

const RED_OVER_BLUE: ([f32; 3], f32) = ([10.0, 0.0, -10.0], -2.0);

#[test]
fn two_stage_segmentation_finds_each_body_and_its_opening() {
    let dir = scratch("segment-two_stage");
    let settings = settings(&dir, &[([0.0; 3], 0.0), RED_OVER_BLUE]);
    let segmenter = Segmenter::load(&settings, Path::new("/")).expect("the models load");
    let found = segmenter.segment(&scene()).expect("the models run");
    assert_eq!(
        found.len(),
        2,
        "two bodies; the speck is below the minimum area"
    );
    for (pipe, &centre) in found.iter().zip(&CENTRES) {
        let body = iou(&pipe.body, |x, y| inside(x, y, centre, BODY_R));
        let opening = iou(&pipe.opening, |x, y| inside(x, y, centre, OPENING_R));
        assert!(body > 0.94, "body IoU {body:.3} at {centre:?}");
        assert!(opening > 0.9, "opening IoU {opening:.3} at {centre:?}");
        let roi = pipe.roi;
        let in_roi = |x: u32, y: u32| {
            (roi.x..roi.x + roi.width).contains(&x) && (roi.y..roi.y + roi.height).contains(&y)
        };
        assert!(
            pipe.opening
                .enumerate_pixels()
                .all(|(x, y, p)| p[0] == 0 || in_roi(x, y)),
            "the opening mask stays in its region of interest"
        );
        let (cx, cy) = centre;
        assert!(in_roi((cx - BODY_R) as u32, cy as u32) && in_roi((cx + BODY_R) as u32, cy as u32));
    }
}

#[test]
fn one_class_logits_are_read_through_the_logistic_function() {
    // softmax([0, z]) is the logistic function of z: the same masks either way.
    let two = scratch("segment-two_classes");
    let one = scratch("segment-one_class");
    let with_two = Segmenter::load(
        &settings(&two, &[([0.0; 3], 0.0), RED_OVER_BLUE]),
        Path::new("/"),
    );
    let with_one = Segmenter::load(&settings(&one, &[RED_OVER_BLUE]), Path::new("/"));
    let (a, b) = (with_two.expect("loads"), with_one.expect("loads"));
    let (a, b) = (
        a.segment(&scene()).expect("runs"),
        b.segment(&scene()).expect("runs"),
    );
    assert_eq!(a.len(), b.len());
    for (a, b) in a.iter().zip(&b) {
        assert!(a.body == b.body && a.roi == b.roi);
    }
}

#[test]
fn a_model_whose_shapes_disagree_with_its_settings_is_an_error_naming_both() {
    let dir = scratch("segment-shapes");
    let mut wrong_input = settings(&dir, &[([0.0; 3], 0.0), RED_OVER_BLUE]);
    wrong_input.opening.input = Some([48, 48]);
    let error = Segmenter::load(&wrong_input, Path::new("/")).expect_err("an error");
    assert!(
        matches!(error, SegmentError::Shape { what: "input", .. }),
        "{error}"
    );
    let message = error.to_string();
    assert!(
        message.contains("1×3×32×32") && message.contains("1×3×48×48"),
        "{message}"
    );

    let mut wrong_classes = settings(&dir, &[([0.0; 3], 0.0), RED_OVER_BLUE]);
    wrong_classes.body.output = OutputLayout::Logits {
        classes: 3,
        class: 1,
    };
    let error = Segmenter::load(&wrong_classes, Path::new("/")).expect_err("an error");
    let message = output_misfit(error);
    assert!(
        message.contains("1×2×60×80") && message.contains("3 classes"),
        "{message}"
    );
}

#[test]
fn a_missing_model_is_an_error_naming_its_path() {
    let dir = scratch("segment-missing");
    let mut missing = settings(&dir, &[([0.0; 3], 0.0), RED_OVER_BLUE]);
    missing.body.path = dir.join("no_such_model.onnx");
    let error = Segmenter::load(&missing, Path::new("/")).expect_err("an error");
    assert!(matches!(error, SegmentError::Load { .. }));
    assert!(error.to_string().contains("no_such_model.onnx"), "{error}");
}

#[test]
fn settings_that_cannot_work_are_problems_at_their_fields() {
    let dir = scratch("segment-problems");
    let mut bad = settings(&dir, &[([0.0; 3], 0.0), RED_OVER_BLUE]);
    bad.body.output = OutputLayout::Logits {
        classes: 2,
        class: 2,
    };
    bad.body.threshold = 1.0;
    bad.opening.std = [1.0, 0.0, 1.0];
    bad.opening.input = Some([0, 32]);
    bad.roi_margin = f64::NAN;
    let fields: Vec<String> = bad
        .validate()
        .into_vec()
        .into_iter()
        .map(|p| p.field)
        .collect();
    assert_eq!(
        fields,
        [
            "body/threshold",
            "body/output/class",
            "opening/input/0",
            "opening/std/1",
            "roi_margin"
        ]
    );
    assert!(
        settings(&dir, &[RED_OVER_BLUE])
            .validate()
            .into_vec()
            .is_empty()
    );
}
