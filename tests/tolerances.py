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

# --- direct (static direct problem)
# Newton runs to 1e-12 in the scaled residual [rad] take at most this many
# steps for forces holding up to 45 deg (the project's requirement, not a fudge).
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

# bench --quick: the largest max_error a row may report, in the row's error_unit.
# inverse, N: the QP rows (KKT stationarity of the exact solver, the backends against it), as QP_FORCE_ATOL.
BENCH_INVERSE_MAX_ERROR = QP_FORCE_ATOL
# inverse, N m: the closed form's equilibrium residual (~1e-17), held to the torque tolerance.
BENCH_INVERSE_MAX_ERROR_NM = TORQUE_RESIDUAL_NM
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
# tolerance (~1e-10 deg); the project's acceptance is 0.01 deg.
SACCADE_LANDING_DEG = 0.01
# Torsion in flight: Listing's law in this ideal plant (observed ~1e-8 deg); acceptance 0.1 deg.
SACCADE_TORSION_DEG = 0.1
# Physiological peak velocity of a 20 deg saccade (SEED-NOTES: 400-450 deg/s; acceptance 300-700).
SACCADE_PEAK_VELOCITY_20_DEG_S = (300.0, 700.0)
# Doubling the intervals (50 -> 100) changes the duration and the peak velocity by < 1 %: the project's acceptance.
SACCADE_REFINEMENT_REL = 0.01
# Free-time durations within +-30 % of the human 2.2 A + 21 ms: the project's acceptance
# (observed within 12 % over 5-30 deg).
SACCADE_DURATION_REL = 0.30
# The agonist's tendon force and drive peak at least 1.3x their holding levels: the project's
# pulse-step acceptance (observed 1.35x at 20 deg, more at smaller amplitudes).
SACCADE_PULSE_RATIO = 1.3
# What IPOPT's interior point, stopped at mu >= 1e-9, leaves between a drive and its bound [N]
# (observed up to ~3e-6 N where the antagonist's active state is down to 2e-4 N).
SACCADE_BOUND_SLACK_N = 1e-5
# The split controls' complementarity min(P+, P-) [N]: zero at the NLP's optimum, and IPOPT stops
# (tol 1e-6) at a barrier parameter ~1e-8 where x z = mu; an idle muscle's controls have multipliers
# of only ~1e-5, so they sit up to ~mu / z from their bound (observed 5e-4 N at 20 deg in the first
# intervals, for the vertical recti of a horizontal saccade).
SACCADE_SPLIT_N = 1e-3
# Every saccade at the default settings solves on its first attempt within this many IPOPT
# iterations: the project's goal (observed 12-17 over 2-40 deg in 24 directions).
SACCADE_FIRST_ATTEMPT_IT = 40
# The holding drive at the target equals the final active state (bounds), to IPOPT's tolerance.
SACCADE_HOLDING_N = 1e-6
# Bench saccade: the Opti baseline and warm starts solve the same discrete NLP as the OCP; each
# stops at IPOPT's tol 1e-6, where their orientations agree to ~2e-3 deg.  Held to the project's
# landing tolerance, 0.01 deg (the suite's AGREE_DEG) [deg].
BENCH_SACCADE_MAX_ERROR = 0.01
# Bench realtime: the planner's cold plan (IPOPT at tol 1e-10) against solve_saccade's (tol 1e-6) on the
# same OCP, (plan - full) / full: the planner may be cheaper by the full solve's looseness (observed
# -2e-5 to -1e-7), and is never dearer than this (the acceptance).  Its landing is held to
# SACCADE_LANDING_DEG and its KKT residual to the planner's own KKT_TOL.
BENCH_REALTIME_COST_GAP_REL = 1e-3
# Bench realtime's floor rows: the Jacobian and the Hessian against central differences (step 1e-6 in the scaled
# variables: truncation ~1e-12, round-off ~1e-10 of the largest entry; observed 3e-11 and 1e-8, the Hessian's
# through differences of a gradient that holds the Jacobian), and SuperLU's relative solve residual (observed 8e-16;
# the KKT system's condition leaves room).
BENCH_REALTIME_FD_REL = 1e-6
BENCH_REALTIME_LU_REL = 1e-8
# The planner's plans against solve_saccade on the same OCP: the real-time goal's acceptance, 0.1 % of the cost
# (and of the duration); observed 4e-6 (the full solve stops at IPOPT's 1e-6, the planner's at 1e-10).
PLANNER_COST_REL = 1e-3
# Newton from the planner's own IPOPT optimum: IPOPT (tol 1e-10) leaves its bounds relaxed by ~1e-8,
# which Newton removes; the cost moves by that much (observed 4e-8 relative).
PLANNER_POLISH_REL = 1e-6
# A plan's state at a node time against the node's state: one integration step over a remainder of
# round-off size, on states of O(1) in the NLP's scale (observed 1e-8: the step's error on its node).
PLANNER_STATE_ATOL = 1e-7
# The closed loop (eyecontrol.saccade.track): the real-time goal's landing tolerance, 0.1 deg, after a 20 deg step
# with 0.05 deg sensor noise and a 10 % plant mismatch.
TRACK_SETTLED_DEG = 0.1

