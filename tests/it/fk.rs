//! Forward kinematics and the Jacobian against Pinocchio's reference vectors
//! (`tests/fixtures/piper_fk_vectors.json`), and the Jacobian against finite differences.

use cylrun::robot::{Chain, Iso, fk_frames, fk_tip, jacobian, load_chain};
use nalgebra::{Vector3, Vector6};
use proptest::prelude::*;
use serde_json::Value;

use super::common::at;

fn piper() -> Chain {
    load_chain(&at("robots/piper/piper.urdf"), "base_link", "link6").expect("piper loads")
}

fn cases() -> Vec<(Vec<f64>, Value)> {
    let text =
        std::fs::read_to_string(at("tests/fixtures/piper_fk_vectors.json")).expect("fixture");
    let doc: Value = serde_json::from_str(&text).expect("json");
    let mut out: Vec<(Vec<f64>, Value)> = doc["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .map(|c| {
            (
                serde_json::from_value(c["q"].clone()).expect("q"),
                c.clone(),
            )
        })
        .collect();
    for (_, c) in doc["special"].as_object().expect("special") {
        out.push((
            serde_json::from_value(c["q"].clone()).expect("q"),
            c.clone(),
        ));
    }
    out
}

#[test]
fn fk_matches_pinocchio_reference_vectors() {
    let chain = piper();
    let all = cases();
    assert_eq!(all.len(), 54);
    for (q, case) in all {
        let pose = fk_tip(&chain, &q).to_homogeneous();
        let t: Vec<Vec<f64>> = serde_json::from_value(case["T"].clone()).expect("T");
        for r in 0..4 {
            for c in 0..4 {
                // Translations to 1e-9 m; rotation entries to 1e-9 (≈ rad for small errors).
                assert!(
                    (pose[(r, c)] - t[r][c]).abs() < 1e-9,
                    "q {q:?} T[{r}][{c}]: {} vs {}",
                    pose[(r, c)],
                    t[r][c]
                );
            }
        }
    }
}

#[test]
fn jacobian_matches_pinocchio_reference_vectors() {
    let chain = piper();
    let mut frames = vec![Iso::identity(); chain.dof() + 1];
    let mut columns = vec![Vector6::zeros(); chain.dof()];
    for (q, case) in cases() {
        fk_frames(&chain, &q, &mut frames);
        let tip = frames[chain.dof()] * chain.last_from_tip;
        jacobian(&chain, &frames, &tip.translation.vector, &mut columns);
        let j: Vec<Vec<f64>> = serde_json::from_value(case["jacobian"].clone()).expect("J");
        for (row, values) in j.iter().enumerate() {
            for (col, expected) in values.iter().enumerate() {
                let got = columns[col][row];
                assert!(
                    (got - expected).abs() < 1e-9,
                    "q {q:?} J[{row}][{col}]: {got} vs {expected}"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    #[test]
    fn jacobian_matches_finite_differences(
        q in proptest::collection::vec(-1.2f64..1.2, 6),
        offset in proptest::array::uniform3(-0.1f64..0.1),
    ) {
        // A point fixed to the last frame (like the camera centre), not only its origin.
        let chain = piper();
        let point_in_last = Iso::translation(offset[0], offset[1], offset[2]);
        let mut frames = vec![Iso::identity(); chain.dof() + 1];
        fk_frames(&chain, &q, &mut frames);
        let p = (frames[chain.dof()] * point_in_last).translation.vector;
        let mut columns = vec![Vector6::zeros(); chain.dof()];
        jacobian(&chain, &frames, &p, &mut columns);
        let h = 1e-6;
        for i in 0..chain.dof() {
            let mut plus = q.clone();
            plus[i] += h;
            let mut minus = q.clone();
            minus[i] -= h;
            let at_q = |v: &[f64]| {
                let mut f = vec![Iso::identity(); chain.dof() + 1];
                fk_frames(&chain, v, &mut f);
                f[chain.dof()] * point_in_last
            };
            let (a, b) = (at_q(&plus), at_q(&minus));
            let dv = (a.translation.vector - b.translation.vector) / (2.0 * h);
            // vee((R − Rᵀ)/2) = sin θ k: exact to O(θ³), unlike acos-based logs near identity.
            let r = (a.rotation * b.rotation.inverse()).into_inner();
            let dr = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)])
                / 2.0
                / (2.0 * h);
            let expected = Vector6::new(dv.x, dv.y, dv.z, dr.x, dr.y, dr.z);
            prop_assert!((columns[i] - expected).norm() < 1e-6, "joint {i}: {:?} vs {expected:?}", columns[i]);
        }
    }
}

#[test]
fn chain_carries_the_camera_and_gripper_bodies_on_the_flange() {
    let chain = piper();
    assert_eq!(
        chain.joint_names(),
        ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6"]
    );
    let on_flange: Vec<&str> = chain
        .bodies
        .iter()
        .filter(|b| b.frame == chain.dof())
        .map(|b| b.link.as_str())
        .collect();
    for link in ["link6", "gripper_base", "gripper_fingers", "camera_link"] {
        assert!(
            on_flange.contains(&link),
            "{link} rides on link6: {on_flange:?}"
        );
    }
    let (frame, pose) = chain
        .link("camera_color_optical_frame")
        .expect("optical frame");
    assert_eq!(frame, chain.dof());
    // The optical axis is the approach axis of the flange.
    let z = pose.rotation * Vector3::z();
    assert!((z - Vector3::z()).norm() < 1e-12);
}
