"""``touchlab plugins``: every installed plugin package and every option of every config group."""
from __future__ import annotations

from touchlab.plugins import KINDS, available_options, config_groups, load_plugins


def print_plugins() -> None:
    statuses = load_plugins()
    print("external plugin packages (entry-point group 'touchlab.plugins'):")
    if not statuses:
        print("  (none installed)")
    for status in statuses:
        state = "ok" if status.ok else "BROKEN, skipped"
        print(f"  {status.name:<20} {state:<16} {status.value}  [{status.detail}]")
    print("\nconfig groups and options (choose with GROUP=OPTION):")
    for group in config_groups():
        marker = " (plugin kind)" if group in KINDS else ""
        print(f"  {group}{marker}: {', '.join(available_options(group))}")