# A saved and loaded saccade problem against the one built in the process: the same graph, the
# same operations in the same order and the same IPOPT, so the same iterates up to round-off
# (observed bit-identical); relative, and absolute for entries near zero.
SACCADE_PERSIST_REL = 1e-12

# --- compiled Functions (eyecontrol.compiled)
# Native code against CasADi's SX virtual machine: the same double operations (gcc -O2, no
# fast-math) on O(1) values; libm's sin/exp may differ in the last ulp.
COMPILED_ATOL = 1e-15
# --- binocular pixels (pinhole cameras on the eyes)
# Project, then read back (triangulate, or one pixel and its depth): the acceptance, 1e-9 m.
# Observed up to 5e-13 m (triangulated) and 4e-15 m (pixel and depth) for points to 10 m:
# round-off of the rays, amplified by distance/IPD (~160) when triangulating.
PIXEL_ROUND_TRIP_M = 1e-9
# Pixel coordinates of mirror-image points: f (up to 5000 px) times round-off of unit
# vectors (~1e-15) is ~1e-11 px; 1e-9 px leaves a margin.
PIXEL_PX = 1e-9
# --- binocular direct problem (eight forces -> two equilibria -> fixation point)
# Round trip fixate -> forces -> direct: the fixation point within 1e-6 m (the acceptance). The
# orientations come back to ~1e-13 deg, and the depth error grows as d^2 / ipd times the vergence
# error: at 10 m, 1e-13 deg of each eye moves the point by ~1e-10 m, far inside the bound.
BINOCULAR_POINT_M = 1e-6
# Orientations within ROUND_TRIP_DEG with the closed form or the exact QP, and within this with OSQP,
# whose forces carry its own stopping tolerance (the acceptance; observed ~1e-13 deg once polished).
BINOCULAR_OSQP_DEG = 1e-7
# The joint 6-unknown solve against the decoupled fixed point (single-eye solves plus a scalar root in
# psi): two formulations, each run to BINOCULAR_TIGHT_TOL [rad] in its scaled residual.  The scaled
# Jacobians' inverses reach ~10, so the roots agree to ~1e-14 (observed 6e-15 over 200 random cases);
# at the default tol 1e-12 they agree only to ~1e-11, which is why the comparison runs tighter.
BINOCULAR_TIGHT_TOL = 1e-15
BINOCULAR_JOINT_RAD = 1e-13
# Vertical misalignment of fixated targets [rad]: each eye stops at the default tol 1e-12 of its scaled
# residual, and with Jacobian inverses up to ~10 its line of sight is within ~1e-11 rad; the difference of
# two elevations is then within ~2e-11 (observed 1.2e-12).  Exactly zero on the midline under L1, where
# the two single-eye solves are bit-identical mirrors.
BINOCULAR_VERTICAL_RAD = 1e-10
# Mirror symmetry: the eye-frame solves are bit-identical, the joint solve and the closest approach
# differ by round-off of O(1) rad angles and O(1) m points.
BINOCULAR_MIRROR = 1e-12
# --- binocular fixation (fixate, the pulley-model inverse)
# A target at 1e8 m: the vergence is 2 atan(0.0315 / 1e8) = 3.6e-8 deg and each eye turns 1.8e-8 deg, so both
# are "at primary" below 1e-6 deg, and their forces move by ~1e-10 N: within 1e-8 N of the single-eye primary
# forces (the acceptance numbers).
FIXATE_FAR_VERGENCE_DEG = 1e-6
FIXATE_FAR_FORCE_N = 1e-8
# L2 torsion against R = Q R_L(Q^T g) written independently with scipy's rotations: round-off on ~0.4 deg
# through a few rotation compositions (the acceptance's 1e-9 deg).
L2_TORSION_DEG = 1e-9
# Mirrored targets through a qpsolvers backend: the two QPs differ in their data by round-off only, and an
# iterative solver run to 1e-10 (OSQP, polished) or an active-set one answers them alike to far below QP_FORCE_ATOL.
MIRROR_SWAP_BACKEND_N = 1e-12
# L2 on fixed pulleys at 14 deg of vergence and +-20 deg elevation, gain 0.23: the share of |K u| that
# no f >= 0 supplies (measured 3.80 % at 14.00 deg, 3.89 % for the 0.25 m target of 14.36 deg,
# within the 2.7-4 % of the earlier check).
L2_FIXED_RESIDUAL_SHARE = (0.027, 0.04)
# The same orientations: the smallest singular value of the torque directions over the largest is ~1e-2
# (torsion 0.56 deg); 1e-3 tells "spans 3-D" from the round-off rank 2 (~1e-16) of a Listing orientation.
PULLEY_RANK3_MIN_RATIO = 1e-3
# The torque residual of a qpsolvers backend's forces: QP_FORCE_ATOL on the rows divided by r, times r
# (DAQP leaves ~1e-10 N, 1.3e-12 N m, at a target 1e8 m away).
QP_TORQUE_RESIDUAL_NM = 0.011 * QP_FORCE_ATOL
# --- pursuit (the dynamic inverse problem)
# Forward simulation of the computed drives against the planned path, every sample [deg]: the acceptance
# (observed 3e-5 to 1e-3 deg at 1 kHz; the rest is the drives' jumps where a muscle reaches its floor).
PURSUIT_TRACKING_DEG = 0.01
# Simulated torsion under Listing's law [deg]: the acceptance (observed ~1e-13 deg and below).
PURSUIT_TORSION_DEG = 1e-8
# Torque out of the half-angle plane [N m]: round-off of torques of ~1e-3 N m (observed 3e-20).
PURSUIT_OUT_OF_PLANE_NM = 1e-17
# The tensions give the path's torque on all three rows of eq. (5) [N m]: round-off (observed 5e-18).
PURSUIT_TORQUE_NM = 1e-16
# Angle of the angular velocity to the half-angle plane [rad]: the acceptance (observed 3e-17).
PURSUIT_PLANE_ANGLE_RAD = 1e-6
# A held target: the same least-effort problem as the saccade's holding drives [N]: the acceptance.
PURSUIT_HOLDING_N = 1e-9
# The two eyes of a midline target mirror each other: the acceptance (the same numbers, observed 0).
PURSUIT_MIRROR = 1e-8
# Eq. (15) evaluated at the inverted drives gives back the rate [N/s]: the Newton tolerance 1e-13 (1 + |rate|).
PURSUIT_RATE_N_S = 1e-11
# dF/dt from the face's sensitivity against central differences of the optimum at t +- 1e-5 s [N/s]:
# truncation h^2 F''' (~1e-10 h^-2 ... ~1e-8) and round-off 1e-16 / 1e-5 s; the rates are ~1 N/s.
PURSUIT_RATE_FD_N_S = 1e-6
# The path's jets against central differences of the jet one order below, h = 1e-5 s: truncation
# h^2 |x^(4)| / 6 for derivatives of up to ~1e3 rad/s^4, relative to rates of order 1.
PURSUIT_JET_FD = 1e-6
# The exact CasADi Listing map of a target against the numpy one of binocular.rules [rad]: round-off.
PURSUIT_ORIENTATION_RAD = 1e-12
# Pursuit under L2 on active pulleys.  The frame torque against its closed form on the midline, and the turned
# frame's answers against L1's at constant vergence: round-off relative to quantities of order 1 (observed 1e-15).
PURSUIT_L2_REL = 1e-12
# The same, absolute, for torques of ~1e-3 N m and forces and drives of ~0.1 N (observed 1e-18 N m, 1e-16 N).
PURSUIT_L2_TORQUE_NM = 1e-16
PURSUIT_L2_FORCE_N = 1e-13
# A turning frame's simulation against the closed form of a globe dragged round by its tissue [rad]:
# the integrator's rtol 1e-10 times rotations of 6.5e-5 rad, and atol 1e-12 (observed 2e-13).
TURNING_FRAME_RAD = 1e-11
# Euler's equation checked in the head frame by central differences of the simulated angular velocity,
# h = 2e-6 s: truncation h^2 |d3 omega/dt3| / 6 (the damping's time constant J / B is 0.7 ms), 1.5e-6 of the
# largest acceleration, and the integrator's error on omega over 2 h.
TURNING_FRAME_EULER_REL = 1e-5
# Bench pursuit: N for the QP loops (qpsolvers against the batch's active states, as QP_FORCE_ATOL) and
# N m for the batch's torque residual row (~1e-18, far below).
BENCH_PURSUIT_MAX_ERROR = QP_FORCE_ATOL
BENCH_PURSUIT_MAX_ERROR_NM = 1e-16

