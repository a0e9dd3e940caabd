"""The standard-library ``.osim`` reader: the UPAT eye model, frames and units, and bad files."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from eyecontrol.errors import InvalidInput
from eyecontrol.opensim.osim_reader import OsimError, OsimModel, read_osim

UPAT = Path(__file__).parent / "data" / "UPAT_Eye_Model_Passive_Pulleys_v4.osim"

UPAT_MUSCLES = ("r_Lateral_Rectus", "r_Medial_Rectus", "r_Superior_Rectus", "r_Inferior_Rectus",
                "r_Superior_Oblique", "r_Inferior_Oblique")


@pytest.fixture(scope="module")
def upat() -> OsimModel:
    return read_osim(UPAT)


@pytest.fixture(scope="module")
def upat_xml() -> dict[str, ET.Element]:
    """The file's muscles, by name, queried with ElementTree independently of the reader."""
    root = ET.parse(UPAT).getroot()
    return {m.get("name"): m for m in root.findall("./Model/ForceSet/objects/Millard2012EquilibriumMuscle")}


# --------------------------------------------------------------------------- the UPAT file


def test_upat_muscles_as_in_file(upat: OsimModel, upat_xml: dict[str, ET.Element]) -> None:
    assert tuple(m.name for m in upat.muscles) == UPAT_MUSCLES
    assert tuple(upat_xml) == UPAT_MUSCLES
    for m in upat.muscles:
        elem = upat_xml[m.name]
        assert m.type == "Millard2012EquilibriumMuscle"
        assert m.max_isometric_force == float(elem.findtext("max_isometric_force"))
        assert m.optimal_fiber_length == float(elem.findtext("optimal_fiber_length"))
        assert m.tendon_slack_length == float(elem.findtext("tendon_slack_length"))
        xml_points = elem.findall("./GeometryPath/PathPointSet/objects/PathPoint")
        assert len(m.points) == len(xml_points) == 3
        assert [p.name for p in m.points] == [p.get("name") for p in xml_points]
        for p, x in zip(m.points, xml_points):
            assert p.location == tuple(float(v) for v in x.findtext("location").split())
        assert m.points[0].body == "ground" and m.points[1].body == "ground"   # origin, pulley
        assert m.points[-1].body == "r_eye"                                     # insertion
        assert m.properties["pennation_angle_at_optimal"] == 0.0
        assert "ignore_tendon_compliance" not in m.properties                   # a boolean, not a number


def test_upat_peak_forces_match_six_muscles_table(upat: OsimModel) -> None:
    # F_max [N] as listed in /work/shared/SIX-MUSCLES.md (rounded there).
    table = {"r_Lateral_Rectus": 1.471, "r_Medial_Rectus": 1.574, "r_Superior_Rectus": 1.1768,
             "r_Inferior_Rectus": 1.4269, "r_Superior_Oblique": 0.6031, "r_Inferior_Oblique": 0.559}
    for name, f in table.items():
        assert upat.muscle(name).max_isometric_force == pytest.approx(f, rel=1e-9)
    # the insertion of the lateral rectus, 6.5 mm forward and 10.1 mm to the right, in r_eye
    assert upat.muscle("r_Lateral_Rectus").insertion.location == pytest.approx((0.0065, 0.0, 0.0101))


def test_upat_wraps(upat: OsimModel) -> None:
    spheres = {w.name: w for w in upat.wrap_spheres}
    assert set(spheres) == {"right_eye_wrap", "right_eye_wrap2"}
    for w in spheres.values():
        assert w.body == "r_eye" and w.radius == pytest.approx(0.012) and w.translation == (0.0, 0.0, 0.0)
        assert w.kind == "WrapEllipsoid"                    # an ellipsoid with three equal semi-axes
    assert spheres["right_eye_wrap"].rotation == pytest.approx((0.7854, 0.0, 0.0))
    for m in upat.muscles:
        assert m.wraps == (("right_eye_wrap2",) if "Oblique" in m.name else ("right_eye_wrap",))


def test_upat_eye_joint(upat: OsimModel) -> None:
    assert upat.length_unit == "meters"
    assert upat.bodies == ("ground", "r_eye", "l_eye")
    joint = upat.eye_joint()
    assert (joint.name, joint.type, joint.parent, joint.child) == ("Right_Eye_Joint", "CustomJoint", "ground", "r_eye")
    assert [c.name for c in joint.coordinates] == ["r_eye_add_abd", "r_eye_sup_inf", "r_eye_inc_exc"]
    assert all(c.motion_type == "rotational" and c.joint == joint.name for c in joint.coordinates)
    assert [c.range[1] for c in joint.coordinates] == pytest.approx([math.radians(40)] * 2 + [math.radians(10)],
                                                                     abs=1e-5)
    left = upat.joint("Left_Eye_Joint")                 # its parent is an offset frame, 62 mm to the left
    assert (left.parent, left.child) == ("ground", "l_eye")
    assert left.parent_translation == pytest.approx((0.0, 0.0, -0.062))


