"""The N-muscle plant: muscles as data, the UPAT preset, the wrapping paths and the plant files."""

import json
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from eyecontrol import InvalidInput, PlantParams, preset
from eyecontrol.cli import main
from eyecontrol.geometry import casadi_geometry, moment_arms, rotvec_to_matrix, rotvec_to_quat, torque_directions
from eyecontrol.names import RECTI, SIX_MUSCLES, canonical_name
from eyecontrol.paths import path_state, wrap_onset
from eyecontrol.plantfile import dumps_plant, load_plant, plant_from_dict, plant_to_dict, save_plant
from tolerances import GEOMETRY_ATOL

# Finite differences of path lengths [m] with a step of 1e-6 rad (central): truncation ~ L''' h^2 ~ 1e-14 m
# per radian of step, round-off ~ 1e-16 m / 1e-6 = 1e-10 m per rad; the arms are ~1e-2 m.
FD_STEP = 1e-6
FD_ARM_ATOL = 1e-9

UPAT = preset("upat")
rotvecs = st.tuples(*[st.floats(-0.5, 0.5)] * 3).map(np.array).filter(lambda u: np.linalg.norm(u) < 0.6)


def test_the_paper_presets_are_the_four_recti_unchanged():
    assert preset("paper") == PlantParams()
    assert PlantParams().muscles == RECTI and preset("text").muscles == RECTI
    assert PlantParams().is_paper_set and not UPAT.is_paper_set


def test_upat_has_six_named_muscles_outside_the_globe():
    assert UPAT.muscles == SIX_MUSCLES and UPAT.n_muscles == 6 and UPAT.path == "wrap"
    assert min(UPAT.insertion_radii) >= UPAT.radius
    assert UPAT.K == pytest.approx(0.002225) and UPAT.K3 == pytest.approx(34.5297e-4)
    assert UPAT.index("SO") == 4 and UPAT.index("inferior-oblique") == 5 and UPAT.index("lateral") == 0


def test_paper_arcs_are_r_times_eq_5_to_the_digit():
    u = np.array([0.1, -0.25, 0.03])
    params = preset("paper")
    assert np.array_equal(moment_arms(u, params), params.radius * torque_directions(u, params))


@settings(max_examples=60, deadline=None)
@given(rotvecs, st.tuples(*[st.floats(-1, 1)] * 3).map(np.array).filter(lambda e: np.linalg.norm(e) > 0.1))
def test_the_moment_arm_is_the_rate_of_shortening(u, e):
    """Virtual work: turning the globe by delta about e lengthens path i by -a_i m_i . e delta (both path kinds)."""
    e = e / np.linalg.norm(e)
    R = rotvec_to_matrix(u)
    plus, minus = (path_state(rotvec_to_matrix(s * FD_STEP * e) @ R, UPAT).lengths for s in (1, -1))
    state = path_state(R, UPAT)
    rate = (plus - minus) / (2 * FD_STEP)
    near_onset = np.abs(state.angles - wrap_onset(UPAT)) < 10 * FD_STEP  # the arm's derivative jumps there
    assert_allclose(rate[~near_onset], -(state.moment_arms @ e)[~near_onset], atol=FD_ARM_ATOL)