# --- clinical what-ifs (eyecontrol.clinical)
# Healthy eyes give no deviation at any chart point, with either eye fixing: the acceptance's 1e-6 deg.
# Observed ~1e-12 deg: the drive-level rootfinder's tolerance (1e-12 rad) on the deviating eye.
HESS_HEALTHY_DEG = 1e-6
# A left palsy with the right eye fixing mirrors a right palsy with the left eye fixing, point by
# point: the acceptance's 1e-8 deg.  Both run the same numbers in the eyes' model frames (observed 0).
HESS_MIRROR_DEG = 1e-8
# Drive-level inverse, then direct: the acceptance's round trip, as the tension-level ROUND_TRIP_DEG.
DRIVE_ROUND_TRIP_DEG = 1e-8
# The exact face enumeration against a QP backend (quadprog) on the same drive QP [N]: round-off
# of O(1) N drives through the backend's dual active set, as HOLDING_ATOL_N of the saccade tests.
DRIVE_QP_N = 1e-9
# The torsion-free fixation NLP (IPOPT, tol 1e-12) against the exact Listing drives of the same
# eye, where both apply [N]: observed 1.4e-11 N; IPOPT stops on scaled KKT errors, not on drives.
FIXATION_NLP_N = 1e-9
# ... and its torsion [deg], which must be zero there: observed ~1e-15 deg.
FIXATION_NLP_TORSION_DEG = 1e-9
# The motility field's largest eccentricity: the exact bisection brackets it to REFINE_DEG
# (0.01 deg); the NLP climb lands on it to IPOPT's tolerance; they agree within the bracket.
MOTILITY_LARGEST_DEG = 0.01
# Bench saccade sweep [%]: the free-time durations' largest deviation from the human main sequence,
# held to SACCADE_DURATION_REL (observed within 12 %).
BENCH_SACCADE_SWEEP_MAX_ERROR_PCT = 100 * SACCADE_DURATION_REL