def test_upat_orbital_tissue(upat: OsimModel) -> None:
    assert [(f.name, f.type) for f in upat.other_forces] == [
        ("add_adb_tissue", "ExpressionBasedCoordinateForce"),
        ("sup_inf_tissue", "ExpressionBasedCoordinateForce"),
        ("inc_exc_tissue", "ExpressionBasedCoordinateForce")]
    coords = {c.name for c in upat.eye_joint().coordinates}
    for f in upat.other_forces:
        text = upat.other_force_text[f.name]
        assert text["coordinate"] in coords
        assert "qdot" in text["expression"]


# --------------------------------------------------------------------------- small files

JOINT = """
<BallJoint name="orbit">
  <socket_parent_frame>ground_offset</socket_parent_frame>
  <socket_child_frame>eye_offset</socket_child_frame>
  <coordinates><Coordinate name="q1"/><Coordinate name="q2"/><Coordinate name="q3"/></coordinates>
  <frames>
    <PhysicalOffsetFrame name="ground_offset">
      <socket_parent>/ground</socket_parent><translation>0 0 {gz}</translation><orientation>0 0 0</orientation>
    </PhysicalOffsetFrame>
    <PhysicalOffsetFrame name="eye_offset">
      <socket_parent>/bodyset/eye</socket_parent>
      <translation>{ex} 0 0</translation><orientation>0 0 1.5707963267948966</orientation>
    </PhysicalOffsetFrame>
  </frames>
</BallJoint>"""

POINT = """<PathPoint name="{name}"><socket_parent_frame>{frame}</socket_parent_frame>
  <location>{loc}</location></PathPoint>"""

MUSCLE = """
<Thelen2003Muscle name="lr">
  <GeometryPath name="path">
    <PathPointSet><objects>{points}</objects></PathPointSet>
    <PathWrapSet><objects><PathWrap name="pw"><wrap_object>globe</wrap_object></PathWrap></objects></PathWrapSet>
  </GeometryPath>
  <max_isometric_force>1.5</max_isometric_force>
  <optimal_fiber_length>{ofl}</optimal_fiber_length>
  <tendon_slack_length>{tsl}</tendon_slack_length>
  <pennation_angle_at_optimal>0.1</pennation_angle_at_optimal>
</Thelen2003Muscle>"""

BUSHING = """
<BushingForce name="tissue">
  <rotational_stiffness>1 2 3</rotational_stiffness><translational_damping>0.5</translational_damping>
  <appliesForce>true</appliesForce>
</BushingForce>"""

MODEL = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
<Model name="tiny">
  <Ground name="ground"/>
  <length_units>{unit}</length_units>
  <force_units>N</force_units>
  <BodySet><objects>
    <Body name="eye">
      <WrapObjectSet><objects>
        <WrapSphere name="globe"><radius>{radius}</radius><translation>0 0 0</translation></WrapSphere>
      </objects></WrapObjectSet>
    </Body>
  </objects></BodySet>
  <JointSet><objects>{joints}</objects></JointSet>
  <ForceSet><objects>{forces}</objects></ForceSet>
