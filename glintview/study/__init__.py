"""Speed against accuracy, and stability where glint methods fail (docs/accuracy.md sections 3 to 5).

Every method and setting is one :class:`StudyPoint`. For each the study
measures, on the probe scene (scenes/probe.toml, docs/accuracy.md section 2):

* **cost**: the shading pass's time at ``cost_size`` pixels square, head-on
  (tilt 0) and grazing (tilt 75, light near the view's mirror direction so
  the half vector stays near the normal), as a ratio to the smooth BRDF's
  shading pass measured in the same run, interleaved with it (a smooth
  frame before every measured frame) so that drift cancels; medians over
  the frames that ran with the renderer's threads in parallel
  (:func:`measure_costs`);
* **accuracy**: the summary accuracy error, the mean over a sweep of
  ``|bias| + |ln contrast|`` (docs/accuracy.md section 3), with the worst bias,
  the zero-fraction error and pixels the exact law rules out
  (:func:`glintview.stability.tail_defects`);
* **level transitions**: the contrast ratio against the continuous level of
  detail over two octaves at a fixed expected count, and its deepest dip;
* **flicker ratio** (mean over three configurations) and **light-sweep
  burstiness** (docs/accuracy.md section 4);
* for a few points, bias and contrast against the expected count ``N P_g``
  (0.01 to 1e4) and the texture-coordinate offset (0 to 1e5).

:func:`run_study` writes ``study.json`` (everything), four charts and
``report.md`` to a folder. Methods are read from the catalog, so a peer
method file added under shaders/glints/ joins the study as a point of its own.

The package: ``points`` (what is measured, settings, sweeps), ``measure``
(accuracy, stability and cost of a point; :func:`run_study`), ``results``
(the JSON data), ``charts`` and ``report``.
"""

from glintview.study.charts import CHARTS, write_charts
from glintview.study.measure import measure_probe, run_study
from glintview.study.points import QUICK, Settings, StudyPoint, accuracy_sweep, study_points
from glintview.study.report import replot, report_markdown, write_outputs
from glintview.study.results import load_data

__all__ = ["CHARTS", "QUICK", "Settings", "StudyPoint", "accuracy_sweep", "load_data", "measure_probe", "replot",
           "report_markdown", "run_study", "study_points", "write_charts", "write_outputs"]