# --- sweeps
# A sweep's saccade is solved on its own, by the same IPOPT on the same inputs, wherever it runs: the
# durations of the bench's runs on 1 and 2 local workers agree to every digit [s].
BENCH_SWEEP_MAX_ERROR_S = 0.0
# --- OpenSim bridge (eyecontrol.opensim)
# The orbit's torques written as OpenSim expressions (bushing K W^T u, nine point dampers) against
# -K u - B omega: the same quantities through other formulas, round-off relative to the torque
# (observed 6e-14 through OpenSim's accelerations).
OSIM_ORBIT_TORQUE_REL = 1e-12
# Moment-arm vectors and path-length changes of the via-point model against the plant's r m_i and
# its great-circle shortening [m]: round-off on 1e-2 m arms and 1e-2 m lengths (observed 7e-18 and
# 3e-17 m).  The exact-wrapping model against the tangent-line formula: the same.
OSIM_PATH_M = 1e-14
# Forward simulation of the exported model against eyecontrol's simulate, every sample of 3 s
# [deg]: the requirement (observed 2e-9 deg, both integrators at relative accuracy 1e-10).
OSIM_FORWARD_DEG = 1e-4
# The mirrored eye's points against S applied to the left eye's [m]: the same float operations.
OSIM_MIRROR_M = 1e-15
# The degroote export's step response against the linear muscle of eyecontrol's plant [deg]:
# DeGroote's activation time constants are eq. (15)'s times (1 + 3 F / f_max) on the rise and
# divided by it on the fall; with f_max = 1000 N and active states below 1 N that is < 0.3 %,
# which moves the orientation by < 1e-3 deg in the transient (observed 2.4e-4 deg).
OSIM_DEGROOTE_STEP_DEG = 1e-3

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
# Landing of the vergence and of each eye on its target orientation: the Listing components fixed by
# the bounds (met to IPOPT's ~1e-9 deg), the torsion left to the mechanics (observed 4e-8 to 2e-4 deg
# from near and eccentric starts); acceptance 0.01 deg.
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

