//! A test suite's outcomes as a JUnit XML report, the format CI systems read (one test suite
//! per scene, one test case per expectation and case, a failure carrying the value and its
//! bounds).

use std::path::Path;

use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};

use crate::error::{Error, Result};
use crate::experiment::expect::Outcome;

/// The report of `outcomes`, in their order, scenes as suites.
pub fn report(outcomes: &[Outcome]) -> Report {
    let mut report = Report::new("wishbone test");
    let mut suites: Vec<TestSuite> = Vec::new();
    for scene in outcomes.chunk_by(|a, b| a.scene == b.scene) {
        let mut suite = TestSuite::new(scene[0].scene.clone());
        for o in scene {
            let status = if o.passed {
                TestCaseStatus::success()
            } else {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                s.set_message(o.line());
                s.set_type("expectation");
                s
            };
            let mut tc = TestCase::new(format!("{} {}", o.case, o.metric), status);
            tc.set_classname(o.scene.clone());
            suite.add_test_case(tc);
        }
        suites.push(suite);
    }
    report.add_test_suites(suites);
    report
}

/// Write the JUnit report of `outcomes` to `path` (atomically; `-` is stdout).
pub fn write(path: &Path, outcomes: &[Outcome]) -> Result<()> {
    let text = report(outcomes)
        .to_string()
        .map_err(|e| Error::output(path, e))?;
    super::write_atomic(path, |w| w.write_all(text.as_bytes()))
}
