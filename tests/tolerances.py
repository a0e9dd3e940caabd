"""Every tolerance of the test suite, with its reason.  Change them here only."""

import math

# Round-off of double precision geometry: a few ulps of unit-length vectors.
GEOMETRY_ATOL = 1e-12

# Figure 11 and Figure 14 print four decimals: half a unit of the last place.
PRINTED_4DP = 0.5e-4

# Figure 14's trace is matched to 0.01 degrees: the paper's forces are
# themselves rounded to four decimals, which moves theta by about 0.006 deg.
FIG14_THETA_DEG = 0.01
FIG14_AXIS = 1e-3

# Figure 13: settled orientation within 0.01 deg, torsion below 1e-6 deg.
FIG13_THETA_DEG = 0.01
FIG13_TORSION_DEG = 1e-6

# Equilibrium torque residuals: the torques are ~1e-4 N m, so 1e-12 N m is
# eight orders below the signal, above double round-off.
TORQUE_RESIDUAL_NM = 1e-12

# QP forces: qpsolvers backends and the exact batched solver agree to 1e-8 N.
QP_FORCE_ATOL = 1e-8

# Direct problem round trips and method agreement, in degrees.
ROUND_TRIP_DEG = 1e-8
DIRECT_AGREE_DEG = 1e-10
PULLEY_TORSION_DEG = 1e-9

DEG = math.pi / 180.0

# --- inverse (static inverse problem)
# Mirror and rotation symmetries of the inverse forces: both methods are
# exact up to round-off of O(1) N forces, a few ulps.
INVERSE_SYMMETRY_N = 1e-12
# KKT stationarity f - tone + A^T y + z = 0 of the exact solver [N]: round-off
# of forces near 1 N through 2 x 2 solves.
QP_KKT_N = 1e-10
# Sign of the bound multipliers: a multiplier of an active bound may be this far
# on the wrong side of zero [N] (degenerate, weakly active bounds).
QP_KKT_SIGN_N = 1e-10
# Equilibrium rows from the CasADi geometry against the numpy geometry [m]:
# radius (1.1e-2 m) times unit vectors that agree to GEOMETRY_ATOL.
INVERSE_MATRIX_M = 1e-13

# --- direct (issue 4)
# Newton runs to 1e-12 in the scaled residual [rad] take at most this many
# steps for forces holding up to 45 deg (the requirement, not a fudge).
NEWTON_MAX_STEPS = 8
# Method agreement to DIRECT_AGREE_DEG needs every method run below it: at
# tol = 1e-12 the linear recursion stops ~1e-9 deg short and Newton's last
# residual leaves ~2e-10 deg; at 1e-14 both are below 1e-11 deg.
DIRECT_AGREE_SOLVER_TOL = 1e-14
# A batch and the same cases solved one by one run the same code: round-off only.
DIRECT_BATCH_DEG = 1e-12
# Torsion of the pulley model with mirror pulleys, converged one step further
# (tol 1e-15): double round-off on ~0.3 rad rotation vectors (the "~1e-17" claim).
PULLEY_TORSION_ROUNDOFF_RAD = 1e-15

# bench --quick: the largest max_error a suite's row may report, in the suite's unit.
# inverse: N for the QP rows (backends against the exact solver, as QP_FORCE_ATOL) and
# N m for the closed-form residual row (~1e-17, far below).
BENCH_INVERSE_MAX_ERROR = QP_FORCE_ATOL
# direct: degrees against the converged (tol 1e-14) Newton solution: the round-trip tolerance.
BENCH_DIRECT_MAX_ERROR_DEG = ROUND_TRIP_DEG

# The numpy equilibrium rows against the CasADi Function (the same formulas, evaluated
# in a different order): round-off on O(r) = 1e-2 m entries, relative ~1e-15.
EQUILIBRIUM_ROWS_M = 1e-12 * 0.011
# The active-set path against the full face enumeration on the same scaled rows: both solve
# the same face in closed form, so they differ by round-off of O(1) N forces.
EXACT_PATHS_N = 1e-12

# Eq. (15) against its exponential solution [N]: while |N - F| > 0.3 N the smooth
# act/deact blend (50 mN wide) moves tau by < 1e-5 relative, the integrator by less.
ACTIVE_STATE_ATOL = 1e-6