# --- saccade costs (eyecontrol.saccade.costs, variance, measures)
# The default effort cost against the answers recorded from main before the cost library (the
# acceptance: the same answers within 1e-6, in the CLI's units s, deg, deg/s, N, on the same build;
# observed bit-identical, since the effort's NLP and compiled step code are unchanged).
EFFORT_UNCHANGED = 1e-6
# Van Loan's exponential against a trapezoidal rule with 40000 exact one-step propagators over
# 50 ms: the rule's error is ~(ds lambda_max)^2 / 12 ~ 1e-6 relative for the 0.3 ms mode.
FIXATION_WEIGHT_REL = 1e-5
# d s / dT of the differentiated recursion against central differences with dT = 1e-6 T: truncation
# ~1e-12, round-off ~1e-16 / 1e-6 times the recursion's conditioning (~10).
NOISE_SLOPE_REL = 1e-6
# The jerk index of the minimum-jerk profile, T max|da/dt| / max|a| = 60 / (10 / sqrt 3) = 10.39;
# sampled on K intervals it converges from below (8.0 at K = 50, 9.2 at 100, 10.1 at 400), since the
# first and last transitions, where its largest jerk is, are left out: within 15 % at K = 100.
MIN_JERK_INDEX = 60.0 / (10.0 / math.sqrt(3.0))
MIN_JERK_INDEX_REL = 0.15
# The acceptance of the min-variance+time cost at its defaults (50 intervals):
# durations within 10 % of 2.2 A + 21 ms over 5-40 deg;
COST_DURATION_REL = 0.10
# the acceleration fraction at least 0.42 at 4-5 deg and at most 0.36 at 35-40 deg (Van Opstal &
# Van Gisbergen 1987, Vision Res. 27:731: skewness grows with duration; large saccades accelerate
# for about a third of their duration);
ACCEL_FRACTION_SMALL_MIN = 0.42
ACCEL_FRACTION_LARGE_MAX = 0.36
# the agonist's drive peaks at least 1.5x its holding drive, within the acceleration phase;
COST_PULSE_RATIO = 1.5
# no step-to-step zig-zag (over control intervals) above 1 % of the drive range;
COST_ZIGZAG = 0.01
# the antagonist silent during the pulse: its drive at most a tenth of its resting (holding) drive;
ANTAGONIST_SILENT = 0.1
# no kink: a jump in the acceleration keeps its size under refinement, so the jerk index doubles
# from 50 to 100 intervals; a smooth profile's converges (observed within 15 %).  The bound sits
# between the two;
KINK_INDEX_GROWTH = 1.5
# refinement 50 -> 100 intervals changes duration, peak velocity and variance by < 1 %.
COST_REFINEMENT_REL = 0.01
# The landing speed (the speed at 0.95 T over the peak) once the grid resolves the profile: from 50
# to 100 and 100 to 200 intervals of min-variance+time it moved by at most 3.7 % (5 deg: 0.295,
# 0.306, 0.311; 20 deg 0.483-0.491; 40 deg 0.511-0.514); a grid-drawn brake would move with h.
LANDING_SPEED_REFINEMENT_REL = 0.05
# A landing without a brake: the speed at 0.95 T at most a tenth of the peak (the minimum-jerk
# profile's 0.036; the jerk refit's 0.04-0.07; the default min-variance+time's brake 0.31-0.51).
SMOOTH_LANDING_SPEED = 0.1
# min-jerk's landing speed 30 tau^2 (1 - tau)^2 / 1.875 at tau = 0.95; the OCP's 50-interval
# optimum, interpolated between its nodes, gives 0.0317 (12 % below; 0.035 on 100 intervals).
MIN_JERK_LANDING = 30 * 0.95**2 * 0.05**2 / 1.875
MIN_JERK_LANDING_REL = 0.15
# min-jerk: the peak velocity within 3 % of the analytic minimum-jerk 1.875 A / T (observed
# <= 2.5 % at 5-40 deg with the effort term that picks the drives).
MIN_JERK_PEAK_REL = 0.03
# --- the saccade OCP's exponential RK4 step (eyecontrol.saccade.integrator)
# phi_k from its Taylor series (|z| < 0.5) or its closed form against the exact rational series:
# round-off, and the closed form's cancellation just above |z| = 0.5 (e^z - 1 - z - z^2/2 ~ z^3/6
# from terms of size ~1: a relative ~1e-14 after the division by z^3).
ETD_PHI_REL = 1e-13
# A linear system with constant forcing is integrated exactly: round-off of O(1) states.
ETD_LINEAR_REL = 1e-13
# Fourth order: halving the step divides the error by 2^4 = 16, up to higher-order terms at these
# steps (observed 15-17).
ETD_ORDER_RATIO = (12.0, 20.0)
# 1.5 ms steps of the plant (the longest the OCP takes) over a 30 ms lateral-rectus pulse that turns
# the eye by 14 deg, against a converged RK4 (0.025 ms steps), in quaternion components: the step's
# fourth-order error on the driven motion (observed 3.8e-4, ~0.04 deg; at the ~1 ms steps of a
# free-time optimum it is ~5x smaller).
ETD_PLANT_RAD = 1e-3
# The optimal saccade with the exponential step (one substep per interval) against classical RK4
# (three) at the same intervals, and the default OCP against the earlier one (classical RK4, the final
# torsion fixed) at 100 intervals: the project's 1 % on duration, peak velocity and cost (observed at
# most 0.12 %, 5-40 deg).
SACCADE_INTEGRATOR_REL = 0.01
# The variance costs' cost of time lambda Ts^e / (1 + b Ts): its value against the formula (round-off), and
# its second derivative against central differences with step 1e-4 (truncation ~1e-8 relative, round-off
# ~1e-16 / 1e-8 = 1e-8 absolute).
TIME_COST_REL = 1e-14
TIME_COST_FD_REL = 1e-5
TIME_COST_FD_ABS = 1e-6