</Model>
</OpenSimDocument>
"""


def _points(insertion_frame: str = "/jointset/orbit/eye_offset", insertion: str = "0.01 0 0",
            mm: bool = False) -> str:
    k = 1000 if mm else 1
    return (POINT.format(name="o", frame="/ground", loc=f"{-0.03 * k} 0 {0.01 * k}")
            + POINT.format(name="p", frame="../../../ground_offset", loc="0 0 0")
            + POINT.format(name="i", frame=insertion_frame, loc=insertion))


def _model(*, unit: str = "meters", muscles: str | None = None, joints: str | None = None,
           forces: str = BUSHING, mm: bool = False) -> str:
    k = 1000 if mm else 1
    if muscles is None:
        muscles = MUSCLE.format(points=_points(insertion=f"{0.01 * k} 0 0", mm=mm), ofl=0.04 * k, tsl=0.005 * k)
    if joints is None:
        joints = JOINT.format(gz=0.03 * k, ex=0.001 * k)
    return MODEL.format(unit=unit, radius=0.012 * k, joints=joints, forces=muscles + forces)


def _write(tmp_path: Path, text: str, name: str = "model.osim") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("unit,mm", [("meters", False), ("m", False), ("millimeters", True), ("mm", True)])
def test_offset_frames_and_units(tmp_path: Path, unit: str, mm: bool) -> None:
    m = read_osim(_write(tmp_path, _model(unit=unit, mm=mm)))
    lr = m.muscle("lr")
    assert [p.body for p in lr.points] == ["ground", "ground", "eye"]
    assert lr.points[0].location == pytest.approx((-0.03, 0.0, 0.01))
    assert lr.points[1].location == pytest.approx((0.0, 0.0, 0.03))        # the origin of ground_offset
    # (0.01, 0, 0) in eye_offset, turned 90 deg about z and moved 1 mm along x in the eye body
    assert lr.points[2].location == pytest.approx((0.001, 0.01, 0.0), abs=1e-15)
    assert (lr.optimal_fiber_length, lr.tendon_slack_length) == pytest.approx((0.04, 0.005))
    assert lr.properties == {"pennation_angle_at_optimal": 0.1}
    assert lr.wraps == ("globe",)
    assert m.wrap_spheres[0].radius == pytest.approx(0.012)
    joint = m.eye_joint()
    assert (joint.name, joint.parent, joint.child) == ("orbit", "ground", "eye")
    assert [c.motion_type for c in joint.coordinates] == ["rotational"] * 3
    assert [c.range for c in joint.coordinates] == [(-10.0, 10.0)] * 3     # OpenSim's default range
    assert joint.child_orientation == pytest.approx((0.0, 0.0, math.pi / 2))
    assert m.other_forces[0] == ("tissue", "BushingForce",
                                 {"rotational_stiffness": (1.0, 2.0, 3.0), "translational_damping": 0.5})
    assert m.other_force_text["tissue"] == {"appliesForce": "true"}


def test_opensim3_body_socket(tmp_path: Path) -> None:
    points = (POINT.format(name="o", frame="ground", loc="-0.03 0 0.01")
              + '<PathPoint name="i"><body>eye</body><location>0.01 0 0</location></PathPoint>')
    text = _model(muscles=MUSCLE.format(points=points, ofl=0.04, tsl=0.005)).replace(
        "<socket_parent_frame>ground</socket_parent_frame>", "<body>ground</body>")
    lr = read_osim(_write(tmp_path, text)).muscle("lr")
    assert [(p.body, p.location) for p in lr.points] == [("ground", (-0.03, 0.0, 0.01)), ("eye", (0.01, 0.0, 0.0))]


# --------------------------------------------------------------------------- errors


def _raises(path: Path, pattern: str) -> OsimError:
    with pytest.raises(OsimError, match=pattern) as info:
        read_osim(path).eye_joint()
    assert str(path) in str(info.value)
    assert isinstance(info.value, InvalidInput) and info.value.exit_code == 2
    return info.value


def test_missing_muscle_path(tmp_path: Path) -> None:
    no_path = MUSCLE.format(points="", ofl=0.04, tsl=0.005)
    no_path = re.sub(r"<GeometryPath.*</GeometryPath>", "", no_path, flags=re.S)
    _raises(_write(tmp_path, _model(muscles=no_path)), r"Thelen2003Muscle 'lr'.*muscle 'lr' has no path")
    one_point = MUSCLE.format(points=POINT.format(name="o", frame="/ground", loc="0 0 0"), ofl=0.04, tsl=0.005)
    _raises(_write(tmp_path, _model(muscles=one_point), "one.osim"), r"muscle 'lr' has no path.*1 path point")


@pytest.mark.parametrize("loc", ["0.01 0", "0.01 0 nan", "0.01 zero 0", ""])
def test_bad_location(tmp_path: Path, loc: str) -> None:
    muscle = MUSCLE.format(points=_points(insertion=loc), ofl=0.04, tsl=0.005)
    _raises(_write(tmp_path, _model(muscles=muscle)), r"PathPoint 'i' of muscle 'lr'.*location")


@pytest.mark.parametrize("unit", ["furlongs", "cm"])
def test_unknown_length_unit(tmp_path: Path, unit: str) -> None:
    _raises(_write(tmp_path, _model(unit=unit)), rf"Model 'tiny'.*length_units.*'{unit}'.*unknown unit")


def test_unknown_force_unit(tmp_path: Path) -> None:
    text = _model().replace("<force_units>N</force_units>", "<force_units>kN</force_units>")
    _raises(_write(tmp_path, text), r"Model 'tiny'.*force_units.*'kN'")


def test_unresolved_socket_frame(tmp_path: Path) -> None:
    muscle = MUSCLE.format(points=_points(insertion_frame="/bodyset/eyeball"), ofl=0.04, tsl=0.005)
    _raises(_write(tmp_path, _model(muscles=muscle)), r"PathPoint 'i' of muscle 'lr'.*'/bodyset/eyeball'.*"
                                                      r"does not resolve to a body")


def test_no_eye_joint(tmp_path: Path) -> None:
    points = (POINT.format(name="o", frame="/ground", loc="-0.03 0 0.01")
              + POINT.format(name="i", frame="/bodyset/eye", loc="0.01 0 0"))
    path = _write(tmp_path, _model(joints="", muscles=MUSCLE.format(points=points, ofl=0.04, tsl=0.005)))
    model = read_osim(path)                               # the file itself is fine
    assert model.joints == ()
    _raises(path, r"no eye joint: .* no joint whose child is body 'eye'")


def test_broken_xml(tmp_path: Path) -> None:
    text = _model().replace("</BodySet>", "", 1)
    err = _raises(_write(tmp_path, text), r"not well-formed XML at line \d+")
    line = int(re.search(r"line (\d+)", str(err)).group(1))
    assert "JointSet" in text.splitlines()[line - 1] or "Model" in text.splitlines()[line - 1]


def test_missing_file_and_no_model(tmp_path: Path) -> None:
    _raises(tmp_path / "absent.osim", r"no such file")
    _raises(_write(tmp_path, "<OpenSimDocument><Nothing/></OpenSimDocument>"),
            r"no <Model> element.*OpenSimDocument")
