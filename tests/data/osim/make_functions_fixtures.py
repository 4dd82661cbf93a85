"""Generate functions_40000.osim and functions_30000.osim (same kinematics, two layouts)."""
from pathlib import Path

OUT = str(Path(__file__).resolve().parent) + "/"

BODIES = [  # name, mass, mass_center, inertia (xx yy zz xy xz yz)
    ("a", 2.0, "0 -0.1 0", "0.02 0.01 0.02 0 0 0"),
    ("b", 1.5, "0 -0.15 0.01", "0.015 0.004 0.015 0.001 0 0"),
    ("c", 1.0, "0.01 -0.12 0", "0.01 0.003 0.01 0 0.0005 0"),
    ("d", 0.5, "0 -0.05 0", "0.002 0.001 0.002 0 0 0"),
    ("e", 0.8, "0 -0.08 0", "0.004 0.002 0.004 0 0 0.0002"),
    ("f", 0.6, "0.02 0 0", "0.003 0.003 0.002 0 0 0"),
    ("g", 0.2, "0 0 0.01", "0.0005 0.0005 0.0005 0 0 0"),
]

def C(name, mt, rng, default="0"):
    return dict(name=name, mt=mt, range=rng, default=default)

# Functions: (kind, payload)
SPL_AB = ("SimmSpline", ("-1.2 -0.6 0 0.5 1", "-0.1 -0.02 0 0.04 0.15"))
NCS_AB = ("NaturalCubicSpline", ("-1.2 -0.4 0.3 1", "-0.3 -0.28 -0.27 -0.275"))
PWL_BC = ("PiecewiseLinearFunction", ("-1 -0.2 0.5 1", "-0.02 -0.005 0.01 0.015"))
MUL_BC = ("MultiplierFunction", (("SimmSpline", ("-1 -0.3 0.4 1", "-0.3 -0.05 0.12 0.2")), "0.8"))

# joints: name, type, parent, child, parent offset (t, r), child offset (t, r), coords, spatial transform
JOINTS = [
    dict(name="free_a", type="FreeJoint", parent="ground", child="a",
         p_off=("0.1 0.9 -0.2", "0.1 -0.2 0.3"), c_off=("0 0.05 0", "0 0 0.15"),
         coords=[C("a_rx", "rotational", "-1.5 1.5"), C("a_ry", "rotational", "-1.5 1.5"),
                 C("a_rz", "rotational", "-1.5 1.5"), C("a_tx", "translational", "-1 1"),
                 C("a_ty", "translational", "-1 1"), C("a_tz", "translational", "-1 1")]),
    dict(name="cj_ab", type="CustomJoint", parent="a", child="b",
         p_off=("0.02 -0.3 0.01", "0.05 0.1 -0.1"), c_off=("0 0.15 0.01", "-0.1 0 0.2"),
         coords=[C("ab_flex", "rotational", "-1.2 1"), C("ab_slide", "translational", "-0.05 0.1")],
         st=[("rotation1", "ab_flex", "0 0 1", ("LinearFunction", "1.3 0.05")),
             ("rotation2", "ab_flex", "1 0 0", SPL_AB),
             ("rotation3", "", "0 1 0", ("Constant", "0.2")),
             ("translation1", "ab_slide", "1 1 0", ("PolynomialFunction", "2 1 0.01")),
             ("translation2", "ab_flex", "0 1 0", NCS_AB),
             ("translation3", "", "0 0 1", ("Constant", "0.03"))]),
    dict(name="cj_bc", type="CustomJoint", parent="b", child="c",
         p_off=("0 -0.35 0.02", "0.2 0 0"), c_off=("0.01 0.1 0", "0 -0.15 0.05"),
         coords=[C("bc_q", "rotational", "-1 1"), C("bc_dep", "rotational", "-2 2", "0.1")],
         st=[("rotation1", "bc_q", "1 0 0", ("LinearFunction", "1 0")),
             ("rotation2", "bc_dep", "0 1 0", ("LinearFunction", "1 0")),
             ("rotation3", "bc_q", "0 0 1", MUL_BC),
             ("translation1", "bc_q", "1 0 0", PWL_BC),
             ("translation2", "", "0 1 0", ("Constant", "-0.25")),
             ("translation3", "", "0 0 1", ("Constant", "0"))]),
    dict(name="pin_cd", type="PinJoint", parent="c", child="d",
         p_off=("0.03 -0.2 0", "0.3 0.2 0.1"), c_off=("0 0.08 0", "0 0 -0.25"),
         coords=[C("cd_q", "rotational", "-2 0.5", "-0.3")]),
    dict(name="univ_be", type="UniversalJoint", parent="b", child="e",
         p_off=("0.1 -0.1 0.05", "0 0.4 0"), c_off=("-0.02 0.05 0", "0.1 0 0"),
         coords=[C("be_q1", "rotational", "-1 1"), C("be_q2", "rotational", "-1 1")]),
    dict(name="ball_af", type="BallJoint", parent="a", child="f",
         p_off=("-0.1 0.2 0", "0 0 0.5"), c_off=("0 -0.1 0.03", "0.2 0.1 0"),
         coords=[C("af_rx", "rotational", "-1 1"), C("af_ry", "rotational", "-1 1"),
                 C("af_rz", "rotational", "-1 1")]),
    dict(name="weld_dg", type="WeldJoint", parent="d", child="g",
         p_off=("0 -0.12 0.02", "0.1 0.2 0.3"), c_off=("0.01 0 0", "0 -0.3 0"), coords=[]),
]

