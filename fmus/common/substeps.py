"""Sub-stepping of a component inside a macro step: whole numbers of internal steps."""
from __future__ import annotations


def substep_count(component: str, t: float, macro: float, internal: float) -> tuple[int, str]:
    """(m, "") with macro = m * internal, or (0, message) if the macro step is not a whole
    number of the component's internal steps (the component then refuses the step)."""
    m = round(macro / internal)
    if m < 1 or abs(m * internal - macro) > 1e-9 * macro:
        return 0, (f"{component} at t = {t!r} s: macro step {macro!r} s is not a whole number "
                   f"of its internal step dt = {internal!r} s; allowed: k * dt, k >= 1")
    return m, ""