# Stability of the drive-level equilibria [N m/rad]: the potential's Hessian (exact, CasADi) against
# central differences of the numpy torque (step 1e-6 rad): observed ~1e-10 against entries ~1e-2; and
# relative, for the Hill muscle's steep passive curve (torsional stiffnesses up to ~40 N m/rad, where the
# differences' truncation reached 1e-5 of the entry).
STIFFNESS_FD_NM_PER_RAD = 1e-7
STIFFNESS_FD_RTOL = 1e-4
# ... and its asymmetry at an equilibrium (a gradient system): observed ~1e-14 N m/rad.
STIFFNESS_SYMMETRY_NM_PER_RAD = 1e-12
# A Hess chart along a meridian in 0.5 deg steps: the deviation may change at most this many times the
# step in version (a paralysed eye that stays put while the other moves changes it 1:1; observed 1.009);
# a jump to another root would be tens of degrees.
HESS_CONTINUITY_RATIO = 1.1
# Hess chart numbers recorded to 6 decimals [deg] before the fixing eye's stability was checked, for the
# points that stay solved: the rounding (5e-7 deg) dominates the rootfinder's ~1e-12 deg.
HESS_RECORDED_DEG = 1e-6
# The Moco study's plant with the plant's own 0.05 N activation blend reduces to eq. (15): at 100 intervals
# its fixed-time effort (piecewise-constant drives) against the OCP's (piecewise-linear drives, the exact
# switch) differs by the two transcriptions' mesh errors (observed 0.28 %; each moves ~0.2 % to 400 intervals).
BLENDED_REDUCES_REL = 5e-3
# The saccade meshes' fractions: sums and differences of up to 4000 doubles near 1e-3 (observed
# ~1e-15); the node times against the fractions they are summed from, relative (cumsum round-off).
MESH_SUM_ATOL = 1e-12
MESH_NODE_RTOL = 1e-9