def test_a_path_wraps_only_where_the_straight_segment_would_cut_the_globe():
    r = UPAT.radius
    rho = np.array(UPAT.insertion_radii)
    P = np.array(UPAT.pulleys)
    seen = set()
    for u in ([0, 0, 0], [0, 0.6, 0], [0, -0.6, 0], [0.5, 0, 0], [-0.5, 0, 0], [0.3, 0.4, -0.2]):
        R = rotvec_to_matrix(np.array(u, dtype=float))
        state = path_state(R, UPAT)
        ins = rho[:, None] * (R @ np.array(UPAT.insertions).T).T
        # distance from the centre to the straight segment insertion -> pulley
        d = ins - P
        s = np.clip(-np.einsum("ij,ij->i", P, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        closest = np.linalg.norm(P + s[:, None] * d, axis=1)
        assert np.all(state.wrapped == (closest < r))
        straight = ~state.wrapped
        assert_allclose(state.lengths[straight], np.linalg.norm(d, axis=1)[straight], atol=GEOMETRY_ATOL)
        assert np.all(state.arms[straight] >= r - GEOMETRY_ATOL) and np.all(state.arms[state.wrapped] == r)
        seen.update(bool(w) for w in state.wrapped)
    assert seen == {True, False}  # both cases occur: the lateral rectus unwraps in abduction


def test_the_casadi_paths_are_the_numpy_ones():
    geo = casadi_geometry(UPAT)
    for u in (np.zeros(3), np.array([0.3, 0.4, -0.2]), np.array([0.0, 0.6, 0.0])):
        state = path_state(rotvec_to_matrix(u), UPAT)
        q = rotvec_to_quat(u)
        assert_allclose(np.array(geo.moment_arms(q)).T, state.moment_arms, atol=GEOMETRY_ATOL)
        assert_allclose(np.array(geo.path_lengths(q)).ravel(), state.lengths, atol=GEOMETRY_ATOL)


def test_textbook_primary_actions_of_the_upat_muscles():
    """Torque per newton at primary (left-eye frame: +h1 turns the gaze down, +h2 temporally, +h3 intorts)."""
    A = dict(zip(UPAT.muscles, moment_arms(np.zeros(3), UPAT)))
    assert A["lateral_rectus"][1] > 0 and A["medial_rectus"][1] < 0  # abduct / adduct
    assert A["superior_rectus"][0] < 0 and A["superior_rectus"][2] > 0  # elevates, intorts
    assert A["inferior_rectus"][0] > 0 and A["inferior_rectus"][2] < 0  # depresses, extorts
    assert A["superior_oblique"][0] > 0 and A["superior_oblique"][2] > 0  # depresses, intorts
    so, io = A["superior_oblique"], A["inferior_oblique"]
    assert io[0] < 0 and io[2] < 0 and io[1] > 0 and so[1] > 0  # IO elevates, extorts, abducts; SO abducts


@pytest.mark.parametrize("name", ["paper", "text", "upat"])
@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_plant_files_round_trip_exactly(tmp_path, name, suffix):
    path = str(tmp_path / f"plant{suffix}")
    save_plant(preset(name), path)
    assert load_plant(path) == preset(name)
    assert plant_from_dict(plant_to_dict(preset(name))) == preset(name)


def test_a_plant_with_a_palsy_round_trips(tmp_path):
    from dataclasses import replace

    palsy = replace(UPAT, strength=(1, 1, 1, 1, 0.2, 1), slack=(0, 0.001, 0, 0, 0, 0))
    path = str(tmp_path / "p.toml")
    save_plant(palsy, path)
    assert load_plant(path) == palsy


def _broken(data, tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    return str(path)


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(format="x"), "format must be 'eyecontrol-plant'"),
    (lambda d: d.update(version=9), "version 9 is not supported"),
    (lambda d: d.update(colour=1), "unknown key 'colour'"),
    (lambda d: d["muscle"][4].pop("insertion"), "insertion is given for some muscles but not for superior_oblique"),
    (lambda d: d["muscle"][2].update(insertion_radius=0.011), "insertion of medial_rectus lies inside the globe"),
    (lambda d: d["muscle"][5].update(pulley=[0.001, 0, 0]), "pulley .* of inferior_oblique lies inside the globe"),
    (lambda d: d["muscle"][1].update(strength=2), "strength must be six factors in"),
    (lambda d: d["muscle"][0].update(colour=1), "unknown key 'colour' in muscle 1 \\(lateral_rectus\\)"),
    (lambda d: d["muscle"][0].pop("name"), "muscle 1 \\(no name\\) needs a name"),
    (lambda d: d["muscle"][3].update(name="lateral"), "names lateral_rectus more than once"),
    (lambda d: d["hill"].update(f_max="big"), "\\[hill\\] f_max must be a finite number"),
    (lambda d: d.update(path="spline"), "unknown PlantParams.path 'spline'"),
    (lambda d: d.update(K3=-1), "K3 must be a finite number >= 0"),
])
def test_malformed_plant_files_name_what_is_wrong(tmp_path, edit, match):
    data = plant_to_dict(UPAT)
    edit(data)
    with pytest.raises(InvalidInput, match=match):
        load_plant(_broken(data, tmp_path))


