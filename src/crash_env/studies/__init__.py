"""The paper's parameter studies (docs/model.md section 8) and a sensitivity study of the open
parameters, as resumable, distributable batches of fixed cases.

    crash-env study table4 --out runs/studies            # six Table 4 schemes x two modes
    crash-env study all --workers 2                       # table4, height, pitch, yaw, anticlimber
    crash-env study sensitivity                           # open parameters, one at a time
    crash-env study height --storage postgresql://u@host/db --workers 16   # on every machine

Studies (each case for both intermediate-coupler overload modes, ``instability`` and ``shear``,
unless ``modes`` says otherwise):

- ``table4``: the six heading collapse-tube schemes of Table 4 (1620 mm / 1200 kN ... 1150 mm /
  1700 kN, ~1.95 MJ each); the shearing force follows the tube force
  (:func:`crash_env.shear_force_for`), the cases built through the ``"free"`` design space;
- ``height``: moving carbodies raised 0, 20, 40, 60, 80 mm (``scenario.carbody_raise``);
- ``pitch`` / ``yaw``: -0.003 ... +0.003 rad in steps of 0.001 (``scenario.carbody_pitch`` /
  ``carbody_yaw``; positive pitch lowers the end of each moving carbody that faces the direction
  of travel, x forward, z up);
- ``anticlimber``: heading anti-climber steady force 1000 ... 1800 kN in steps of 200;
- ``all``: the five above;
- ``en15227``: EN 15227 scenarios 1 to 3 (not a paper study): the config's identical trainsets at
  36 km/h, with the 40 mm vertical offset (moving carbodies raised) and without, the moving unit
  against the 80 t wagon with side buffers at 36 km/h, and against the 15 t deformable obstacle at
  110 km/h (``crash_env.config.partners``, values of a secondary source) (:func:`en15227_scenario` tells a case's scenario by its key); each vehicle's
  wheel lift, crush and 30 ms acceleration against the limits, and override at the heading
  interface and the other EN 15227 verdicts of the result, pass or fail (:func:`en15227_assessment`);
- ``sensitivity``: the open parameters (docs/model.md "open" items, ``[assumption]`` values of
  configs/paper.yaml), one at a time, low and high around the base config, the base config's
  overload mode only (:data:`SENSITIVITY`), plus diagnostic cases that are not part of the
  ranking;
- ``uncertainty``: Morris screening of the config's uncertain inputs (its ``uncertainty:``
  section), then Sobol' indices of the most influential, at ``fast`` fidelity, with the
  distributions of the TCSS and the indicators and the probability of each failed verdict
  (:func:`run_uncertainty_study`; not a case list: a sample, stored and resumed by its own CSV).

The package, one job a module:

- :mod:`~crash_env.studies.cases`: the case catalogues of the studies above
  (:func:`study_cases`);
- :mod:`~crash_env.studies.rows`: one CSV row per case (:data:`CSV_COLUMNS`, :func:`case_row`,
  :func:`write_csv`, :func:`read_csv`) and the keys of reuse (:func:`config_hash`,
  :func:`model_fingerprint`);
- :mod:`~crash_env.studies.queue`: how a study runs, an Optuna work queue of the cases that
  resumes and spreads over workers and machines (:func:`run_study`);
- :mod:`~crash_env.studies.analysis`: readings of the rows (:func:`en15227_assessment`,
  :func:`sensitivity_ranking`);
- :mod:`~crash_env.studies.uncertainty`: the uncertainty study (:func:`run_uncertainty_study`);
- :mod:`~crash_env.studies.figures`: a study's figure from its CSV rows, no simulation
  (:func:`plot_study`, drawn by :mod:`crash_env.plots.studies`).
"""

from __future__ import annotations

from ..metrics import FAILURE_TCSS
from .analysis import en15227_assessment, sensitivity_ranking
from .cases import (EN15227_OBSTACLE_NOTE, EN15227_OBSTACLE_SPEED, EN15227_OFFSETS, EN15227_SPEED,
                    EN15227_WAGON_NOTE, MODES, PAPER_STUDIES, PAPER_TABLE4, SENSITIVITY, SENSITIVITY_DIAGNOSTICS, STUDIES, Case, Study, StudyError, en15227_scenario, study_cases,
                    study_names)
from .figures import plot_study
from .queue import run_study
from .uncertainty import STAGES, UNCERTAINTY_OUTPUTS, run_uncertainty_study
from .rows import (CSV_COLUMNS, FINGERPRINTED, TCSS_TERMS, case_row, config_hash, model_fingerprint, read_csv,
                   study_key, write_csv)

__all__ = ["Case", "Study", "STUDIES", "PAPER_STUDIES", "SENSITIVITY", "SENSITIVITY_DIAGNOSTICS", "MODES",
           "study_names", "study_cases", "run_study", "read_csv", "write_csv", "plot_study", "case_row",
           "CSV_COLUMNS", "StudyError", "EN15227_SPEED", "EN15227_OFFSETS", "EN15227_WAGON_NOTE",
           "EN15227_OBSTACLE_SPEED", "EN15227_OBSTACLE_NOTE", "en15227_scenario",
           "en15227_assessment", "TCSS_TERMS",
           "sensitivity_ranking", "FAILURE_TCSS", "PAPER_TABLE4", "config_hash", "model_fingerprint",
           "FINGERPRINTED", "study_key", "run_uncertainty_study", "UNCERTAINTY_OUTPUTS", "STAGES"]