# The series-elastic plant at rest: its holding state from the least-effort QP, exact to
# round-off (tensions ~0.1-1 N, the elements' rates K_SE * 1e-3 m / B).
SERIES_REST_ATOL = 1e-9
# The series-elastic plant's landing with min-variance+time at its defaults: the speed at 0.95 T over
# the peak, measured 0.24-0.26 at 20 deg on 50-100 intervals, against 0.49 on the rigid plant.
SERIES_LANDING_SPEED = 0.3

# Patient measurement files (clinical.measurement): a file written from Measurements keeps 12 significant
# digits (the unit conversions' round-off removed), so a read-back deviation or SE differs from the one
# written by at most 5e-12 relative (one rounding, plus atan/tan round-off ~1e-16).
MEASUREMENT_ROUNDTRIP_REL = 1e-11
# ... and the PD <-> degree conversion against hand values printed to 4 decimals [deg].
MEASUREMENT_HAND_DEG = 0.5e-4

# Fitting a measured table (clinical.fit): noise-free, the fitted size lands on the truth to Brent's
# tolerance (2e-3 of a palsy's [0, 1], 5e-3 of a recession's range in mm, ~1e-2 mm) plus the screening.
FIT_NOISE_FREE_SIZE = {"palsy": 5e-3, "restriction": 2e-2, "recession": 5e-2}
# With 1 PD noise the 95 % intervals may miss the truth by chance: of the recovery cases (fixed seeds) at
# most FIT_INTERVAL_MISSES do (binomial: 12 % for 2+ misses of 12 at 95 % coverage), and every fitted size
# lies within FIT_Z_MAX of its standard errors of the truth (99.9 %, two-sided).
FIT_INTERVAL_MISSES = 1
FIT_Z_MAX = 3.29

# Surgery planning (clinical.surgery).  The "after" table against a second, independent hess_chart of the
# pathology plus the plan [PD]: the same deterministic arithmetic (observed 0).
SURGERY_CHART_PD = 1e-9
# A 3 mm recession undone: the plan's resection of the same muscle against 3 mm [mm]: the refinement stops
# below its 0.05 mm step (STEP_TOL_MM; observed 3.0003 mm, objective 1e-5 PD^2).
SURGERY_UNDO_MM = 0.05
# The comitant patient's primary deviation against the asked PD: brentq's 1e-9 N on a drive that moves the eye
# ~100 PD per N (observed 3e-8 PD).
COMITANT_PD = 1e-6
# After a bilateral recession for a comitant deviation the primary deviation left over [PD]: the nine-gaze
# objective trades primary against the other gazes of a 16-25 % incomitant deviation (observed <= 0.49 PD).
PARKS_PRIMARY_AFTER_PD = 1.0
# Parks' table against the plan, bilateral recessions over 15-40 PD: not agreement, the recorded gap, so that
# a change of the model or planner shows.  Esotropia (medial recti): observed max |model - table| 0.65 mm at
# 15 PD, mean -0.02 mm, slope ratio model/table 1.49.  Exotropia (lateral recti): max 2.39 mm at 40 PD, mean
# -2.05 mm, slope ratio 0.92: the model's lateral rectus recession is as strong per mm as its medial one, where
# the table doses the lateral 1.3-1.6 times the medial.
PARKS_ESO_MAX_GAP_MM = 1.0
PARKS_EXO_MAX_GAP_MM = 2.5
PARKS_EXO_MIN_GAP_MM = 1.5  # the exotropia plans stay short of the table by at least this on average
PARKS_SLOPE_RATIO = (0.75, 1.75)
# The fit bench's patients (nine gazes and two head tilts, one eye fixing, 1 PD noise): the best fault's
# size within this of the simulated one (observed 0.003-0.02 of a palsy's factor; its SEs are 0.01-0.05).
BENCH_FIT_SIZE_ERROR = 0.1