def test_not_a_plant_file(tmp_path):
    bad = tmp_path / "p.toml"
    bad.write_text("radius = [")
    with pytest.raises(InvalidInput, match="is not valid TOML"):
        load_plant(str(bad))
    with pytest.raises(InvalidInput, match="must end in .toml or .json"):
        load_plant(str(tmp_path / "p.yaml"))
    with pytest.raises(InvalidInput, match="cannot read plant file"):
        load_plant(str(tmp_path / "missing.toml"))


def test_obliques_need_their_geometry():
    with pytest.raises(InvalidInput, match="insertions and pulleys must be given for superior_oblique"):
        PlantParams(muscles=RECTI + ("superior_oblique",))


def test_aliases_are_stored_canonical():
    assert PlantParams(muscles=("lateral", "SR", "medial rectus", "inferior")).muscles == RECTI
    assert canonical_name("IO") == "inferior_oblique"


def test_the_paper_methods_refuse_another_muscle_set():
    from eyecontrol.direct import direct_recursive
    from eyecontrol.inverse import closed_form_forces, qp_forces

    with pytest.raises(InvalidInput, match="closed form .* four recti.* 6 muscles .*superior_oblique"):
        closed_form_forces(0.3, 0.2, UPAT)
    with pytest.raises(InvalidInput, match="recursive direct algorithm .* 6 muscles"):
        direct_recursive(np.ones(6), UPAT)
    with pytest.raises(InvalidInput, match="two-row Listing QP .* 6 muscles"):
        qp_forces(0.3, 0.2, UPAT)


def test_commands_of_the_papers_methods_refuse_six_muscles(capsys):
    code = main(["compare", "--preset", "upat"])
    assert code == 2
    assert "compare works with the paper's four recti only; --preset upat has 6 muscles" in capsys.readouterr().err


def test_the_upat_toml_names_its_muscles_in_order():
    text = dumps_plant(UPAT)
    assert [line.split('"')[1] for line in text.splitlines() if line.startswith("name = ")] == list(SIX_MUSCLES)


# --------------------------------------------------------------------------- the inverse problem with six muscles
from eyecontrol.inverse import pulley_forces  # noqa: E402
from eyecontrol.inverse.pulley import pulley_equilibrium  # noqa: E402
from eyecontrol.inverse.torsion import (  # noqa: E402
    counter_roll,
    free_torsion_forces,
    least_effort,
    torsion_rotvec,
)
from tolerances import QP_FORCE_ATOL, TORQUE_RESIDUAL_NM  # noqa: E402

GAZES = [(a, t) for a in range(0, 360, 45) for t in (10, 20, 30)]


def _gaze_rotvecs(torsion_deg=0.0):
    a, t = np.radians(np.array(GAZES, dtype=float)).T
    return torsion_rotvec(a, t, np.radians(torsion_deg))


@pytest.mark.parametrize("torsion_deg", [0.0, -3.0, 3.0])
def test_six_muscles_hold_every_gaze_and_torsion_with_three_rows(torsion_deg):
    u = _gaze_rotvecs(torsion_deg)
    exact = pulley_forces(u, UPAT, solver="exact")
    osqp = pulley_forces(u, UPAT, solver="osqp")
    A, b = pulley_equilibrium(u, UPAT)
    for r in (exact, osqp):
        assert r.forces.shape == (len(GAZES), 6) and np.all(r.forces >= 0)
        assert_allclose(np.einsum("kij,kj->ki", A, r.forces), b, atol=TORQUE_RESIDUAL_NM)
        assert np.all(r.torque_rank == 3)
    assert_allclose(exact.forces, osqp.forces, atol=QP_FORCE_ATOL)


def test_torsion_turns_about_the_line_of_sight():
    a, t, T = 0.4, 0.3, 0.05
    u = torsion_rotvec(a, t, T)
    R, RL = rotvec_to_matrix(u), rotvec_to_matrix(torsion_rotvec(a, t, 0.0))
    assert_allclose(R[:, 2], RL[:, 2], atol=GEOMETRY_ATOL)  # the same line of sight
    assert_allclose(torsion_rotvec(0.0, 0.0, T), [0, 0, T], atol=GEOMETRY_ATOL)  # +h3: intorsion of the left eye


