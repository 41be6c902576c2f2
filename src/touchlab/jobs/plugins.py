"""``touchlab plugins``: every installed plugin package and every option of every config group.

Each option's ``_target_`` classes are imported (not built), so a broken one is shown as BROKEN with
the reason here rather than when a job first selects it.
"""
from __future__ import annotations

from touchlab.plugins import KINDS, available_options, config_groups, load_plugins, option_problem


def print_plugins() -> int:
    """Print the plugins and options; returns how many options are BROKEN."""
    statuses = load_plugins()
    print("external plugin packages (entry-point group 'touchlab.plugins'):")
    if not statuses:
        print("  (none installed)")
    for status in statuses:
        state = "ok" if status.ok else "BROKEN, skipped"
        print(f"  {status.name:<20} {state:<16} {status.value}  [{status.detail}]")
    print("\nconfig groups and options (choose with GROUP=OPTION):")
    broken = 0
    for group in config_groups():
        marker = " (plugin kind)" if group in KINDS else ""
        options = available_options(group)
        problems = {option: option_problem(group, option) for option in options}
        shown = [f"{option} (BROKEN)" if problems[option] else option for option in options]
        print(f"  {group}{marker}: {', '.join(shown)}")
        for option, problem in problems.items():
            if problem:
                broken += 1
                print(f"    BROKEN {group}={option}: {problem}")
    if broken:
        print(f"\n{broken} option(s) BROKEN: a job selecting one stops with the reason above")
    return broken