COUPLER = dict(name="couple_bc_dep", indep="ab_flex", dep="bc_dep",
               func=("LinearFunction", "-0.6 0.1"))

HEADER = """<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Test fixture: every CustomJoint TransformAxis function type plus the simple joint types,
  OpenSim {layout} layout (Version {ver}).
  Hand-made numbers (not taken from any reference model).
  Tree: ground -FreeJoint free_a-> a -CustomJoint cj_ab-> b -CustomJoint cj_bc-> c
        c -PinJoint pin_cd-> d -WeldJoint weld_dg-> g
        b -UniversalJoint univ_be-> e
        a -BallJoint ball_af-> f
  cj_ab: LinearFunction (slope 1.3, intercept 0.05), SimmSpline, Constant 0.2 on a rotation,
         PolynomialFunction on the oblique (non-unit) translation axis "1 1 0",
         NaturalCubicSpline, Constant 0.03 on a translation.
  cj_bc: PiecewiseLinearFunction on a translation of bc_q, identity LinearFunction on bc_dep, MultiplierFunction
         (SimmSpline scaled by 0.8), Constant -0.25 on a translation.
  Constraint couple_bc_dep: bc_dep = -0.6 * ab_flex + 0.1 (bc_dep is the dependent coordinate,
         ab_flex the independent one, which lives in another joint, cj_ab).
  Note: OpenSim 4.6 has no NaturalCubicSpline class; it reads that tag as SimmSpline
        (Object::renameType), in both layouts.
{extra}  Twin file: {twin}
-->
"""

def ind(s, n):
    pad = " " * n
    return "\n".join(pad + line if line else line for line in s.split("\n"))

def func_xml(f, name_attr):
    kind, p = f
    na = ' name="function"' if name_attr else ""
    if kind == "Constant":
        return f"<Constant{na}>\n  <value>{p}</value>\n</Constant>"
    if kind in ("LinearFunction", "PolynomialFunction"):
        return f"<{kind}{na}>\n  <coefficients>{p}</coefficients>\n</{kind}>"
    if kind in ("SimmSpline", "NaturalCubicSpline", "PiecewiseLinearFunction"):
        return f"<{kind}{na}>\n  <x>{p[0]}</x>\n  <y>{p[1]}</y>\n</{kind}>"
    if kind == "MultiplierFunction":
        inner = ind(func_xml(p[0], False), 4)
        return (f"<{kind}{na}>\n  <function>\n{inner}\n  </function>\n"
                f"  <scale>{p[1]}</scale>\n</{kind}>")
    raise ValueError(kind)

