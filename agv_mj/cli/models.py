"""``agv-mj models``: the shipped vehicles, cases, paths and sweeps, by name."""

from __future__ import annotations


def register(sub) -> None:
    m = sub.add_parser("models", help="list the shipped vehicles, comparison cases, paths and sweeps (every command takes these names)")
    m.add_argument("--paths", action="store_true", help="print each file's location too")
    m.set_defaults(func=run)


def _describe(path) -> str:
    from agv_mj.formats.files import read_toml

    try:
        doc = read_toml(path)
    except Exception:  # a shipped file that does not parse is listed, not fatal
        return "(unreadable)"
    for table in ("case", "sweep", "path"):
        if isinstance(doc.get(table), dict):
            return str(doc[table].get("description") or doc[table].get("name") or "")
    return str(doc.get("description") or doc.get("name") or "")


def run(args) -> int:
    from agv_mj.formats.shipped import KINDS, files

    for kind, what in KINDS.items():
        found = files(kind)
        if not found:
            continue
        print(f"{what}s ({kind}/):")
        width = max(len(p.stem) for p in found)
        for p in found:
            where = f"  [{p}]" if args.paths else ""
            print(f"  {p.stem:<{width}}  {_describe(p)}{where}")
        print()
    return 0