def test_counter_roll_opposes_the_tilt():
    assert counter_roll(math.radians(25)) == pytest.approx(-math.radians(2.5))
    with pytest.raises(InvalidInput, match="counter_roll_gain"):
        counter_roll(0.1, gain=2.0)


def test_the_free_torsion_is_a_minimum_of_effort():
    a, t = np.radians([0.0, 90.0, 135.0, 270.0]), np.radians([20.0, 20.0, 25.0, 30.0])
    r, T = free_torsion_forces(a, t, UPAT)
    e = least_effort(torsion_rotvec(a, t, T), UPAT, 0.0, 0.0, math.inf)
    for step in (1e-4, -1e-4, 1e-2, -1e-2):
        assert np.all(e <= least_effort(torsion_rotvec(a, t, T + step), UPAT, 0.0, 0.0, math.inf) + 1e-15)
    assert np.all(r.holdable) and np.all(np.abs(T) < math.radians(15))


def test_the_free_torsion_at_primary_is_listings():
    _, T = free_torsion_forces(0.0, 0.0, UPAT)
    assert abs(float(T)) < 1e-6


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_inverse_upat_holds_all_three_rows(capsys):
    code, out, _ = run(capsys, "inverse", "--preset", "upat", "--alpha", "135", "--theta", "25", "--json")
    payload = json.loads(out)
    assert code == 0 and payload["muscles"] == list(SIX_MUSCLES) and payload["converged"]
    f = np.array(payload["forces_N"])
    assert f.shape == (6,) and np.all(f >= 0)
    u = torsion_rotvec(math.radians(135), math.radians(25), 0.0)
    A, b = pulley_equilibrium(u, UPAT)
    assert_allclose(A @ f, b, atol=TORQUE_RESIDUAL_NM)


def test_cli_closed_form_refuses_six_muscles(capsys):
    code, _, err = run(capsys, "inverse", "--preset", "upat", "--alpha", "0", "--theta", "10",
                       "--method", "closed-form")
    assert code == 2 and "closed form (eqs. 41-47) is a method of the paper's four recti" in err
    assert "6 muscles (lateral_rectus" in err


def test_cli_inverse_names_the_csv_columns_by_muscle(capsys, tmp_path):
    src, dst = tmp_path / "in.csv", tmp_path / "out.csv"
    src.write_text("alpha_deg,theta_deg\n0,10\n90,20\n")
    code, _, _ = run(capsys, "inverse", "--preset", "upat", "--input", str(src), "--output", str(dst),
                     "--solver", "exact")
    header = dst.read_text().splitlines()[0].split(",")
    assert code == 0
    assert header == ["alpha_deg", "theta_deg", "torsion_deg", *[f"force_{m}_N" for m in SIX_MUSCLES],
                      "residual_torque_Nm", "status"]


@pytest.mark.parametrize("argv, match", [
    (["--torsion-deg", "2", "--method", "closed-form"], "need --method qp"),
    (["--torsion", "free", "--torsion-deg", "1"], "drop --torsion-deg"),
    (["--counter-roll-gain", "0.1"], "add --head-tilt"),
    (["--torsion-deg", "45"], "--torsion-deg = 45 is outside"),
    (["--head-tilt", "nan"], "head-tilt"),
])
def test_cli_torsion_options_are_checked(capsys, argv, match):
    code, _, err = run(capsys, "inverse", "--preset", "upat", "--alpha", "0", "--theta", "10", *argv)
    assert code == 2 and re.search(match, err), err


def test_cli_paper_plant_with_torsion_is_not_holdable(capsys):
    code, _, err = run(capsys, "inverse", "--alpha", "30", "--theta", "20", "--torsion-deg", "2")
    assert code == 3 and "cannot be held on fixed pulleys by four recti" in err


def test_plant_show_json_is_a_plant_file(capsys, tmp_path):
    code, out, _ = run(capsys, "plant", "show", "--preset", "upat", "--json")
    path = tmp_path / "u.json"
    path.write_text(out)
    assert code == 0 and load_plant(str(path)) == UPAT
    code, out2, _ = run(capsys, "plant", "show", "--plant", str(path), "--json")
    assert out2 == out


