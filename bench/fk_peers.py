"""Forward kinematics of the bundled skeleton against two peers: Pinocchio and MuJoCo.

    python bench/fk_peers.py [--postures N] [--repeats R] [--quick]

Measured, in one process, in microseconds per posture (the median of R timed runs; a warm-up
run before them is not counted):
- one posture: rigbridge ``Body.gims(values)`` for a single posture, against one
  ``pinocchio.forwardKinematics`` and one ``mujoco.mj_kinematics`` (each side called in the same
  Python loop over a block of postures, the block's time divided by its length);
- a batch of N postures (default 10,000): rigbridge's vectorized ``Body.gims(values)`` in ONE
  call, against Pinocchio called in a Python loop over the N postures, MuJoCo (set ``qpos``, then
  ``mj_kinematics``) in a Python loop, and MuJoCo's own batched call, ``mujoco.rollout`` on one
  thread. MuJoCo has no kinematics-only batch: rollout runs a whole ``mj_step`` per posture
  (kinematics, then mass matrix, dynamics and integration, with gravity, contacts and
  constraints off) and reads the frames back through framepos/framequat sensors, so it does
  more work than the others; it is reported as MuJoCo's best batched way, not as a like-for-like.
The loops only compute (they do not copy each posture's frames out), which favours the peers.
Everything is single-threaded.

The peers' chains are built from the loaded rigbridge Body, not written by hand: for every joint
its static placement, then one 1-Dof joint per rigbridge Dof, in order (revolute about the Dof's
axis for a rotation, prismatic along it for a translation), each after its Dof's own placement.
Pinocchio: ``pin.Model.addJoint`` with ``JointModelRevoluteUnaligned``/``PrismaticUnaligned``;
MuJoCo: generated MJCF with one body per Dof (a MuJoCo joint moves the body it sits in, so every
body frame is a rigbridge Dof frame), a joint-less body for a fixed joint. rigbridge works in
degrees and millimetres, the peers in radians and metres; the inputs are converted before timing.

A sliding curve (a Dof's translation as a function of its angle) and a Coupling have no
equivalent in a plain chain of joints. The skeleton has neither (checked at run time; if it ever
has, rigbridge is measured on a copy without them and the output says so). Its Modifiers bound
ranges and do not enter ``gims``.

Before anything is timed, 20 random postures (each Dof uniform in its static range) must give the
same frames on all sides: every joint's GIM and every Dof's frame, positions within 1e-6 m and
rotation matrices within 1e-6. If not, the benchmark stops with an error.

Targets (issue 14): one posture within 20x Pinocchio's (stretch 10x); the batch within 2.0x
Pinocchio called in a Python loop, per posture (stretch: faster).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
import xml.etree.ElementTree as ET

import mujoco
import mujoco.rollout
import numpy as np
import pinocchio as pin

from rigbridge import data, load_body
from rigbridge.model import Body, DofKind, Joint

BODY = "skeleton"
POSTURES = 10_000
CHECK_POSTURES = 20
TOLERANCE_M = 1e-6  # positions, metres (1e-3 mm)
TOLERANCE_R = 1e-6  # rotation matrix entries
# Targets (issue 14): at most these ratios to the peer (stretch goals: 10x and 1x).
ONE_POSTURE_TARGET = 20.0  # one posture, against Pinocchio's forwardKinematics called once
BATCH_TARGET = 2.0  # a batch, per posture, against Pinocchio called in a Python loop
KEYS = ("name", "value", "unit", "peer", "peer_value", "ratio", "target", "met")


class NotEquivalentError(RuntimeError):
    """The peers' chains do not give rigbridge's frames: nothing is timed."""


# ---- the chain every side computes ---------------------------------------------------------------


def plain_chain(body: Body) -> tuple[Body, list[str]]:
    """The body without what a chain of joints cannot express: sliding curves and Couplings
    (with them the Modifiers, which change no frame). Returns the body as is when it has none,
    and the list of what was removed."""
    sliding = [f"{j.name}.{d.name}" for j in body.joints for d in j.dofs if d.sliding is not None]
    if not sliding and not body.couplings:
        return body, []
    joints = tuple(
        dataclasses.replace(j, dofs=tuple(dataclasses.replace(d, sliding=None) for d in j.dofs)) for j in body.joints
    )
    stripped = dataclasses.replace(body, joints=joints, couplings=(), modifiers=())
    removed = [f"sliding curve of {name}" for name in sliding]
    removed += [f"coupling {c.driver} -> {c.driven}" for c in body.couplings]
    return stripped, removed


def to_si(body: Body, values: np.ndarray) -> np.ndarray:
    """rigbridge values (degrees, millimetres) -> peer coordinates (radians, metres), same order."""
    scale = np.array([np.pi / 180 if d.kind is DofKind.ROTATION else 1e-3 for d in body.dofs])
    return np.asarray(values, dtype=float) * scale


def static_frames(body: Body) -> list[list[np.ndarray]]:
    """Per joint, per Dof: the fixed 4x4 (metres) between the previous moving frame and the Dof's
    joint axis: the joint's placement folded into its first Dof's. A joint without Dofs has a
    one-element list with its own placement."""
    out = []
    for joint in body.joints:
        placed = [d.placement() for d in joint.dofs] or [np.eye(4)]
        placed[0] = joint.placement() @ placed[0]
        for m in placed:
            m[:3, 3] *= 1e-3
        out.append(placed)
    return out


def dof_names(body: Body) -> list[list[str]]:
    return [[f"{j.name}.{d.name}" for d in j.dofs] for j in body.joints]


# ---- Pinocchio ----------------------------------------------------------------------------------


class Pinocchio:
    """The chain as a pinocchio Model: one joint per Dof, a fixed frame per Dof-less joint."""

    def __init__(self, body: Body):
        model = pin.Model()
        model.name = body.name
        self.joint_ids: list[int] = []  # pinocchio joint id of each rigbridge Dof, in order
        self.ends: list[tuple[str, int]] = []  # per rigbridge joint: ("joint"|"frame", id) of its end frame
        statics, names = static_frames(body), dof_names(body)
        # per rigbridge joint: (pinocchio parent joint id, offset from it) of its end frame
        ends: list[tuple[int, np.ndarray]] = []
        for j, (joint, parent) in enumerate(zip(body.joints, body._parent_index)):
            parent_id, offset = (0, np.eye(4)) if parent < 0 else ends[parent]
            if not joint.dofs:
                placement = offset @ statics[j][0]
                frame = pin.Frame(joint.name, parent_id, se3(placement), pin.FrameType.OP_FRAME)
                self.ends.append(("frame", model.addFrame(frame)))
                ends.append((parent_id, placement))
                continue
            for k, (dof, name) in enumerate(zip(joint.dofs, names[j])):
                placement = offset @ statics[j][k] if k == 0 else statics[j][k]
                rotation = dof.kind is DofKind.ROTATION
                kind = pin.JointModelRevoluteUnaligned if rotation else pin.JointModelPrismaticUnaligned
                parent_id = model.addJoint(parent_id, kind(np.array(dof.axis)), se3(placement), name)
                self.joint_ids.append(parent_id)
            self.ends.append(("joint", parent_id))
            ends.append((parent_id, np.eye(4)))
        if [model.joints[i].idx_q for i in self.joint_ids] != list(range(len(body.dof_names))):
            raise NotEquivalentError("pinocchio's q is not in rigbridge's Dof order")
        self.model, self.data = model, model.createData()
        self.has_frames = any(kind == "frame" for kind, _ in self.ends)

    def forward(self, q: np.ndarray) -> None:
        pin.forwardKinematics(self.model, self.data, q)
        if self.has_frames:
            pin.updateFramePlacements(self.model, self.data)

    def joint_frames(self) -> np.ndarray:
        """End frame of every rigbridge joint after ``forward``, (n_joints, 4, 4), metres."""
        get = {"joint": lambda i: self.data.oMi[i], "frame": lambda i: self.data.oMf[i]}
        return np.array([get[kind](i).homogeneous for kind, i in self.ends])

    def dof_frames(self) -> np.ndarray:
        return np.array([self.data.oMi[i].homogeneous for i in self.joint_ids])


def se3(m: np.ndarray) -> pin.SE3:
    return pin.SE3(np.array(m[:3, :3]), np.array(m[:3, 3]))


# ---- MuJoCo -------------------------------------------------------------------------------------


class MuJoCo:
    """The chain as MJCF: one body per Dof (its joint inside it), a joint-less body per Dof-less
    joint; framepos/framequat sensors on every joint's end body for rollout."""

    def __init__(self, body: Body):
        self.xml = mjcf(body)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self._models: list[mujoco.MjModel] = []
        m = self.model
        names = [n for per_joint in dof_names(body) for n in per_joint]
        # qpos follows MuJoCo's body order; map it from rigbridge's Dof order
        self.qpos_index = np.array([m.jnt_qposadr[m.joint(n).id] for n in names])
        self.dof_bodies = np.array([m.body(n).id for n in names])
        self.end_bodies = np.array([m.body(end_name(j, n)).id for j, n in zip(body.joints, dof_names(body))])
        self.nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self.qpos_in_state = 1  # full-physics state: time, then qpos
        if m.nq != len(names) or m.nsensordata != 7 * len(body.joints):
            raise NotEquivalentError("the MJCF model has not one coordinate per Dof and 7 sensor values per joint")

    def qpos(self, q: np.ndarray) -> np.ndarray:
        """Peer coordinates in rigbridge's Dof order -> MuJoCo's qpos order, (..., nq)."""
        out = np.empty_like(q)
        out[..., self.qpos_index] = q
        return out

    def forward(self, qpos: np.ndarray) -> None:
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)

    def frames(self, bodies: np.ndarray) -> np.ndarray:
        out = np.tile(np.eye(4), (len(bodies), 1, 1))
        out[:, :3, :3] = self.data.xmat[bodies].reshape(-1, 3, 3)
        out[:, :3, 3] = self.data.xpos[bodies]
        return out

    def initial_states(self, qpos: np.ndarray) -> np.ndarray:
        state = np.zeros((len(qpos), self.nstate))
        state[:, self.qpos_in_state:self.qpos_in_state + self.model.nq] = qpos
        return state

    def rollout(self, states: np.ndarray, out_state: np.ndarray, out_sensor: np.ndarray) -> None:
        if len(self._models) != len(states):  # skip_checks wants one model per posture
            self._models = [self.model] * len(states)
        mujoco.rollout.rollout(self._models, [self.data], states, nstep=1, skip_checks=True,
                               state=out_state, sensordata=out_sensor)

    @staticmethod
    def sensor_frames(sensordata: np.ndarray) -> np.ndarray:
        """framepos + framequat per joint, (..., 7 n_joints) -> (..., n_joints, 4, 4)."""
        s = sensordata.reshape(*sensordata.shape[:-1], -1, 7)
        w, x, y, z = np.moveaxis(s[..., 3:], -1, 0)
        out = np.zeros((*s.shape[:-1], 4, 4))
        out[..., 0, :3] = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1)
        out[..., 1, :3] = np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1)
        out[..., 2, :3] = np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)
        out[..., :3, 3] = s[..., :3]
        out[..., 3, 3] = 1.0
        return out


