"""Accuracy against cost (issue 6): every run of a one-at-a-time sweep compared
with the finest reference of its knob. Used by tools/accuracy (table, Pareto
figure, `accuracy` table stored back into the database).

The database is the only input, read with SQL (accuracy_runs.py). What a
run is and what it varies comes from the jobs' parameters as JSON
(jobs.params, campaign/store/params_json.hpp): a run is one compaction together
with the measurement jobs of one measurement spec (same points, sampler,
moduli, ...) at its targets. Runs are grouped by eps_p and seed; the base of
a group is the run of variant 0 (the planner puts the campaign's base first),
or, without variant numbers, the run holding the most common value of every
parameter. A run's knob is the one parameter in which it differs from the
base; runs differing in more than one are left out (with a note).

The reference of each knob (the "finest" run), and why:
  protocol.dt            the smallest dt (velocity Verlet's error falls as dt^2)
  protocol.schedule      at each phi, the run compacting slowest there: its
                         realized rate d(strain)/d(time) from the time series
                         at that phi; on a tie (rates within 1%), the one that
                         took longest to get there (slower history)
  protocol.skin          the largest skin (the contact list keeps the most pairs;
                         skin should change only when the list is rebuilt)
  protocol.thermo_every  the smallest (rows, targets and stops judged most often)
  measure.phi_points,    among the runs on the same compaction, the one with the
  measure.phi_sampler    most points (the smallest phi_err on a tie): both knobs
                         are judged against the best phi of that state
  anything else          the base (said in the notes)

What is compared, at the packing fractions phi* (default: the targets of the
campaign), and how (all errors are run minus reference):
  P        P/E_eff, relative error. Compaction knobs: both runs are read at the
           strain where the reference's smoothed phi reaches phi*, i.e. on one
           phi axis; that the knob leaves phi(strain) alone is what the phi
           row checks. Measurement knobs: the same state, so the error is what
           the run's phi error does to the curve: -(dP/dphi) (phi_run - phi_ref).
  phi      Compaction knobs: phi_run - phi_ref at that strain (smoothed time-
           series phi). Measurement knobs: measured phi at the target.
  frac_plastic  fraction of plastically activated bonds, absolute error, read
           like P.
  K_P, G_P relative error at the targets, compared at equal measured phi: the
           reference's value is moved along its own curve (slope between its
           neighbouring targets) to the run's measured phi. Measurement knobs:
           the same state, so -(slope) (phi_run - phi_ref).
  wall     jobs.wall_seconds of the compaction plus its measurement jobs (the
           scene build, shared by all runs, is not counted); their
           particle_steps too, a cost that does not depend on the machine's load.

Uncertainties (one standard error, combined in quadrature over run and
reference):
  - the time-series phi has 2e4 random Monte Carlo points per row (+-0.0035):
    it is smoothed by a local quadratic regression in strain of
    ln(phi) - 3 strain (nearly flat: the grains' volume over the initial box),
    weighted by the binomial variance, with the measurements' phi (phi_err) as
    extra points; the standard error of the smoothed value is that of the
    local fit, scaled by the local reduced chi^2 when above 1.
  - P and frac_plastic at a strain: a local quadratic over the nearest rows,
    standard error from its residuals (the dynamic fluctuation of P).
  - phi from the measurements table: phi_err; K_P, G_P: K_P_err, G_P_err
    (the moduli fits), plus the slope times the phi error for the shift.
  Not included: the scatter between equivalent trajectories (a run and one
  differing at round-off diverge near jamming); a sweep can measure it with a
  value next to the base (campaigns/accuracy.yaml: dt = 0.0999).

Units: P, K_P, G_P normalised by E_eff = 0.992 k/d; phi dimensionless; wall in s.
"""
# The study in three parts: reading the runs (accuracy_runs.py), comparing
# them (accuracy_compare.py), reporting (accuracy_report.py).
from .accuracy_runs import Run, flatten, load_runs, schedule_label, value_label
from .accuracy_compare import (MEASUREMENT_KNOBS, QUANTITIES, RELATIVE, TRACKING_POINTS, Comparison, PhiAxis, Result,
                               analyse, assign_knobs, compare, find_base, realized_rate, reference_of, row_value)
from .accuracy_report import (ACCURACY_SCHEMA, COLUMNS, cheapest_within, format_table, pareto_figure, ref_name, rows,
                              short_label, store)

__all__ = ["Run", "flatten", "load_runs", "schedule_label", "value_label",
           "MEASUREMENT_KNOBS", "QUANTITIES", "RELATIVE", "TRACKING_POINTS", "Comparison", "PhiAxis", "Result",
           "analyse", "assign_knobs", "compare", "find_base", "realized_rate", "reference_of", "row_value",
           "ACCURACY_SCHEMA", "COLUMNS", "cheapest_within", "format_table", "pareto_figure", "ref_name", "rows",
           "short_label", "store"]
