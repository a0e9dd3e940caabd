"""``export-osim`` for any plant: every muscle by its anatomical name, the UPAT eye's own points, K3, f_max.

The specification tests run without OpenSim.  The others run wherever ``opensim`` is installed and skip
otherwise, as tests/test_opensim_bridge.py does (OpenSim runs in the bridge's worker process: it cannot be
imported into a process that has imported casadi).

The exported file is read back with :func:`eyecontrol.opensim.osim_reader.read_osim` and its path points
are mapped into eyecontrol's eye frame the way an importer must for this model: through the head's weld to
ground (the head frame is eyecontrol's ``h1, h2, h3``, turned so that ground keeps OpenSim's x anterior,
y up, z right), then :func:`eyecontrol.presets.opensim_to_eye_frame`.  ``eyecontrol import-osim``
(:func:`eyecontrol.opensim.eye_import.plant_from_osim`) does that, and reads this model's orbit (an
ExpressionBasedBushingForce and nine point dampers): export -> import gives back the plant (the tests of
``import-osim`` below), and files edited into forms it cannot map are refused, naming the element.
"""

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from eyecontrol import InvalidInput, PlantParams, preset
from eyecontrol.geometry import insertion_points, matrix_to_rotvec, moment_arms, pulley_points, rotvec_to_matrix
from eyecontrol.names import RECTI, SIX_MUSCLES
from eyecontrol.opensim.analysis import rotation_vectors_of
from eyecontrol.opensim.export import check_model_file
from eyecontrol.opensim.eye_import import plant_from_osim
from eyecontrol.opensim.model import (INSERTION_LIFT, ORIGIN_BEHIND_PULLEY_M, elastic_moments, eye_layout,
                                      model_spec)
from eyecontrol.opensim.orbit import elastic_moment_expressions, gimbal_angles, gimbal_matrix, gimbal_rates
from eyecontrol.opensim.osim_reader import OsimError, _xyz_body_fixed, read_osim
from eyecontrol.opensim.runtime import opensim_available, run_worker
from eyecontrol.paths import elastic_torque, path_state
from eyecontrol.presets import opensim_to_eye_frame
from eyecontrol.saccade.holding import REST_TONE_N
from tolerances import OSIM_ORBIT_TORQUE_REL, OSIM_PATH_M

needs_opensim = pytest.mark.skipif(not opensim_available(), reason='needs OpenSim: pip install "eyecontrol[opensim]"')

UPAT = preset("upat")
PAPER = PlantParams.paper()
# The round trip through the file [m]: OpenSim writes every double with 17 significant digits, and
# the weld's quarter turn maps coordinates onto each other up to cos(pi/2) = 6e-17 (observed 5e-18 m).
ROUND_TRIP_M = 1e-9
LEPTON_NAMES = {"sin": math.sin, "cos": math.cos, "atan": math.atan, "sqrt": math.sqrt, "abs": abs}


def _evaluate(expressions, q):
    """The bushing's expressions, read by Python: the same syntax as OpenSim's Lepton for these operations."""
    names = dict(LEPTON_NAMES, theta_x=q[0], theta_y=q[1], theta_z=q[2])
    return np.array([eval(e, {"__builtins__": {}}, names) for e in expressions])  # noqa: S307 - our own strings


def _insertions(params):
    """``rho_i c_i`` [m]: the plant's insertion points at primary position."""
    rho = np.full(params.n_muscles, params.radius) if params.insertion_radii is None \
        else np.asarray(params.insertion_radii)
    return rho[:, None] * insertion_points(params)


# --------------------------------------------------------------------------- the specification


def test_the_paper_recti_keep_their_names_and_the_recti_key():
    eye = model_spec(PAPER)["eyes"][0]
    assert [m["name"] for m in eye["muscles"]] == list(RECTI)
    assert eye["recti"] is eye["muscles"]
    assert [m["muscle"] for m in eye["muscles"]] == list(RECTI)


def test_six_muscles_are_named_by_their_anatomical_names_on_both_eyes():
    spec = model_spec(UPAT, binocular=True)
    for eye, prefix in zip(spec["eyes"], ("left_", "right_")):
        assert [m["name"] for m in eye["muscles"]] == [prefix + m for m in SIX_MUSCLES]
        assert "recti" not in eye  # the four-recti key names only the paper's muscles
    assert spec["wrap"] == "exact" and spec["name"] == "eyecontrol_binocular_path-actuator_exact"