def test_import_osim_reproduces_the_upat_preset(capsys, tmp_path):
    from pathlib import Path

    model = Path(__file__).parent / "data" / "UPAT_Eye_Model_Passive_Pulleys_v4.osim"
    out = tmp_path / "upat.toml"
    code, text, _ = run(capsys, "import-osim", str(model), "-o", str(out), "--json")
    assert code == 0 and json.loads(text)["side"] == "right"
    assert load_plant(str(out)) == UPAT


# --------------------------------------------------------------------------- two eyes with six muscles
from eyecontrol.binocular import Head, NotHoldable, fixate, target_from_version  # noqa: E402


def _near_target(elevation_deg, vergence_deg=14.0, ipd=0.063):
    distance = ipd / 2 / math.tan(math.radians(vergence_deg / 2))
    return target_from_version(0.0, math.radians(elevation_deg), distance)


@pytest.mark.parametrize("elevation", [20.0, -20.0])
def test_l2_is_holdable_on_fixed_pulleys_with_six_muscles(elevation):
    r = fixate(_near_target(elevation), Head.symmetric(UPAT), rule="l2", pulleys="fixed", method="qp",
               solver="exact")
    assert float(np.degrees(r.vergence)) == pytest.approx(14.0)
    for eye in ("left", "right"):
        s = r.eye(eye)
        assert np.all(s.forces >= 0) and float(s.residual_torque_Nm) <= 1e-9
        assert abs(float(s.orientation.torsion)) > math.radians(0.1)  # L2's torsion is really held


def test_four_recti_cannot_hold_l2_on_fixed_pulleys():
    with pytest.raises(NotHoldable, match="not holdable"):
        fixate(_near_target(20.0), Head(), rule="l2", pulleys="fixed", method="qp")


def test_head_tilt_counter_rolls_both_eyes_against_it():
    tilt = math.radians(25.0)
    r = fixate(np.array([0.0, 0.0, 0.5]), Head.symmetric(UPAT), method="qp", head_tilt=tilt)
    left, right = r.left.orientation, r.right.orientation
    assert float(left.counter_roll) == pytest.approx(-0.1 * tilt) and float(right.counter_roll) == pytest.approx(
        0.1 * tilt)
    assert float(right.torsion) > 0 > float(left.torsion)  # right ear down: the right eye intorts
    assert r.residual <= 1e-9
    gain = fixate(np.array([0.0, 0.0, 0.5]), Head.symmetric(UPAT), method="qp", head_tilt=tilt,
                  counter_roll_gain=0.14)
    assert float(gain.right.orientation.counter_roll) == pytest.approx(0.14 * tilt)


def test_cli_fixate_upat_l2_fixed(capsys):
    distance = 0.0315 / math.tan(math.radians(7))
    for el in ("20", "-20"):
        code, out, _ = run(capsys, "fixate", "--preset", "upat", "--rule", "l2", "--pulleys", "fixed",
                           "--version-deg", "0", el, "--distance", str(distance), "--json")
        payload = json.loads(out)
        assert code == 0 and payload["muscles"] == list(SIX_MUSCLES)
        assert payload["residual_torque_Nm"] <= 1e-9
        assert min(payload["left"]["forces_N"] + payload["right"]["forces_N"]) >= 0


def test_cli_fixate_head_tilt_needs_six_muscles(capsys):
    code, _, err = run(capsys, "fixate", "--target", "0", "0", "0.5", "--head-tilt", "25")
    assert code == 3 and "not holdable" in err
    code, _, err = run(capsys, "fixate", "--target", "0", "0", "0.5", "--counter-roll-gain", "0.1")
    assert code == 2 and "add --head-tilt" in err


# --------------------------------------------------------------------------- direct problem and simulation
from eyecontrol.direct import direct_newton  # noqa: E402
from eyecontrol.simulate import simulate  # noqa: E402

# Newton stops at |g| <= 1e-12 rad; the round trip through the QP's forces is then exact to ~1e-11 deg.
SIX_ROUND_TRIP_DEG = 1e-8
# 12 s of the orbit's time constant B/K = 0.9 s leaves e^-13 ~ 2e-6 of a 20 deg step, within CVODES' 1e-10.
SETTLED_DEG = 1e-3


