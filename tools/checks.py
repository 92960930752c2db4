"""How the test scripts print their list of (description, ok) checks, in one place.

The tests under tests/ each printed it with their own copy of the same loop; CI logs and people
read the lines, so they stay exactly these:
    ok   <description>
    FAIL <description>
    N passed, M failed
"""


def print_checks(checks):
    """Print one "ok   "/"FAIL " line per check; return the descriptions of those that failed."""
    for desc, ok in checks:
        print(("ok   " if ok else "FAIL ") + desc)
    return [desc for desc, ok in checks if not ok]


def report(checks) -> int:
    """print_checks, then "N passed, M failed"; the exit status: 1 if any failed, else 0."""
    failed = print_checks(checks)
    print(f"{len(checks) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0