def coord_xml(c, v3):
    mt = f"\n  <motion_type>{c['mt']}</motion_type>" if v3 else ""
    return (f'<Coordinate name="{c["name"]}">{mt}\n  <default_value>{c["default"]}</default_value>\n'
            f'  <default_speed_value>0</default_speed_value>\n  <range>{c["range"]}</range>\n'
            f'  <clamped>false</clamped>\n  <locked>false</locked>\n</Coordinate>')

def st_xml(st, v3):
    out = ["<SpatialTransform>"]
    for (nm, crd, axis, f) in st:
        if v3:
            body = (f"  <function>\n{ind(func_xml(f, False), 4)}\n  </function>\n"
                    f"  <coordinates>{crd}</coordinates>\n  <axis>{axis}</axis>")
        else:
            body = (f"  <coordinates>{crd}</coordinates>\n  <axis>{axis}</axis>\n"
                    f"{ind(func_xml(f, True), 2)}")
        out.append(ind(f'<TransformAxis name="{nm}">\n{body}\n</TransformAxis>', 2))
    out.append("</SpatialTransform>")
    return "\n".join(out)

def body40(b):
    n, m, com, inertia = b
    return (f'<Body name="{n}">\n  <mass>{m}</mass>\n  <mass_center>{com}</mass_center>\n'
            f'  <inertia>{inertia}</inertia>\n</Body>')

def frame40(name, parent_path, t, r):
    return (f'<PhysicalOffsetFrame name="{name}">\n  <socket_parent>{parent_path}</socket_parent>\n'
            f'  <translation>{t}</translation>\n  <orientation>{r}</orientation>\n</PhysicalOffsetFrame>')

def path(b):
    return "/ground" if b == "ground" else f"/bodyset/{b}"

def joint40(j):
    pn, cn = j["parent"] + "_offset", j["child"] + "_offset"
    parts = [f'<{j["type"]} name="{j["name"]}">',
             f"  <socket_parent_frame>{pn}</socket_parent_frame>",
             f"  <socket_child_frame>{cn}</socket_child_frame>"]
    if j["coords"]:
        parts.append("  <coordinates>")
        parts += [ind(coord_xml(c, False), 4) for c in j["coords"]]
        parts.append("  </coordinates>")
    parts.append("  <frames>")
    parts.append(ind(frame40(pn, path(j["parent"]), *j["p_off"]), 4))
    parts.append(ind(frame40(cn, path(j["child"]), *j["c_off"]), 4))
    parts.append("  </frames>")
    if "st" in j:
        parts.append(ind(st_xml(j["st"], False), 2))
    parts.append(f'</{j["type"]}>')
    return "\n".join(parts)

def coupler(v3):
    k = COUPLER
    flag = "<isDisabled>false</isDisabled>" if v3 else "<isEnforced>true</isEnforced>"
    return (f'<CoordinateCouplerConstraint name="{k["name"]}">\n  {flag}\n'
            f'  <coupled_coordinates_function>\n{ind(func_xml(k["func"], False), 4)}\n'
            f'  </coupled_coordinates_function>\n'
            f'  <independent_coordinate_names>{k["indep"]}</independent_coordinate_names>\n'
            f'  <dependent_coordinate_name>{k["dep"]}</dependent_coordinate_name>\n'
            f'  <scale_factor>1</scale_factor>\n</CoordinateCouplerConstraint>')