def end_name(joint: Joint, names: list[str]) -> str:
    """Name of the MuJoCo body at a rigbridge joint's end: its last Dof's, or its own."""
    return names[-1] if names else joint.name


def mjcf(body: Body) -> str:
    root = ET.Element("mujoco", model=body.name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    option = ET.SubElement(root, "option", gravity="0 0 0", integrator="Euler")
    ET.SubElement(option, "flag", contact="disable", constraint="disable")
    world = ET.SubElement(root, "worldbody")
    sensors = ET.SubElement(root, "sensor")
    statics, names = static_frames(body), dof_names(body)
    ends: list[ET.Element] = []
    for j, (joint, parent) in enumerate(zip(body.joints, body._parent_index)):
        element = world if parent < 0 else ends[parent]
        for k, placed in enumerate(statics[j]):
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, placed[:3, :3].flatten())
            name = names[j][k] if joint.dofs else joint.name
            element = ET.SubElement(element, "body", name=name, pos=numbers(placed[:3, 3]), quat=numbers(quat))
            ET.SubElement(element, "inertial", pos="0 0 0", mass="1", diaginertia="0.01 0.01 0.01")
            if joint.dofs:
                dof = joint.dofs[k]
                kind = "hinge" if dof.kind is DofKind.ROTATION else "slide"
                ET.SubElement(element, "joint", name=name, type=kind, axis=numbers(dof.axis))
        ends.append(element)
        end = end_name(joint, names[j])
        ET.SubElement(sensors, "framepos", objtype="xbody", objname=end)
        ET.SubElement(sensors, "framequat", objtype="xbody", objname=end)
    return ET.tostring(root, encoding="unicode")