def test_a_wrap_plant_is_laid_out_on_its_own_points():
    """Origins, pulleys and insertions rho_i c_i as the plant has them: no via point, no lift (all outside r)."""
    lay = eye_layout(UPAT)
    assert lay.vias is None
    np.testing.assert_array_equal(lay.origins, np.array(UPAT.origins))
    np.testing.assert_array_equal(lay.pulleys, pulley_points(UPAT))
    np.testing.assert_allclose(lay.insertions, _insertions(UPAT), rtol=0, atol=1e-18)
    assert np.linalg.norm(lay.insertions, axis=1).min() > UPAT.radius * (1 + INSERTION_LIFT)
    points = model_spec(UPAT)["eyes"][0]["muscles"][4]["points"]
    assert [p[:2] for p in points] == [["origin", "head"], ["pulley", "head"], ["insertion", "globe"]]


def test_insertions_at_the_sphere_are_lifted_and_origins_default_behind_the_pulley():
    """The paper's recti as a 'wrap' plant: insertions at r go to (1 + lift) r, origins 40 mm behind the pulley."""
    params = PAPER.replace(path="wrap")
    lay = eye_layout(params)
    assert lay.vias is None
    np.testing.assert_allclose(lay.insertions, (1 + INSERTION_LIFT) * params.radius * insertion_points(params),
                               rtol=0, atol=1e-18)
    p = pulley_points(params)
    np.testing.assert_allclose(lay.origins - p, ORIGIN_BEHIND_PULLEY_M * p / np.linalg.norm(p, axis=1)[:, None],
                               rtol=0, atol=1e-17)


def test_the_via_point_is_refused_for_a_wrap_plant():
    with pytest.raises(InvalidInput, match="the via point models the paper's great-circle"):
        model_spec(UPAT, wrap="via-point")
    assert model_spec(PAPER)["wrap"] == "via-point"  # the paper's default is unchanged


def test_degroote_muscles_take_the_plants_strengths_and_lengths():
    spec = model_spec(UPAT, actuator="degroote")
    muscles = spec["eyes"][0]["muscles"]
    assert [m["properties"]["max_isometric_force"] for m in muscles] == list(UPAT.f_max)
    assert [m["properties"]["optimal_fiber_length"] for m in muscles] == list(UPAT.l_opt)
    assert [m["properties"]["tendon_slack_length"] for m in muscles] == list(UPAT.tendon_slack)
    assert all(m["max_control"] == 1.0 for m in muscles)  # an excitation of at most 1: f <= f_max
    # the default activations hold primary position at rest: tensions about the resting tone, zero torque
    f = np.array([m["default_activation"] for m in muscles]) * np.array(UPAT.f_max)
    assert np.all(f > 0) and abs(f.mean() - REST_TONE_N) < 0.01
    np.testing.assert_allclose(np.einsum("i,ij->j", f, moment_arms(np.zeros(3), UPAT)), 0.0, atol=1e-15)
    # the paper's recti keep the shared 1000 N muscle and its bounds
    assert all("properties" not in m for m in model_spec(PAPER, actuator="degroote")["eyes"][0]["recti"])


def test_the_elastic_moments_carry_the_cubic_stiffness():
    """(K + K3 |u|^2) W^T u against eyecontrol's elastic torque; K3 = 0 leaves the orbit's expressions as they were."""
    assert elastic_moments(PAPER.K) == elastic_moment_expressions(PAPER.K)
    expressions = elastic_moments(UPAT.K, UPAT.K3)
    rng = np.random.default_rng(11)
    for q in [np.zeros(3), np.array([1e-9, -2e-9, 3e-9]), *rng.uniform(-1.2, 1.2, (40, 3))]:
        u = matrix_to_rotvec(gimbal_matrix(q))
        expected = gimbal_rates(q).T @ elastic_torque(u, UPAT)
        scale = UPAT.K * max(float(np.linalg.norm(u)), 1e-300)
        np.testing.assert_allclose(_evaluate(expressions, q), expected, rtol=0, atol=OSIM_ORBIT_TORQUE_REL * scale)