@pytest.mark.parametrize("torsion_deg", [0.0, 2.0])
def test_six_muscle_forces_hold_what_the_inverse_asked(torsion_deg):
    a, t = np.radians([30.0, 200.0]), np.radians([20.0, 25.0])
    u = torsion_rotvec(a, t, math.radians(torsion_deg))
    f = pulley_forces(u, UPAT, solver="exact").forces
    r = direct_newton(f, UPAT, model="pulley", guess=u)
    assert_allclose(np.degrees(r.rotation_vector), np.degrees(u), atol=SIX_ROUND_TRIP_DEG)


def test_the_simulated_eye_settles_where_the_forces_hold_it():
    u = torsion_rotvec(math.radians(30), math.radians(20), 0.0)
    f = pulley_forces(u, UPAT, solver="exact").forces
    r = simulate(forces=f, params=UPAT, duration=12.0, n_points=5)
    assert_allclose(np.degrees(r.final_rotation_vector), np.degrees(u), atol=SETTLED_DEG)
    assert r.forces.shape == (5, 6)


def test_the_listing_direct_model_is_the_papers():
    with pytest.raises(InvalidInput, match="Listing model of the direct problem .* 6 muscles"):
        direct_newton(np.full(6, 0.1), UPAT)
    with pytest.raises(InvalidInput, match=r"shape \(\.\.\., 6\)"):
        direct_newton(np.full(4, 0.1), UPAT, model="pulley")


def test_cli_direct_and_simulate_take_six_forces(capsys):
    code, out, _ = run(capsys, "direct", "--preset", "upat", "--forces", "0.05", "0.05", "0.05", "0.05", "0.05",
                       "0.06", "--json")
    payload = json.loads(out)
    assert code == 0 and payload["model"] == "pulley" and payload["muscles"] == list(SIX_MUSCLES)
    code, _, err = run(capsys, "simulate", "--preset", "upat", "--forces", "0.1", "0.1", "0.1", "0.1")
    assert code == 2 and "--forces needs 6 forces (LR SR MR IR SO IO)" in err


def test_cli_free_torsion_reports_the_plane_and_the_plot(capsys, tmp_path):
    png, csv = tmp_path / "ft.png", tmp_path / "ft.csv"
    code, out, _ = run(capsys, "free-torsion", "--range", "20", "--step", "10", "--plot", str(png), "--csv", str(csv),
                       "--json")
    payload = json.loads(out)
    assert code == 0 and png.stat().st_size > 10_000 and len(csv.read_text().splitlines()) == 1 + 25
    u3 = np.array(payload["u3_deg"])
    assert payload["listing_plane_rms_deg"] == pytest.approx(np.sqrt(np.mean(u3 ** 2)))
    assert payload["residual_torque_Nm"] <= 1e-9
    saved = np.array(payload["effort_saved_percent"], dtype=float)
    assert np.all(saved[np.isfinite(saved)] >= -1e-9)  # free torsion never costs more than Listing's


# --------------------------------------------------------------------------- pursuit with six muscles
from eyecontrol.pursuit import pursue, pursue_binocular  # noqa: E402
from eyecontrol.pursuit.paths import cyclopean_target_path, sine_path  # noqa: E402

# The replayed pursuit follows its path to 1e-4 deg (the paper plant's tracking at 100 Hz drive samples is 4e-5 deg)
PURSUIT_TRACK_DEG = 1e-4


def test_six_muscles_pursue_a_listing_path_holding_its_torsion():
    r = pursue(sine_path(math.radians(10), 0.5, math.radians(45), duration=2.0), UPAT)
    s = r.summary()
    assert s["status"] == "tracked" and s["muscles"] == list(SIX_MUSCLES)
    assert s["max_tracking_error_deg"] < PURSUIT_TRACK_DEG and s["max_torsion_deg"] < PURSUIT_TRACK_DEG
    assert s["max_torque_residual_Nm"] < 1e-12 and s["min_drive_N"] >= 0


def test_both_eyes_pursue_under_l2_on_fixed_pulleys_with_six_muscles():
    target = cyclopean_target_path(sine_path(math.radians(10), 0.5, math.radians(90), duration=2.0), 0.4)
    r = pursue_binocular(target, Head.symmetric(UPAT), rule="l2", pulleys="fixed")
    assert r.feasible and r.summary()["max_tracking_error_deg"] < PURSUIT_TRACK_DEG
