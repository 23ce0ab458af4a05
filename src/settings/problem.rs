//! A setting that cannot work: the field (a JSON pointer below its section), what kind of
//! problem, and the message and expectation a spec error shows.

/// The kind of a settings problem (mapped one to one onto a spec error kind).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProblemKind {
    /// A count, length or weight that must be positive (or not negative) is not.
    NonPositive,
    /// Not a finite number.
    NonFinite,
    /// Outside the allowed range, or out of order with another setting.
    OutOfRange,
    /// An inner diameter not smaller than the outer one.
    DiameterOrder,
}

/// One problem with a setting.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// The field, relative to its section: `seeds`, `weights/hard/axis`, `noise_std/0`.
    pub field: String,
    /// What kind of problem.
    pub kind: ProblemKind,
    /// What is wrong, for people.
    pub message: String,
    /// What was expected.
    pub expected: String,
}

/// Collects problems; each check returns whether the value passed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Problems(pub Vec<Problem>);

impl Problems {
    /// Records a problem.
    pub fn push(
        &mut self,
        kind: ProblemKind,
        field: impl Into<String>,
        message: impl Into<String>,
        expected: impl Into<String>,
    ) {
        self.0.push(Problem {
            field: field.into(),
            kind,
            message: message.into(),
            expected: expected.into(),
        });
    }

    /// An out-of-range problem with the `section` setting `field` unless `ok`; `what` is what
    /// it must be.
    pub fn require(&mut self, ok: bool, section: &str, field: &'static str, what: &str) {
        if !ok {
            self.push(
                ProblemKind::OutOfRange,
                field,
                format!("{section} setting {field}: {what}"),
                what,
            );
        }
    }

    /// `value > 0` and finite.
    pub fn positive(&mut self, field: impl Into<String>, value: f64, what: &str) -> bool {
        let ok = value.is_finite() && value > 0.0;
        if !ok {
            self.push(
                ProblemKind::NonPositive,
                field,
                format!("{what} must be positive, got {value}"),
                "a positive value",
            );
        }
        ok
    }

    /// `value ≥ 0` and finite.
    pub fn non_negative(&mut self, field: impl Into<String>, value: f64, what: &str) -> bool {
        let ok = value.is_finite() && value >= 0.0;
        if !ok {
            self.push(
                ProblemKind::NonPositive,
                field,
                format!("{what} must not be negative, got {value}"),
                "zero or a positive value",
            );
        }
        ok
    }

    /// `value` finite.
    pub fn finite(&mut self, field: impl Into<String>, value: f64, what: &str) -> bool {
        let ok = value.is_finite();
        if !ok {
            self.push(
                ProblemKind::NonFinite,
                field,
                format!("{what} is not a finite number"),
                "a finite number",
            );
        }
        ok
    }

    /// Problems of a subsection, their fields prefixed with `section/`.
    pub fn nested(&mut self, section: &str, inner: Problems) {
        for mut p in inner.0 {
            p.field = format!("{section}/{}", p.field);
            self.0.push(p);
        }
    }

    /// The problems, in the order found.
    pub fn into_vec(self) -> Vec<Problem> {
        self.0
    }
}