def numbers(xs) -> str:
    return " ".join(repr(float(x)) for x in xs)


# ---- equivalence --------------------------------------------------------------------------------


def random_values(body: Body, n: int, rng: np.random.Generator) -> np.ndarray:
    lo = np.array([d.min for d in body.dofs])
    hi = np.array([d.max for d in body.dofs])
    return rng.uniform(lo, hi, (n, len(lo)))


def to_metres(m: np.ndarray) -> np.ndarray:
    m = np.array(m, dtype=float)
    m[..., :3, 3] *= 1e-3
    return m


def check(body: Body, pino: Pinocchio, mj: MuJoCo, rng: np.random.Generator) -> dict[str, float]:
    """Largest position (m) and rotation differences of every side from rigbridge at random postures;
    raises NotEquivalentError beyond the tolerances."""
    values = random_values(body, CHECK_POSTURES, rng)
    q = to_si(body, values)
    qpos = mj.qpos(q)
    gims = to_metres(body.gims(values))  # the vectorized path that is timed
    states = mj.initial_states(qpos)
    out_state = np.empty((len(states), 1, mj.nstate))
    out_sensor = np.empty((len(states), 1, mj.model.nsensordata))
    mj.rollout(states, out_state, out_sensor)
    rolled = mj.sensor_frames(out_sensor[:, 0])
    worst: dict[str, list[float]] = {}

    def compare(side: str, ours: np.ndarray, theirs: np.ndarray) -> None:
        w = worst.setdefault(side, [0.0, 0.0])
        w[0] = max(w[0], float(np.abs(ours[..., :3, 3] - theirs[..., :3, 3]).max()))
        w[1] = max(w[1], float(np.abs(ours[..., :3, :3] - theirs[..., :3, :3]).max()))

    for i in range(CHECK_POSTURES):
        _, moved = body.dof_frames(values[i])
        moved = to_metres(moved)
        pino.forward(q[i])
        compare("pinocchio", gims[i], pino.joint_frames())
        compare("pinocchio", moved, pino.dof_frames())
        mj.forward(qpos[i])
        compare("mujoco", gims[i], mj.frames(mj.end_bodies))
        compare("mujoco", moved, mj.frames(mj.dof_bodies))
        compare("mujoco rollout", gims[i], rolled[i])
    report = {}
    for side, (dp, dr) in worst.items():
        if not (dp <= TOLERANCE_M and dr <= TOLERANCE_R):
            raise NotEquivalentError(
                f"{side} differs from rigbridge at {CHECK_POSTURES} random postures: position by {dp:.3g} m "
                f"(tolerance {TOLERANCE_M:g}), rotation by {dr:.3g} (tolerance {TOLERANCE_R:g}); not timing"
            )
        report[f"{side} position m"], report[f"{side} rotation"] = dp, dr
    return report


