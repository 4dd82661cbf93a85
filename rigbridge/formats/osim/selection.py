"""Which joints an import takes: the ones asked for, as one tree, parents before children."""

from __future__ import annotations

from dataclasses import dataclass

from rigbridge.errors import RigbridgeError
from rigbridge.formats.osim.document import OsimJoint, OsimModel


class OsimImportError(RigbridgeError):
    """A request the model cannot satisfy: an unknown joint, joints that do not connect."""


@dataclass(frozen=True)
class Selection:
    joints: list[OsimJoint]  # parents before children
    root_body: str  # the body they all hang from: the imported body's fixed root
    not_selected: int  # joints of the file left out


def select(model: OsimModel, names: list[str] | None) -> Selection:
    """The joints named (all when None). A joint the file cannot give is its error, raised only
    when it is asked for; a selection that is not one tree says which joints would connect it."""
    every = {j.name: j for j in model.joints}
    known = [*every, *(n for n in model.problems if n not in every)]
    if names is None:
        wanted = known
    else:
        if not names:
            raise OsimImportError(f"{model.path}: --joints names no joint; its joints are " + ", ".join(known))
        unknown = [n for n in names if n not in known]
        if unknown:
            raise OsimImportError(f"{model.path}: no joint {', '.join(map(repr, unknown))}; its joints are "
                                  + ", ".join(known))
        wanted = list(dict.fromkeys(names))
    for name in wanted:
        if name in model.problems:
            raise model.problems[name]
    chosen = [every[n] for n in wanted]
    if not chosen:
        raise OsimImportError(f"{model.path}: the model has no joints to import")
    hanging: dict[str, OsimJoint] = {}
    for j in chosen:
        if j.child_body in hanging:
            raise model.src.error(j.element, f"joint {j.name!r}: body {j.child_body!r} already hangs from joint "
                                             f"{hanging[j.child_body].name!r} (a closed loop cannot be imported)")
        hanging[j.child_body] = j
    roots = sorted({j.parent_body for j in chosen if j.parent_body not in hanging})
    if len(roots) > 1:
        raise OsimImportError(f"{model.path}: the joints do not form one tree: they hang from "
                              + " and ".join(map(repr, roots)) + _connecting_hint(model, roots))
    ordered = _parents_first(chosen, roots[0] if roots else None)
    if roots and len(ordered) == len(chosen):
        return Selection(ordered, roots[0], len(known) - len(chosen))
    looped = [j for j in chosen if j not in ordered]
    raise model.src.error(looped[0].element, "joints " + ", ".join(repr(j.name) for j in looped) + " hang from "
                                             "each other in a loop: nothing they hang from is the root of a tree")


def _parents_first(chosen: list[OsimJoint], root: str | None) -> list[OsimJoint]:
    ordered: list[OsimJoint] = []
    placed = {root}
    progress = True
    while progress:
        progress = False
        for j in chosen:
            if j not in ordered and j.parent_body in placed:
                ordered.append(j)
                placed.add(j.child_body)
                progress = True
    return ordered


def _connecting_hint(model: OsimModel, roots: list[str]) -> str:
    """"; add hip_r, back to --joints (they connect ...)" when the model's tree connects them."""
    incoming = {j.child_body: j for j in model.joints}

    def chain(body: str) -> list[tuple[str, OsimJoint | None]]:
        """(body, the joint it hangs from) from ``body`` up to the top of its tree."""
        found: list[tuple[str, OsimJoint | None]] = []
        while body not in (b for b, _ in found):
            joint = incoming.get(body)
            found.append((body, joint))
            if joint is None:
                break
            body = joint.parent_body
        return found

    chains = [chain(r) for r in roots]
    common = next((b for b, _ in chains[0] if all(b in (c for c, _ in other) for other in chains[1:])), None)
    if common is None:
        return "; add the joints that connect those bodies to --joints"
    needed = []
    for c in chains:
        for body, joint in c:
            if body == common:
                break
            if joint is None:  # only a chain's top hangs from nothing, and every chain holds common
                raise RuntimeError(f"body {body!r} hangs from no joint below {common!r}")
            needed.append(joint.name)
    return f"; add {', '.join(dict.fromkeys(needed))} to --joints (they connect them through {common!r})"
