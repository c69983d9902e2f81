"""Reading a URDF: refusal of unexpanded xacro, the joint tree with transforms (yourdfpy, no meshes), XML facts."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agv_mj.errors import Problem, SpecError

VERTICAL_TOL = 0.1  # |axis . z| below this is horizontal, above 1 - this vertical


def _problem(file, where, msg, value=None, hint=None):
    return Problem(file, where, value, msg, hint=hint)


def check_xacro(path: Path) -> list[Problem]:
    """Unexpanded xacro in names or attributes: one problem per occurrence (line, attribute)."""
    from lxml import etree

    file = str(path)
    try:
        tree = etree.parse(str(path))
    except etree.XMLSyntaxError as e:
        return [_problem(file, f"line {e.lineno}", f"is not well-formed XML: {e.msg}")]
    out = []
    for el in tree.iter():
        if not isinstance(el.tag, str):
            continue
        if el.tag.startswith("{") and "xacro" in el.tag:
            out.append(_problem(file, f"line {el.sourceline}", f"<{etree.QName(el).localname}> is a xacro element: this file is xacro saved as .urdf", hint="expand it first: xacro robot.urdf.xacro > robot.urdf"))
            continue
        for k, v in el.attrib.items():
            if "$(" in v or "${" in v:
                out.append(
                    _problem(file, f"line {el.sourceline}, <{el.tag} {k}=...>", f"unexpanded xacro substitution in attribute {k!r}", value=v, hint="expand the xacro (xacro robot.urdf.xacro > robot.urdf) or replace the substitution by a value")
                )
    return out


def xml_facts(path: Path) -> tuple[set[str], list[str]]:
    """Joint names named by transmissions, and Gazebo plugin filenames."""
    from lxml import etree

    tree = etree.parse(str(path))
    trans = set()
    for t in tree.iter("transmission"):
        for j in t.iter("joint"):
            if j.get("name"):
                trans.add(j.get("name"))
    plugins = [p.get("filename", "") for p in tree.iter("plugin")]
    return trans, plugins


@dataclass
class Robot:
    """A URDF's joint tree with forward kinematics at zero joint angles (in the root link's frame)."""

    urdf: object  # yourdfpy.URDF
    file: str
    transmissions: set
    plugins: list

    @property
    def root(self) -> str:
        return self.urdf.base_link

    @property
    def joints(self):
        return self.urdf.robot.joints

    def link(self, name: str):
        return self.urdf.link_map[name]

    def T(self, link: str) -> np.ndarray:
        return self.urdf.get_transform(link, self.root)

    def axis_root(self, j) -> np.ndarray:
        return self.T(j.child)[:3, :3] @ np.asarray(j.axis if j.axis is not None else [1.0, 0, 0], dtype=float)

    def is_vertical(self, j) -> bool:
        return abs(self.axis_root(j)[2]) > 1 - VERTICAL_TOL

    @staticmethod
    def is_spin(j) -> bool:
        """A joint that can turn a wheel: continuous, or revolute with a range of at least 2 pi."""
        if j.type == "continuous":
            return True
        if j.type == "revolute" and j.limit is not None and j.limit.lower is not None and j.limit.upper is not None:
            return j.limit.upper - j.limit.lower >= 2 * math.pi - 1e-6
        return False

    def joint_of_child(self) -> dict:
        return {j.child: j for j in self.joints}

    def subtree_links(self, link: str) -> list[str]:
        out, stack = [], [link]
        while stack:
            ln = stack.pop()
            out.append(ln)
            stack += [j.child for j in self.joints if j.parent == ln]
        return out

    def ancestors(self, link: str) -> list[str]:
        """``link`` and every link above it up to the root."""
        by_child = self.joint_of_child()
        out = [link]
        while out[-1] in by_child:
            out.append(by_child[out[-1]].parent)
        return out


def read_robot(path: Path) -> Robot:
    """Parse ``path``; unexpanded xacro and unparsable files raise :class:`SpecError`."""
    import yourdfpy

    file = str(path)
    problems = check_xacro(path)
    if problems:
        raise SpecError(problems)
    try:
        u = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True, load_collision_meshes=False, build_collision_scene_graph=False)
    except Exception as e:  # yourdfpy raises plain ValueError/KeyError on bad files
        raise SpecError([Problem(file, "", None, f"cannot be parsed as URDF: {e}")]) from None
    trans, plugins = xml_facts(path)
    return Robot(u, file, trans, plugins)


def collision_primitive(link, axis_link: np.ndarray | None):
    """(kind, radius, centre offset in link frame, size) of the first usable collision."""
    for c in link.collisions:
        g = c.geometry
        origin = c.origin if c.origin is not None else np.eye(4)
        if g.cylinder is not None:
            cyl_axis = origin[:3, 2]
            if axis_link is None or abs(abs(float(np.dot(cyl_axis, axis_link))) - 1.0) < 0.01:
                return "cylinder", float(g.cylinder.radius), origin[:3, 3], float(g.cylinder.length)
        if g.sphere is not None:
            return "sphere", float(g.sphere.radius), origin[:3, 3], 0.0
        if g.box is not None:
            return "box", None, origin[:3, 3], [float(x) for x in g.box.size]
        if g.mesh is not None:
            return "mesh", None, origin[:3, 3], 0.0
    return None
