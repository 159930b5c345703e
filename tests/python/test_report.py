"""nhwmm.report's sample-period table (docs/robustness.md §5) from a hardware table
with a ``step`` block: one row per period in ms, both laws, and its finding."""

import pathlib

# pinned in tools/requirements.txt: a missing one fails the run, never skips this file
import pandas as pd

from nhwmm import report


def test_the_step_block_is_a_table_in_ms_with_a_finding(tmp_path):
    rows = []
    for law in report.LAWS:
        for h in (0.001, 0.002, 0.005):
            rows.append(
                {
                    "block": "step",
                    "null_space": law,
                    "step": h,
                    report.EE_RMS: 0.2 * h,  # a lag of two periods at 0.1 m/s
                    report.LA_SETTLE: 1.9,
                    "diverged": h == 0.005 and law == "kinematic",
                    "torques.whole_run.R.rate_rms": 0.25 / (1e3 * h) ** 2,
                    "torques.whole_run.L.rate_rms": 0.25 / (1e3 * h) ** 2,
                }
            )
    out = tmp_path / "robustness.md"
    doc = report.Doc(out, tmp_path / "img")
    findings = report.hardware(doc, pd.DataFrame(rows))
    text = "\n".join(doc.lines)
    assert "| sample period [ms] | kinematic EE RMS |" in text
    assert "| 2 | 4.00e-04 | 0.0625 | 1.90 s | 4.00e-04 | 0.0625 | 1.90 s |" in text
    assert "| 5 | 1.00e-03 | 0.01 | diverged | 1.00e-03 | 0.01 | 1.90 s |" in text
    assert "not studied" not in text and "fixed at 1 ms" not in text
    (f,) = findings
    assert f.startswith("Sample period: the end-effector error after the transient grows from 2.00e-04 m at 1 ms")
    assert "2.00e-04 m per ms of period" in f and "power -2.0" in f
    assert "runs diverge from 5 ms on" in f
    assert (tmp_path / "img" / "hardware-ee.png").is_file()