# ---- timing -------------------------------------------------------------------------------------


def medians(works: dict[str, tuple[object, int]], repeats: int) -> dict[str, float]:
    """Median seconds per posture of each work (a callable doing ``count`` postures), the sides
    interleaved run by run so that a drift of the machine falls on all of them; one warm-up each."""
    for work, _ in works.values():
        work()
    times: dict[str, list[float]] = {name: [] for name in works}
    for _ in range(repeats):
        for name, (work, count) in works.items():
            start = time.perf_counter()
            work()
            times[name].append((time.perf_counter() - start) / count)
    return {name: statistics.median(t) for name, t in times.items()}


def block_size(work_one, seconds: float) -> int:
    """How many single-posture calls fill about ``seconds``."""
    start, calls = time.perf_counter(), 0
    while time.perf_counter() - start < seconds / 10 or calls < 10:
        work_one()
        calls += 1
    return max(10, int(calls * 10))


def pinocchio_loop(pino: Pinocchio):
    """Forward kinematics of each of a list of q, one pinocchio call each."""
    model, pdata, fk = pino.model, pino.data, pin.forwardKinematics

    def loop(qs: list[np.ndarray]) -> None:
        for q in qs:
            fk(model, pdata, q)

    def loop_with_frames(qs: list[np.ndarray]) -> None:  # a Dof-less joint's frame needs its own pass
        for q in qs:
            fk(model, pdata, q)
            pin.updateFramePlacements(model, pdata)

    return loop_with_frames if pino.has_frames else loop


