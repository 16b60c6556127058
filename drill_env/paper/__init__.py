"""The paper reproduction: every study of Sections 4-6 of the source paper, and a verdict
on each of its checkable claims (``shared/paper/claims.json``, shipped with the project's
additions as ``drill_env/data/claims.json``).

Pure functions, no file output besides :func:`draw_figures` (``evaluate.py`` writes the
files). The package, along its seams:

* :mod:`~drill_env.paper.studies`: the one table of study conditions and sweep grids
  (:data:`STUDIES`), :func:`study_config` -> :class:`StudyConfig`, :func:`run_studies` ->
  :class:`PaperRun`, :func:`env_case_options` (the env's paper cases);
* :mod:`~drill_env.paper.claims`: :func:`load_claims` and the accessors the rules read the
  paper's numbers, tolerances and conditions through;
* :mod:`~drill_env.paper.run_metrics`: :func:`case_metrics`, the metrics of one run (a row);
* :mod:`~drill_env.paper.rules`: :func:`evaluate_claims`, :func:`claim_counts`; the 28 verdict
  rules in :mod:`~drill_env.paper.rules_stick_slip` and :mod:`~drill_env.paper.rules_bounce`,
  their shared machinery in :mod:`~drill_env.paper.verdicts`, the classification of a claim not
  reproduced in :mod:`~drill_env.paper.classification` (:func:`classify`);
* :mod:`~drill_env.paper.render`: :func:`render_report` (Markdown) and its headline sentence
  (:func:`headline_text`, also README's), with extra sections (:class:`ReportSection`,
  :func:`register_section`);
* :mod:`~drill_env.paper.profile_reading`: the bounce claims under both readings of Eq. 4
  (regenerated profile, D16, and the profile a fixed forcing), an extra study and section;
* :mod:`~drill_env.paper.distributed_study` and :mod:`~drill_env.paper.distributed_section`: the
  distributed string model's map, field targets and transfer (issue 15), an extra study and section;
* :mod:`~drill_env.paper.figures`: the paper's own numbers as figure overlays
  (:func:`paper_points`) and :func:`draw_figures`.

Units: SI throughout (m, s, N, rad, rad/s, Hz, m s for bounce areas), ROP in m/h, MSE in Pa.
"""

from __future__ import annotations

from ..io import write_text_atomic
from . import (
    distributed_section,  # noqa: F401  (registers the distributed-model section)
    distributed_study,  # noqa: F401  (registers the distributed-model study: committed map, live check, transfer)
    dynamics_sections,  # noqa: F401  (registers the stability map, cost and sensitivity sections)
    profile_reading,  # noqa: F401  (registers the bounce claims under both readings of Eq. 4)
)
from .claims import CATEGORIES, CATEGORY_COUNTED, RANK_TOL, REL_TOL, claim_by_id, load_claims
from .figures import FIGURE_BUILDERS, PaperPoint, draw_figures, paper_points, register_figures
from .render import (
    SECTION_BUILDERS,
    ReportSection,
    headline_text,
    register_section,
    render_report,
    render_section,
    sweep_findings,
)
from .rules import CLASSIFIERS, RULES, claim_counts, classify, evaluate_claims, register_classifier, register_rule
from .studies import (
    CASE_KEYS,
    EXTRA_STUDIES,
    FULL_GRIDS,
    QUICK_GRIDS,
    ROW_METRICS,
    STUDIES,
    STUDY_KEYS,
    STUDY_TITLES,
    Case,
    PaperRun,
    Study,
    StudyConfig,
    case_metrics,
    condition_text,
    env_case_options,
    env_paper_cases,
    full_grid,
    parameter_summary,
    register_study,
    run_studies,
    speed_label,
    study_config,
)

__all__ = [
    "REL_TOL",
    "RANK_TOL",
    "CATEGORIES",
    "CATEGORY_COUNTED",
    "headline_text",
    "STUDY_KEYS",
    "STUDY_TITLES",
    "STUDIES",
    "CASE_KEYS",
    "FULL_GRIDS",
    "QUICK_GRIDS",
    "ROW_METRICS",
    "Study",
    "StudyConfig",
    "Case",
    "PaperRun",
    "PaperPoint",
    "ReportSection",
    "RULES",
    "CLASSIFIERS",
    "SECTION_BUILDERS",
    "EXTRA_STUDIES",
    "FIGURE_BUILDERS",
    "register_study",
    "register_figures",
    "register_rule",
    "load_claims",
    "claim_by_id",
    "study_config",
    "full_grid",
    "condition_text",
    "env_case_options",
    "env_paper_cases",
    "case_metrics",
    "run_studies",
    "evaluate_claims",
    "claim_counts",
    "classify",
    "register_classifier",
    "parameter_summary",
    "render_report",
    "render_section",
    "register_section",
    "sweep_findings",
    "paper_points",
    "draw_figures",
    "write_text_atomic",
    "speed_label",
]
