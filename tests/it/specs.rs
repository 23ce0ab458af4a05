//! The mission DSL end to end through the real binary: every shipped spec validates, every
//! malformed spec fails with exit 2 and a message at the right line and column, the
//! checked-in schemas equal the generated ones.

use std::path::Path;

use proptest::prelude::*;

use super::common::{at, cylrun, scratch, stderr, stdout};

fn yaml_files(dir: &str) -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(at(dir))
        .expect("folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .map(|p| {
            format!(
                "{dir}/{}",
                p.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default()
            )
        })
        .collect();
    files.sort();
    files
}

#[test]
fn every_shipped_spec_and_platform_validates() {
    let mut files = yaml_files("specs");
    files.extend(yaml_files("robots/platforms"));
    assert!(files.len() >= 6, "{files:?}");
    let args: Vec<&str> = std::iter::once("validate")
        .chain(files.iter().map(String::as_str))
        .collect();
    let out = cylrun(&args);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(
        stdout(&out)
            .lines()
            .filter(|l| l.starts_with("ok "))
            .count(),
        files.len()
    );
}

#[test]
fn every_shipped_spec_names_the_schema_for_editors() {
    for file in yaml_files("specs") {
        let text = std::fs::read_to_string(at(&file)).expect("spec");
        assert!(
            text.lines().next().is_some_and(
                |l| l == "# yaml-language-server: $schema=../schemas/mission.schema.json"
            ),
            "{file} lacks the schema modeline"
        );
    }
}

#[test]
fn malformed_specs_fail_with_exit_2_at_the_offending_node() {
    let files = yaml_files("tests/fixtures/invalid");
    assert!(files.len() >= 10);
    for file in files {
        let out = cylrun(&["validate", &file]);
        assert_eq!(out.status.code(), Some(2), "{file}: {}", stderr(&out));
        let name = Path::new(&file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        insta::assert_snapshot!(format!("invalid_{name}"), stderr(&out));
    }
}

#[test]
fn errors_render_as_json_and_github_annotations() {
    let file = "tests/fixtures/invalid/diameter_order.yaml";
    let json = cylrun(&["validate", "--message-format", "json", file]);
    assert_eq!(json.status.code(), Some(2));
    let errors: serde_json::Value = serde_json::from_str(&stderr(&json)).expect("json errors");
    assert_eq!(errors[0]["kind"], "diameter_order");
    assert_eq!(errors[0]["line"], 6);
    assert_eq!(errors[0]["column"], 31);
    assert_eq!(errors[0]["pointer"], "/targets/0/cavity/inner_diameter");

    let github = cylrun(&["validate", "--message-format", "github", file]);
    assert_eq!(github.status.code(), Some(2));
    let line = stderr(&github);
    assert!(
        line.starts_with(&format!(
            "::error file={file},line=6,col=31,title=cylrun::dsl::diameter_order::"
        )),
        "{line}"
    );
}

#[test]
fn a_missing_spec_is_an_error_that_names_the_path() {
    let out = cylrun(&["validate", "specs/does_not_exist.yaml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("cannot read `specs/does_not_exist.yaml`"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn several_files_report_every_error_together() {
    let out = cylrun(&[
        "validate",
        "specs/minimal.yaml",
        "tests/fixtures/invalid/zero_axis.yaml",
        "tests/fixtures/invalid/unknown_posture.yaml",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("zero_axis.yaml:8:62"), "{err}");
    assert!(err.contains("unknown_posture.yaml:5:10"), "{err}");
}

#[test]
fn checked_in_schemas_equal_the_generated_ones() {
    let out = cylrun(&["schema", "--check", "--out", "schemas"]);
    assert_eq!(out.status.code(), Some(0), "schema drift: {}", stderr(&out));
    // And the check can fail: a stale file is reported.
    let dir = scratch("specs-schema");
    std::fs::write(dir.join("mission.schema.json"), "{}").expect("write");
    let stale = cylrun(&["schema", "--check", "--out", &dir.display().to_string()]);
    assert_eq!(stale.status.code(), Some(1));
    assert!(stderr(&stale).contains("mission.schema.json"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]
    /// Never a panic, on any input: mangled versions of a real spec load to an error or a mission.
    #[test]
    fn mangled_specs_never_panic(cut in 0usize..2000, insert in "[ -~\n]{0,12}") {
        let text = std::fs::read_to_string(at("specs/astm_bottom.yaml")).expect("spec");
        let cut = cut.min(text.len());
        let cut = (0..=cut).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
        let mangled = format!("{}{insert}{}", &text[..cut], &text[cut..]);
        let dir = scratch("specs-files");
        let path = dir.join("mangled.yaml");
        std::fs::write(&path, mangled).expect("write");
        let _ = cylrun::mission::load_mission(&path);
        std::fs::remove_dir_all(&dir).ok();
    }
}
