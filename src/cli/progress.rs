//! Progress bars of the long commands, on a terminal only.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps in `template` (indicatif's syntax) when standard error is a terminal.
pub fn bar(len: u64, template: &str) -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(len);
        bar.set_style(
            ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar
    })
}

/// A counter of `len` steps: a bar on a terminal, nothing otherwise; call the result per step
/// and `finish` at the end.
pub struct Counter(Option<ProgressBar>);

impl Counter {
    /// `len` steps, each one `unit` (e.g. "views").
    pub fn new(len: u64, unit: &str) -> Self {
        Self(bar(
            len,
            &format!("{{bar:40}} {{pos}}/{{len}} {unit} · {{elapsed}} · eta {{eta}}"),
        ))
    }

    /// One step done.
    pub fn tick(&self) {
        if let Some(bar) = &self.0 {
            bar.inc(1);
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.0 {
            bar.finish_and_clear();
        }
    }
}