# --------------------------------------------------------------------------- the exported files


def _export(folder, name, *options):
    out = folder / f"{name}.osim"
    proc = subprocess.run([sys.executable, "-m", "eyecontrol", "export-osim", "--output", str(out), "--json",
                           *options], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return out, json.loads(proc.stdout)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    if not opensim_available():
        pytest.skip('needs OpenSim: pip install "eyecontrol[opensim]"')
    folder = tmp_path_factory.mktemp("six")
    cases = {"upat": ("--preset", "upat", "--actuator", "degroote"),
             "upat-path": ("--preset", "upat"),
             "upat-binocular": ("--preset", "upat", "--actuator", "degroote", "--binocular"),
             "paper": ("--actuator", "degroote"),
             "paper-exact": ("--actuator", "degroote", "--wrap", "exact")}
    return {name: _export(folder, name, *options) for name, options in cases.items()}


def _rotation(angles):
    return np.array(_xyz_body_fixed(tuple(angles)))


def _eye_frame_paths(path):
    """Every muscle's path points [m] in eyecontrol's eye frame, from its globe's centre, by muscle name.

    Each body's pose in ground at the default coordinates (all zero) is composed along the joints
    (``p_parent = R_p R_c^T (p_child - t_c) + t_p`` with each joint frame's offset ``(R, t)``), each point
    is taken to ground and from its eye's centre there, and :func:`opensim_to_eye_frame` maps it for the
    eye's side (``right_`` muscles are the mirrored eye).  What the importer would have to do.
    """
    model = read_osim(path)
    by_child = {j.child: j for j in model.joints}

    def pose(body):
        if body == model.bodies[0]:
            return np.eye(3), np.zeros(3)
        joint = by_child[body]
        R_parent, t_parent = pose(joint.parent)
        R = _rotation(joint.parent_orientation) @ _rotation(joint.child_orientation).T
        t = np.array(joint.parent_translation) - R @ np.array(joint.child_translation)
        return R_parent @ R, R_parent @ t + t_parent

    out = {}
    for muscle in model.muscles:
        centre = pose(muscle.points[-1].body)[1]
        ground = np.array([pose(p.body)[0] @ np.array(p.location) + pose(p.body)[1] for p in muscle.points])
        side = "right" if muscle.name.startswith("right_") else "left"
        out[muscle.name] = (opensim_to_eye_frame(ground - centre, side), muscle)
    return model, out


@needs_opensim
def test_exported_six_muscle_models_load_without_warnings(exported):
    for name in ("upat", "upat-path", "upat-binocular"):
        path, payload = exported[name]
        check = check_model_file(str(path))
        assert check.warnings == [], check.log
        n_eyes = 2 if "binocular" in name else 1
        assert check.coordinates == payload["coordinates"] and len(check.coordinates) == 3 * n_eyes
        actuator = "PathActuator" if name == "upat-path" else "DeGrooteFregly2016Muscle"
        assert [m for m, kind in check.forces.items() if kind == actuator] == payload["muscles"]
        assert len(payload["muscles"]) == 6 * n_eyes and "recti" not in payload
        assert payload["wrap"] == "exact" and payload["plant"] == "upat"


@needs_opensim
def test_the_paper_payload_keeps_recti_and_adds_muscles(exported):
    payload = exported["paper"][1]
    assert payload["recti"] == payload["muscles"] == list(RECTI)
    assert payload["controls"] == "drive / 1000 N" and payload["wrap"] == "via-point"


@needs_opensim
@pytest.mark.parametrize("name", ["upat", "upat-binocular"])
def test_the_file_gives_back_the_plants_points_strengths_and_lengths(exported, name):
    """Origins, pulleys and insertions rho_i c_i within 1e-9 m, f_max, l_opt and tendon slack as the plant's."""
    model, paths = _eye_frame_paths(exported[name][0])
    assert len(paths) == (12 if "binocular" in name else 6)
    for muscle_name, (points, muscle) in paths.items():
        i = UPAT.index(muscle_name.removeprefix("left_").removeprefix("right_"))
        globe = muscle_name.removesuffix(UPAT.muscles[i]) + "globe"  # left_globe for left_lateral_rectus
        assert [p.body for p in muscle.points] == ["head", "head", globe]
        np.testing.assert_allclose(points[0], UPAT.origins[i], rtol=0, atol=ROUND_TRIP_M)
        np.testing.assert_allclose(points[1], pulley_points(UPAT)[i], rtol=0, atol=ROUND_TRIP_M)
        np.testing.assert_allclose(points[2], _insertions(UPAT)[i], rtol=0, atol=ROUND_TRIP_M)
        assert (muscle.max_isometric_force, muscle.optimal_fiber_length, muscle.tendon_slack_length) == \
            (UPAT.f_max[i], UPAT.l_opt[i], UPAT.tendon_slack[i])
        assert len(muscle.wraps) == 1
    spheres = {s.name: s for s in model.wrap_spheres}
    assert {s.radius for s in spheres.values()} == {UPAT.radius}
    assert all(s.translation == (0.0, 0.0, 0.0) for s in spheres.values())


@needs_opensim
def test_the_paper_file_has_its_via_point_and_lifted_insertion(exported):
    """The paper's recti: origin, pulley, via point at 1.05 r, insertion at (1 + 1e-6) r, all on the plant's rays."""
    _, paths = _eye_frame_paths(exported["paper"][0])
    lay = eye_layout(PAPER)
    for i, muscle_name in enumerate(RECTI):
        points, muscle = paths[muscle_name]
        for k, expected in enumerate((lay.origins[i], lay.pulleys[i], lay.vias[i], lay.insertions[i])):
            np.testing.assert_allclose(points[k], expected, rtol=0, atol=ROUND_TRIP_M)
        np.testing.assert_allclose(points[1], pulley_points(PAPER)[i], rtol=0, atol=ROUND_TRIP_M)
        assert muscle.max_isometric_force == 1000.0


# --------------------------------------------------------------------------- import-osim reads the export back

# K, K3, B and J through the file: OpenSim writes every double with 17 significant digits and the bushing's K
# and K3 and the dampers' c as Python's repr, so nothing is rounded; the importer takes K and K3 as written,
# B = 2 c L^2 rho^2 (orbit.damper_layout) and the plant stores K / r^2, B / r^2 and J / r^2: a few ulps.
IMPORT_REL = 1e-12
DAMPERS = ["orbit_elasticity"] + [f"orbit_viscosity_{k}" for k in range(1, 10)]


def _assert_same_globe_and_orbit(params, plant, K3):
    assert params.K == pytest.approx(plant.K, rel=IMPORT_REL)
    assert params.B == pytest.approx(plant.B, rel=IMPORT_REL)
    assert params.J == pytest.approx(plant.J, rel=IMPORT_REL)
    assert params.K3 == pytest.approx(K3, rel=IMPORT_REL, abs=0.0)
    assert (params.mass, params.radius, params.muscles) == (plant.mass, plant.radius, plant.muscles)


@needs_opensim
def test_import_osim_gives_back_the_exported_plant(exported):
    params, summary = plant_from_osim(exported["upat"][0], side="left")
    for field in ("origins", "pulleys"):
        np.testing.assert_allclose(getattr(params, field), getattr(UPAT, field), rtol=0, atol=ROUND_TRIP_M)
    np.testing.assert_allclose(_insertions(params), _insertions(UPAT), rtol=0, atol=ROUND_TRIP_M)
    assert params.f_max == UPAT.f_max and params.K3 == pytest.approx(UPAT.K3, rel=1e-12)
    _assert_same_globe_and_orbit(params, UPAT, UPAT.K3)
    assert (params.l_opt, params.tendon_slack, params.path) == (UPAT.l_opt, UPAT.tendon_slack, "wrap")
    assert summary["orbit_forces"] == DAMPERS and summary["eye_body"] == "globe"


@needs_opensim
def test_import_osim_reads_the_left_eye_of_the_binocular_export(exported):
    """The eye joint's parent frame at +ipd/2 in the head, the head turned in ground: the centre is composed."""
    params, summary = plant_from_osim(exported["upat-binocular"][0])
    assert summary["side"] == "left" and summary["eye_joint"] == "left_eye"  # from the name left_globe
    for field in ("origins", "pulleys"):
        np.testing.assert_allclose(getattr(params, field), getattr(UPAT, field), rtol=0, atol=ROUND_TRIP_M)
    np.testing.assert_allclose(_insertions(params), _insertions(UPAT), rtol=0, atol=ROUND_TRIP_M)
    _assert_same_globe_and_orbit(params, UPAT, UPAT.K3)
    assert summary["orbit_forces"] == ["left_" + name for name in DAMPERS]


@needs_opensim
def test_import_osim_gives_back_the_papers_four_recti(exported):
    """Exact wrapping: the paper's pulleys, its insertion directions at the lifted radius, K3 = 0.

    What the file cannot carry comes back as the export has it: the paths are ``"wrap"`` paths (the
    paper's are ``"arc"``), the origins are the exporter's (40 mm behind the pulleys), and the strengths
    and lengths are the DeGroote muscles' (the paper gives none).
    """
    params, summary = plant_from_osim(exported["paper-exact"][0], side="left")
    lay = eye_layout(PAPER, wrap="exact")
    np.testing.assert_allclose(params.pulleys, pulley_points(PAPER), rtol=0, atol=ROUND_TRIP_M)
    np.testing.assert_allclose(params.origins, lay.origins, rtol=0, atol=ROUND_TRIP_M)
    np.testing.assert_allclose(_insertions(params), lay.insertions, rtol=0, atol=ROUND_TRIP_M)
    np.testing.assert_allclose(params.insertions, insertion_points(PAPER), rtol=0, atol=1e-12)
    np.testing.assert_allclose(params.insertion_radii, (1 + INSERTION_LIFT) * PAPER.radius, rtol=1e-15)
    _assert_same_globe_and_orbit(params, PAPER, 0.0)
    assert params.K3 == 0.0 and params.f_max == (1000.0,) * 4 and params.path == "wrap"
    assert summary["orbit_forces"] == DAMPERS


@needs_opensim
def test_import_osim_takes_the_via_point_as_the_effective_origin(exported):
    """The via-point layout: the last fixed point before the insertion is the via point at 1.05 r on each ray."""
    params, _ = plant_from_osim(exported["paper"][0], side="left")
    lay = eye_layout(PAPER)
    np.testing.assert_allclose(params.pulleys, lay.vias, rtol=0, atol=ROUND_TRIP_M)
    np.testing.assert_allclose(params.origins, lay.origins, rtol=0, atol=ROUND_TRIP_M)
    _assert_same_globe_and_orbit(params, PAPER, 0.0)


def test_import_osim_still_reads_the_upat_files_coordinate_forces():
    from pathlib import Path

    params, summary = plant_from_osim(Path(__file__).parent / "data" / "UPAT_Eye_Model_Passive_Pulleys_v4.osim")
    assert params == UPAT
    assert summary["orbit_forces"] == ["add_adb_tissue", "sup_inf_tissue", "inc_exc_tissue"]


def _replace(text, old, new, within=None):
    """``text`` with the first ``old`` in the element ``within`` (an opening tag) replaced by ``new``."""
    start = text.index(within) if within else 0
    end = text.index("</" + within[1:].split()[0] + ">", start) if within else len(text)
    assert old in text[start:end], old
    return text[:start] + text[start:end].replace(old, new, 1) + text[end:]


WELD = '<WeldJoint name="head_to_ground">'
BUSHING = '<ExpressionBasedBushingForce name="orbit_elasticity">'
QUARTER = "<orientation>0 1.5707963267948966 0</orientation>"
BAD_FILES = {
    "weld-turned-in-ground": (
        lambda t: _replace(t, QUARTER, "<orientation>0 1.2 0</orientation>", WELD),
        r"WeldJoint 'head_to_ground' welds body 'head' to 'ground' turned by its frames \(X-Y-Z angles "
        r"\[0\.0, 68\.754935, 0\.0\] deg in 'ground', \[0\.0, 0\.0, 0\.0\] deg in 'head'\), not by quarter turns"),
    "weld-turned-in-head": (
        lambda t: _replace(t, "<orientation>0 0 0</orientation>", "<orientation>0.1 0 0</orientation>", WELD),
        r"WeldJoint 'head_to_ground' .* \[5\.729578, 0\.0, 0\.0\] deg in 'head'\), not by quarter turns"),
    "head-on-a-pin": (
        lambda t: t.replace(WELD, '<PinJoint name="head_to_ground">').replace("</WeldJoint>", "</PinJoint>"),
        r"the parent frame of Joint 'eye' is fixed in body 'head', which PinJoint 'head_to_ground' joins to "
        r"'ground'; only points in 'ground' or in a body welded to it \(a WeldJoint\)"),
    "bushing-linear-in-the-angles": (
        lambda t: re.sub(r"<Mx_expression>.*?</Mx_expression>", "<Mx_expression>0.002225*theta_x</Mx_expression>",
                         t, count=1),
        r"ExpressionBasedBushingForce 'orbit_elasticity': its moments are not of the form \(K \+ K3 \|u\|\^2\) "
        r"W\(q\)\^T u"),
    "bushing-with-its-own-damping": (
        lambda t: _replace(t, "<Fz_expression>0.0</Fz_expression>",
                           "<Fz_expression>0.0</Fz_expression><rotational_damping>0 0 0.1</rotational_damping>"),
        r"ExpressionBasedBushingForce 'orbit_elasticity': <rotational_damping> is \(0\.0, 0\.0, 0\.1\)"),
    "bushing-off-the-centre": (
        lambda t: _replace(t, "<translation>0 0 0</translation>", "<translation>0.001 0 0</translation>", BUSHING),
        r"ExpressionBasedBushingForce 'orbit_elasticity': its frames must be the eye joint's"),
    "damper-linear-in-the-speed": (
        lambda t: _replace(t, "*d*d*ddot</expression>", "*ddot</expression>"),
        r"ExpressionBasedPointToPointForce 'orbit_viscosity_1': the tension '[0-9.]+\*ddot' is not of the form "
        r"c\*d\^2\*ddot"),
    "a-damper-missing": (
        lambda t: re.sub(r'<ExpressionBasedPointToPointForce name="orbit_viscosity_5">.*?'
                         r"</ExpressionBasedPointToPointForce>", "", t, count=1, flags=re.S),
        r"the 8 point dampers on the eye body 'globe' .* do not give an isotropic viscous torque -B omega"),
}


@needs_opensim
@pytest.mark.parametrize("case", list(BAD_FILES))
def test_import_osim_refuses_what_it_cannot_map_naming_the_element(exported, tmp_path, case):
    edit, match = BAD_FILES[case]
    path = tmp_path / f"{case}.osim"
    path.write_text(edit(exported["upat"][0].read_text(encoding="utf-8")), encoding="utf-8")
    with pytest.raises(OsimError, match=match):
        plant_from_osim(path, side="left")


@needs_opensim
def test_import_osim_exits_2_on_a_turned_weld(exported, tmp_path, capsys):
    from eyecontrol.cli import main

    path = tmp_path / "turned.osim"
    path.write_text(_replace(exported["upat"][0].read_text(encoding="utf-8"), QUARTER,
                             "<orientation>0.3 1.5707963267948966 0</orientation>", WELD), encoding="utf-8")
    code = main(["import-osim", str(path), "-o", str(tmp_path / "plant.toml"), "--eye", "left"])
    err = capsys.readouterr().err
    assert code == 2 and "WeldJoint 'head_to_ground'" in err and "not by quarter turns" in err
    assert not (tmp_path / "plant.toml").exists()


# --------------------------------------------------------------------------- OpenSim's mechanics


def _opensim_arms(spec, u):
    """Moment-arm vectors (n, N, 3) [m] of one eye's N muscles at rotation vectors ``u`` (n, 3), at rest.

    As :func:`eyecontrol.opensim.analysis.path_kinematics` measures them (which counts four recti): the
    lengthening speed at angular velocity ``omega = h_k`` (``q' = W^-1 h_k``) is ``-a . h_k``.
    """
    q = gimbal_angles(rotvec_to_matrix(u))
    W_inv = np.linalg.inv(gimbal_rates(q))
    qs = np.repeat(q, 3, axis=0)
    qdots = np.stack([W_inv[:, :, k] for k in range(3)], axis=1).reshape(-1, 3)
    out = run_worker({"task": "paths", "spec": spec, "q": qs.tolist(), "qdot": qdots.tolist()})
    n, m = len(u), len(spec["eyes"][0]["muscles"])
    speed = np.array(out["lengthening_speed"]).reshape(n, 3, m)
    return -np.moveaxis(speed, 1, -1), np.array(out["length"]).reshape(n, 3, m)[:, 0]


@needs_opensim
def test_upat_moment_arms_in_opensim_are_the_plants():
    """At primary position (where the six paths wrap) and at 30 orientations (a third of the paths straight)."""
    spec = model_spec(UPAT)
    arm, _ = _opensim_arms(spec, np.zeros((1, 3)))
    np.testing.assert_allclose(arm[0], moment_arms(np.zeros(3), UPAT), rtol=0, atol=OSIM_PATH_M)
    u = np.random.default_rng(1).uniform(-0.6, 0.6, (30, 3))
    arm, length = _opensim_arms(spec, u)
    state = path_state(rotvec_to_matrix(u), UPAT)
    assert 0.1 < np.mean(~state.wrapped) < 0.9  # both branches of the "wrap" path are exercised
    np.testing.assert_allclose(arm, state.moment_arms, rtol=0, atol=OSIM_PATH_M)
    # the path from the pulley on is eyecontrol's; OpenSim's adds the fixed segment from the origin
    origin_to_pulley = np.linalg.norm(np.array(UPAT.origins) - pulley_points(UPAT), axis=1)
    np.testing.assert_allclose(length - origin_to_pulley, state.lengths, rtol=0, atol=OSIM_PATH_M)


@needs_opensim
def test_upat_orbit_torques_include_the_cubic_term_in_opensim():
    """OpenSim's accelerations with slack muscles: J omega' = -(K + K3 |u|^2) u - B omega at random states."""
    rng = np.random.default_rng(7)
    q, qdot = rng.uniform(-0.7, 0.7, (6, 3)), rng.uniform(-10, 10, (6, 3))
    out = run_worker({"task": "accelerations", "spec": model_spec(UPAT), "q": q.tolist(), "qdot": qdot.tolist(),
                      "controls": [0.0] * 6})
    for qk, vk, ak in zip(q, qdot, np.array(out["qddot"])):
        W = gimbal_rates(qk)
        sa, ca, sb, cb = math.sin(qk[0]), math.cos(qk[0]), math.sin(qk[1]), math.cos(qk[1])
        W_dot = np.array([[0, 0, cb * vk[1]],
                          [0, -sa * vk[0], -ca * cb * vk[0] + sa * sb * vk[1]],
                          [0, ca * vk[0], -sa * cb * vk[0] - ca * sb * vk[1]]])
        u = rotation_vectors_of(qk)[0]
        torque = -elastic_torque(u, UPAT) - UPAT.B * (W @ vk)
        atol = OSIM_ORBIT_TORQUE_REL * np.abs(torque).max()
        assert np.linalg.norm(UPAT.K3 * (u @ u) * u) > 1e6 * atol  # without the cubic term this would fail
        np.testing.assert_allclose(UPAT.J * (W @ ak + W_dot @ vk), torque, rtol=0, atol=atol)


@needs_opensim
def test_upat_degroote_default_activations_hold_primary_position():
    """At rest at primary under the default activations as controls: accelerations ~1e-9 of the tone's."""
    spec = model_spec(UPAT, actuator="degroote")
    controls = [m["default_activation"] for m in spec["eyes"][0]["muscles"]]
    out = run_worker({"task": "accelerations", "spec": spec, "q": [[0.0] * 3], "qdot": [[0.0] * 3],
                      "controls": controls})
    tone_acceleration = REST_TONE_N * UPAT.radius / UPAT.J  # one muscle's tone on its arm [rad/s^2]
    assert np.abs(out["qddot"]).max() < 1e-6 * tone_acceleration


def test_a_via_point_for_the_upat_plant_exits_2_before_opensim_starts(tmp_path, capsys):
    from eyecontrol.cli import main

    code = main(["export-osim", "--output", str(tmp_path / "eye.osim"), "--preset", "upat", "--wrap", "via-point"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "the via point models the paper's great-circle ('arc') paths" in err
    assert not list(tmp_path.iterdir())