def write40():
    s = HEADER.format(layout="4.x", ver="40000", extra="",
                      twin="functions_30000.osim (same kinematics, OpenSim 3.x layout).")
    s += '<OpenSimDocument Version="40000">\n  <Model name="functions">\n    <Ground name="ground" />\n'
    s += "    <gravity>0 -9.80665 0</gravity>\n"
    s += '    <BodySet name="bodyset">\n      <objects>\n'
    s += "\n".join(ind(body40(b), 8) for b in BODIES) + "\n      </objects>\n      <groups />\n    </BodySet>\n"
    s += '    <JointSet name="jointset">\n      <objects>\n'
    s += "\n".join(ind(joint40(j), 8) for j in JOINTS) + "\n      </objects>\n      <groups />\n    </JointSet>\n"
    s += '    <ConstraintSet name="constraintset">\n      <objects>\n'
    s += ind(coupler(False), 8) + "\n      </objects>\n      <groups />\n    </ConstraintSet>\n"
    s += "  </Model>\n</OpenSimDocument>\n"
    open(OUT + "functions_40000.osim", "w").write(s)

def joint30(j):
    parts = [f'<{j["type"]} name="{j["name"]}">',
             f'  <parent_body>{j["parent"]}</parent_body>',
             f'  <location_in_parent>{j["p_off"][0]}</location_in_parent>',
             f'  <orientation_in_parent>{j["p_off"][1]}</orientation_in_parent>',
             f'  <location>{j["c_off"][0]}</location>',
             f'  <orientation>{j["c_off"][1]}</orientation>',
             "  <CoordinateSet>"]
    if j["coords"]:
        parts.append("    <objects>")
        parts += [ind(coord_xml(c, True), 6) for c in j["coords"]]
        parts.append("    </objects>")
    else:
        parts.append("    <objects />")
    parts += ["    <groups />", "  </CoordinateSet>", "  <reverse>false</reverse>"]
    if "st" in j:
        parts.append(ind(st_xml(j["st"], True), 2))
    parts.append(f'</{j["type"]}>')
    return "\n".join(parts)

def body30(b, j):
    n, m, com, inertia = b
    inertia = inertia.split()
    names = ["xx", "yy", "zz", "xy", "xz", "yz"]
    s = f'<Body name="{n}">\n  <mass>{m}</mass>\n  <mass_center>{com}</mass_center>\n'
    s += "".join(f"  <inertia_{k}>{v}</inertia_{k}>\n" for k, v in zip(names, inertia))
    if j is None:
        s += "  <Joint />\n"
    else:
        s += "  <Joint>\n" + ind(joint30(j), 4) + "\n  </Joint>\n"
    return s + "</Body>"

def write30():
    extra = ("  3.x layout: each Body owns its Joint; ground is a Body named \"ground\" with an empty\n"
             "  <Joint />; functions sit inside a <function> element; Coordinates carry motion_type;\n"
             "  the constraint uses isDisabled (4.x: isEnforced). The 3.x motion_type is ignored by\n"
             "  OpenSim 4.6 (it derives rotational/translational/coupled from the functions).\n"
             "  All function types of the 4.x twin are OpenSim 3.x function classes, and all joint types\n"
             "  used here existed in 3.x, so nothing is left out.\n")
    s = HEADER.format(layout="3.x", ver="30000", extra=extra,
                      twin="functions_40000.osim (same kinematics, OpenSim 4.x layout).")
    s += '<OpenSimDocument Version="30000">\n  <Model name="functions">\n'
    s += "    <gravity>0 -9.80665 0</gravity>\n"
    s += "    <BodySet>\n      <objects>\n"
    by_child = {j["child"]: j for j in JOINTS}
    ground = ("ground", 0, "0 0 0", "0 0 0 0 0 0")
    order = ["a", "b", "c", "d", "e", "f", "g"]
    bmap = {b[0]: b for b in BODIES}
    s += ind(body30(ground, None), 8) + "\n"
    s += "\n".join(ind(body30(bmap[n], by_child[n]), 8) for n in order)
    s += "\n      </objects>\n      <groups />\n    </BodySet>\n"
    s += "    <ConstraintSet>\n      <objects>\n" + ind(coupler(True), 8)
    s += "\n      </objects>\n      <groups />\n    </ConstraintSet>\n"
    s += "  </Model>\n</OpenSimDocument>\n"
    open(OUT + "functions_30000.osim", "w").write(s)

write40()
write30()