def mujoco_loop_of(mj: MuJoCo):
    """Kinematics of each of a list of qpos: set qpos, mj_kinematics."""
    model, mdata, fk = mj.model, mj.data, mujoco.mj_kinematics
    target = mdata.qpos

    def loop(qposes: list[np.ndarray]) -> None:
        for qpos in qposes:
            target[:] = qpos
            fk(model, mdata)

    return loop


def measure(quick: bool = False, postures: int = POSTURES, repeats: int | None = None,
            body_name: str = BODY) -> tuple[list[dict], dict]:
    """The result rows and what the output says around them (chain, stripping, check)."""
    repeats = repeats or (5 if quick else 21)
    block_seconds = 0.005 if quick else 0.02
    loaded = load_body(data.path(body_name))
    body, removed = plain_chain(loaded)
    pino, mj = Pinocchio(body), MuJoCo(body)
    rng = np.random.default_rng(0)
    report = check(body, pino, mj, rng)

    pin_loop, mujoco_loop = pinocchio_loop(pino), mujoco_loop_of(mj)

    # (a) one posture per call, in the same kind of Python loop on every side
    values = random_values(body, 64, rng)
    q = np.ascontiguousarray(to_si(body, values))
    inputs = {"rigbridge": list(values), "pinocchio": list(q), "mujoco": list(np.ascontiguousarray(mj.qpos(q)))}
    loops = {"rigbridge": lambda block: [body.gims(v) for v in block], "pinocchio": pin_loop, "mujoco": mujoco_loop}
    works = {}
    for side, loop in loops.items():
        n = block_size(lambda loop=loop, first=inputs[side][:1]: loop(first), block_seconds)
        block = [inputs[side][i % len(inputs[side])] for i in range(n)]
        works[side] = (lambda loop=loop, block=block: loop(block), n)
    one = medians(works, repeats)

    # (b) a batch of N postures: rigbridge in one call, the peers in a loop or in rollout
    values_n = random_values(body, postures, rng)
    q_n = np.ascontiguousarray(to_si(body, values_n))
    qpos_n = np.ascontiguousarray(mj.qpos(q_n))
    q_rows, qpos_rows = list(q_n), list(qpos_n)
    states = mj.initial_states(qpos_n)
    out_state = np.empty((postures, 1, mj.nstate))
    out_sensor = np.empty((postures, 1, mj.model.nsensordata))
    batch = medians({
        "rigbridge": (lambda: body.gims(values_n), postures),
        "pinocchio loop": (lambda: pin_loop(q_rows), postures),
        "mujoco loop": (lambda: mujoco_loop(qpos_rows), postures),
        "mujoco rollout": (lambda: mj.rollout(states, out_state, out_sensor), postures),
    }, repeats)

    us = 1e6
    rows_ = [row(f"{body_name} fk one posture", one["rigbridge"] * us, peer, one[peer] * us,
                 ONE_POSTURE_TARGET if peer == "pinocchio" else None)
             for peer in ("pinocchio", "mujoco")]
    for peer in ("pinocchio loop", "mujoco loop", "mujoco rollout"):
        target = BATCH_TARGET if peer == "pinocchio loop" else None
        name = f"{body_name} fk batch of {postures}"
        rows_.append(row(name, batch["rigbridge"] * us, peer, batch[peer] * us, target))
    info = {
        "body": body_name, "joints": len(body.joints), "dofs": len(body.dof_names),
        "modifiers": len(loaded.modifiers), "removed": removed, "check": report, "repeats": repeats,
        "pin": pin.__version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
    }
    return rows_, info


