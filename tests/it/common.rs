//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A path below the repository root.
pub fn at(rel: &str) -> PathBuf {
    root().join(rel)
}

/// A fresh, empty scratch folder for one test (`cylrun-<name>-<pid>` in the system's temp
/// folder; a leftover from an earlier run is removed first).
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cylrun-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Runs the real `cylrun` binary in the repository root, colours off.
pub fn cylrun(args: &[&str]) -> Output {
    cylrun_in(&root(), args)
}

/// Runs the real `cylrun` binary in `dir`.
pub fn cylrun_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cylrun"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .env_remove("CLICOLOR_FORCE")
        .output()
        .expect("cylrun runs")
}

/// Standard output as text.
pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts the exit code, showing both streams when it differs.
pub fn assert_exit(out: &Output, code: i32) {
    assert_eq!(
        out.status.code(),
        Some(code),
        "{}\n{}",
        stdout(out),
        stderr(out)
    );
}

/// Runs the main job `cylrun SPEC --out DIR`, expects exit 0, and reads the report it wrote.
pub fn run_spec(spec: &str, dir: &Path) -> (Output, cylrun::report::Report) {
    let out = cylrun(&[spec, "--out", &dir.display().to_string()]);
    assert_exit(&out, 0);
    (out, read_report(dir))
}

/// The report a run wrote to `dir`.
pub fn read_report(dir: &Path) -> cylrun::report::Report {
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report.json");
    serde_json::from_str(&text).expect("report parses as the report type")
}

/// Every image `report` names, relative to its folder.
pub fn report_images(report: &cylrun::report::Report) -> Vec<String> {
    let mut images = Vec::new();
    for t in &report.targets {
        let records = t
            .perception
            .iter()
            .chain(t.second_look.as_ref().map(|l| &l.perception));
        for r in records {
            images.extend(r.images.iter().filter(|i| !i.is_empty()).cloned());
        }
        images.extend(t.final_image.clone());
        images.extend(t.reading.iter().map(|r| r.rectified.clone()));
    }
    images
}

/// Moves a report folder elsewhere and checks that every image the report names is there,
/// by a path relative to the folder (an archived report keeps its images).
pub fn assert_images_travel(dir: &Path) -> usize {
    let moved = dir.with_extension("moved");
    let _ = std::fs::remove_dir_all(&moved);
    std::fs::rename(dir, &moved).expect("move the report folder");
    let report = read_report(&moved);
    let images = report_images(&report);
    for image in &images {
        assert!(Path::new(image).is_relative(), "{image}");
        assert!(
            moved.join(image).is_file(),
            "{image} is missing from the moved folder"
        );
    }
    images.len()
}
