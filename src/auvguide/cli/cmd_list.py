"""``auvguide list``: the registered guidance laws (and other catalogues as they exist)."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("list", help="list registered guidance laws")
    p.set_defaults(func=run)


def run(args) -> int:
    from auvguide.guidance import get_law, law_names

    print("guidance laws:")
    for name in law_names():
        law = get_law(name)
        print(f"  {name:<14} {law.description}")
    try:
        from auvguide.scenarios.catalogue import scenario_ids
    except ImportError:
        return 0
    print("scenarios:")
    for sid in scenario_ids():
        print(f"  {sid}")
    return 0