def row(name: str, value: float, peer: str, peer_value: float, most: float | None = None) -> dict:
    """One row; ``most`` is the target's largest ratio to the peer, if the row has a target."""
    ratio = value / peer_value
    target = f"<= {most:g}x peer" if most is not None else None
    return dict(zip(KEYS, (name, round(value, 4), "us/posture", peer, round(peer_value, 4), round(ratio, 4),
                           target, (ratio <= most) if most is not None else None)))


def rows(quick: bool = False, postures: int = POSTURES, repeats: int | None = None) -> list[dict]:
    """JSON-ready result rows (see KEYS); value is rigbridge's, ratio rigbridge / peer."""
    return measure(quick, postures, repeats)[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--postures", type=int, default=POSTURES, help="batch size (default %(default)s)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="timed runs per measurement (default 21; 5 with --quick)")
    parser.add_argument("--quick", action="store_true", help="fewer, shorter runs (a few seconds)")
    args = parser.parse_args()
    table, info = measure(args.quick, args.postures, args.repeats)
    print(f"{info['body']}: {info['joints']} joints, {info['dofs']} Dofs; pin {info['pin']}, mujoco {info['mujoco']}, "
          f"numpy {info['numpy']}; median of {info['repeats']} runs, single thread")
    if info["removed"]:
        print("measured WITHOUT what a chain of joints cannot express: " + "; ".join(info["removed"]))
    else:
        print(f"no sliding curves or Couplings: rigbridge measured on the body as loaded "
              f"({info['modifiers']} Modifiers, which do not move any frame)")
    c = info["check"]
    print(f"equivalent at {CHECK_POSTURES} random postures (joint GIMs and Dof frames), largest differences: "
          + ", ".join(f"{side} {c[side + ' position m']:.1e} m / {c[side + ' rotation']:.1e}"
                      for side in ("pinocchio", "mujoco", "mujoco rollout")))
    print()
    print(f"{'measurement':<28} {'rigbridge us':>12} {'peer':<16} {'peer us':>9} {'ratio':>7}  target")
    for r in table:
        verdict = "" if r["met"] is None else f"{r['target']}: {'met' if r['met'] else 'NOT met'}"
        numbers = f"{r['value']:>12.3f} {r['peer']:<16} {r['peer_value']:>9.3f} {r['ratio']:>7.2f}"
        print(f"{r['name']:<28} {numbers}  {verdict}")
    print("ratio = rigbridge / peer, per posture; below 1 rigbridge is faster. mujoco rollout runs a whole mj_step.")


if __name__ == "__main__":
    main()