# --- saccade (multiple-shooting OCP)
# Landing: the end orientation is fixed by bounds, so it is met to IPOPT's constraint
# tolerance (~1e-10 deg); the acceptance is 0.01 deg.
SACCADE_LANDING_DEG = 0.01
# Torsion in flight: Listing's law in this ideal plant (observed ~1e-8 deg); acceptance 0.1 deg.
SACCADE_TORSION_DEG = 0.1
# Physiological peak velocity of a 20 deg saccade (SEED-NOTES: 400-450 deg/s; acceptance 300-700).
SACCADE_PEAK_VELOCITY_20_DEG_S = (300.0, 700.0)
# Doubling the intervals (50 -> 100) changes the duration and the peak velocity by < 1 %: the issue's.
SACCADE_REFINEMENT_REL = 0.01
# Free-time durations within +-30 % of the human 2.2 A + 21 ms: the acceptance
# (observed within 12 % over 5-30 deg).
SACCADE_DURATION_REL = 0.30
# The agonist's tendon force and drive peak at least 1.3x their holding levels: the issue's
# pulse-step acceptance (observed 1.35x at 20 deg, more at smaller amplitudes).
SACCADE_PULSE_RATIO = 1.3
# The holding drive at the target equals the final active state (bounds), to IPOPT's tolerance.
SACCADE_HOLDING_N = 1e-6
# Bench saccade: the Opti baseline and warm starts solve the same discrete NLP as the OCP; each
# stops at IPOPT's tol 1e-6, where their orientations agree to ~2e-3 deg.  Held to the issue's
# landing tolerance, 0.01 deg (the suite's AGREE_DEG) [deg].
BENCH_SACCADE_MAX_ERROR = 0.01

# --- compiled Functions (eyecontrol.compiled)
# Native code against CasADi's SX virtual machine: the same double operations (gcc -O2, no
# fast-math) on O(1) values; libm's sin/exp may differ in the last ulp.
COMPILED_ATOL = 1e-15

# --- binocular saccades (two eyes in one OCP)
# Pure version between far targets against the single-eye OCP of each eye: the same NLP block
# solved jointly, so the two agree to IPOPT's tolerance (observed 1e-4 relative, 1e-3 deg); the
# acceptance is 1 % in duration and peak velocity and 0.05 deg on the path at every node.
BINOCULAR_MONO_REL = 0.01
BINOCULAR_MONO_PATH_DEG = 0.05
# Pure vergence on the midline: the eyes' problems are mirror images and solve to the same
# numbers (observed 4e-10 deg with MUMPS's default pivot tolerance, 4e-6 deg with 1e-10); acceptance
# 1e-6 deg.
BINOCULAR_MIRROR_DEG = 1e-6
# Landing of the vergence and of each eye on its target orientation: fixed by the bounds, met to
# IPOPT's constraint tolerance (~1e-9 deg); acceptance 0.01 deg.
BINOCULAR_LANDING_DEG = 0.01
# Torsion in flight against the rule's torsion for the same line of sight and vergence; L2 on
# active pulleys keeps each eye in its turned Listing plane (observed ~1e-8 deg); acceptance 0.1 deg.
BINOCULAR_TORSION_RULE_DEG = 0.1
# 50 -> 100 intervals changes the duration by < 1 % (observed 0.003 %): the acceptance.
BINOCULAR_REFINEMENT_REL = 0.01
# The binocular main sequence without vergence change against the single-eye one: within 10 %
# (the acceptance; observed 0.5 %: at 1 m the eyes' rotations differ slightly from the version change).
BINOCULAR_MAIN_SEQUENCE_REL = 0.10
# Version and vergence rates against central differences of the angles with step 1e-7 s on
# motions of <= 10 rad/s and vergences >= 0.02 rad: truncation h^2/6 |d3V/dt3| <= 1e-14/6 w^3/V^2
# ~ 4e-9 rad/s (the vergence curves sharply near parallel lines of sight), round-off ~1e-16/h = 1e-9.
MOTION_RATE_ATOL = 1e-7
