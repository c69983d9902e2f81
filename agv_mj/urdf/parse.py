"""Reading a URDF: xacro expanded, the joint tree with transforms (yourdfpy, no meshes), XML facts."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agv_mj.errors import Problem, SpecError

VERTICAL_TOL = 0.1  # |axis . z| below this is horizontal, above 1 - this vertical


def xml_facts(tree) -> tuple[set[str], list[str]]:
    """Joint names named by transmissions, and Gazebo plugin filenames."""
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
    expanded: bool = False  # read through xacro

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


def check_tree(file: str, model) -> list[Problem]:
    """The joints must form a tree: every link the child of at most one joint, one root, no loop."""
    links = {ln.name for ln in model.links}
    parent_of: dict[str, str] = {}
    problems = []
    for j in model.joints:
        for end in (j.parent, j.child):
            if end not in links:
                problems.append(Problem(file, f"joint {j.name!r}", end, "names a link that does not exist"))
        if j.child in parent_of:
            problems.append(
                Problem(
                    file,
                    f"joint {j.name!r}",
                    j.child,
                    f"makes {j.child!r} the child of a second joint (after {parent_of[j.child]!r}): a kinematic loop "
                    f"or a duplicate; URDF describes trees only",
                )
            )
        parent_of[j.child] = j.name
    if problems:
        return problems
    by_child = {j.child: j.parent for j in model.joints}
    for start in by_child:
        seen, ln = set(), start
        while ln in by_child:
            if ln in seen:
                return [Problem(file, "joints", sorted(seen), "form a loop: URDF describes trees only")]
            seen.add(ln)
            ln = by_child[ln]
    roots = sorted(links - set(by_child))
    if len(roots) != 1:
        return [Problem(file, "links", roots, f"{len(roots)} links have no parent joint: a URDF has exactly one root")]
    return []


def check_masses(file: str, tree) -> list[Problem]:
    """Every ``<link><inertial><mass value=...>`` a finite number >= 0 (a negative mass would silently leave the link out)."""
    out = []
    for link in tree.getroot().iter("link"):
        for mass in link.findall("inertial/mass"):
            text = mass.get("value")
            if text is None:  # no value attribute (some files write <mass>0.17</mass>): URDF readers take no mass
                continue
            try:
                m = float(text)
            except (TypeError, ValueError):
                m = math.nan
            if not (math.isfinite(m) and m >= 0):
                out.append(
                    Problem(file, f"line {mass.sourceline}", text, f"link {link.get('name')!r}: the mass must be a finite number >= 0 kg")
                )
    return out


def parse_xml(file: str, text: str):
    """The XML tree of ``text`` (blank text dropped, as yourdfpy reads it); malformed XML raises :class:`SpecError` with the line."""
    from lxml import etree

    try:
        return etree.parse(io.BytesIO(text.encode()), parser=etree.XMLParser(remove_blank_text=True))
    except etree.XMLSyntaxError as e:
        raise SpecError([Problem(file, f"line {e.lineno}", None, f"is not well-formed XML: {e.msg}")]) from None


def read_robot(path: Path, xacro_args: dict | None = None, package_paths: dict | None = None) -> Robot:
    """Parse ``path`` (expanding xacro first where it needs it); unparsable files raise :class:`SpecError`."""
    import yourdfpy
    from lxml import etree

    from agv_mj.urdf import xacro_expand

    file = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise SpecError([Problem(file, "", None, f"is not UTF-8 text (byte {e.start}): not a URDF file")]) from None
    tree = parse_xml(file, text)
    expanded = xacro_expand.needs_expansion(tree)
    if expanded:
        tree = parse_xml(file, xacro_expand.expand(path, xacro_args, package_paths))
        problems = xacro_expand.leftover_problems(file, tree)
        if problems:
            raise SpecError(problems)
    elif xacro_args:
        raise SpecError([Problem(file, "--xacro-arg", sorted(xacro_args), "given, but the file is plain URDF (no xacro)")])
    mass_problems = check_masses(file, tree)
    if mass_problems:
        raise SpecError(mass_problems)
    root = tree.getroot()
    etree.strip_tags(root, etree.Comment)  # as yourdfpy.URDF.load does
    try:
        model = yourdfpy.URDF._parse_robot(xml_element=root)
    except Exception as e:  # yourdfpy raises plain ValueError/KeyError on bad files
        raise SpecError([Problem(file, "", None, f"cannot be parsed as URDF: {e}")]) from None
    tree_problems = check_tree(file, model)
    if tree_problems:
        raise SpecError(tree_problems)
    try:
        u = yourdfpy.URDF(
            robot=model, build_scene_graph=True, load_meshes=False, build_collision_scene_graph=False, load_collision_meshes=False
        )
    except Exception as e:  # yourdfpy raises plain ValueError/KeyError on bad files
        raise SpecError([Problem(file, "", None, f"cannot be parsed as URDF: {e}")]) from None
    trans, plugins = xml_facts(tree)
    return Robot(u, file, trans, plugins, expanded)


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
