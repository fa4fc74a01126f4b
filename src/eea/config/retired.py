"""Settings that were measured worse and retired, and what a recorded run made of them.

A retired key in a configuration file is refused in one line that names it and the eea
that still has it. A run recorded by an earlier eea names every key it had: where its
value is the behaviour eea keeps (``trial_choice = "best"``, a trust rule that never
triggers), the key is read as that and dropped; a value eea no longer has is refused in
one line naming the eea version that resumes the run. The measurements that retired each
setting stay in docs/results (docs/changelog: 0.19.0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from eea.errors import ConfigError

RETIRED_IN = "0.19.0"
"""The eea version that retired the settings below."""
LAST_WITH = "0.18.1"
"""The last eea version that has every one of them (commit 017c52a)."""


class RetiredError(ConfigError):
    """A configuration (or a recorded run) asks for a setting eea no longer has."""


@dataclass(frozen=True)
class Retired:
    """One retired key.

    Attributes:
        section: its section.
        key: its name.
        kept: the value whose behaviour eea keeps (a recorded run with it is read as
            today's); None where the key is dropped whatever its value.
        why: the measurement that retired it, in a few words.
    """

    section: str
    key: str
    kept: Any
    why: str


RETIRED: tuple[Retired, ...] = (
    Retired(
        "exploration",
        "trust_check",
        "fit",
        "the walk rules last, replay and path trusted wrong estimates; trust_misfit decides "
        "by the estimate's own fit",
    ),
    Retired(
        "exploration",
        "trust_tolerance",
        None,
        "with the trust decided by the fit it only turned the rule on; trust_misfit = 0 "
        "turns it off",
    ),
    Retired(
        "exploration",
        "trusted_start",
        "random",
        "a trusted pass started from the champion stalled (4.69 against 5.95 m)",
    ),
    Retired(
        "exploration",
        "trial_choice",
        "best",
        "disagreement and best_informative gave no better estimates than the best controller",
    ),
    Retired("exploration", "disagreement_models", None, "it served trial_choice alone"),
    Retired(
        "exploration",
        "aggregate_weight",
        None,
        "it served aggregate = mean_minus_std, measured worse than cvar",
    ),
    Retired(
        "estimation",
        "trial_fit",
        "profile",
        "alternate fitted the trial values worse than profile",
    ),
)
"""Every retired key."""

RETIRED_CHOICES: dict[tuple[str, str], dict[str, str]] = {
    ("estimation", "optimizer"): {
        "ga_carry": "worse than multistart on the same trials",
        "cmaes": "worse than multistart on the same trials",
        "alternating": "trapped in 40% of random-target runs where multistart is not",
    },
    ("exploration", "aggregate"): {
        "mean_minus_std": "transferred no better than cvar and walked less far",
    },
}
"""Values of kept keys that were retired, with the measurement that retired each."""

_KEYS = {(r.section, r.key): r for r in RETIRED}


def refuse_retired_key(section: str, key: str) -> None:
    """Refuse a configuration file's retired key in one line; nothing for another key.

    Raises:
        RetiredError: where ``[section] key`` is retired.
    """
    retired = _KEYS.get((section, key))
    if retired is not None:
        raise RetiredError(
            f"config [{section}] {key} was retired in eea {RETIRED_IN} ({retired.why}); "
            f"remove it (eea {LAST_WITH} still has it)"
        )


def retired_choice(section: str, key: str, value: Any) -> str:
    """What retired a choice's value, or "" where it was not retired."""
    if not isinstance(value, str):
        return ""
    why = RETIRED_CHOICES.get((section, key), {}).get(value)
    return f"; {value!r} was retired in eea {RETIRED_IN} ({why})" if why else ""


def _refuse_recorded(where: str, section: str, key: str, value: Any, why: str) -> None:
    raise RetiredError(
        f"{where} was made with [{section}] {key} = {value!r}, which eea {RETIRED_IN} retired "
        f"({why}); eea {LAST_WITH} resumes and reports it"
    )


def _version(text: str | None) -> tuple[int, ...]:
    try:
        return tuple(int(p) for p in str(text).split(".")[:3])
    except ValueError:
        return (0,)


def _trust(recorded: dict[str, Any], filled: dict[str, Any], version: str | None, where: str):
    """Set ``filled``'s ``trust_misfit`` from the trust rule that ``recorded`` names.

    Or from its eea's defaults: off before 0.14, the last trial's walk from 0.14, the fit
    from 0.18.

    A recording in today's terms (``trust_misfit`` and neither retired key, or today's
    eea) is left as it is.
    """
    named = "trust_tolerance" in recorded or "trust_check" in recorded
    if not named and (version is None or "trust_misfit" in recorded):
        return
    if not named and _version(version) >= _version(RETIRED_IN):
        return
    v = _version(version)
    tolerance = recorded.get("trust_tolerance", 0.0 if v < (0, 14, 0) else 0.001)
    check = recorded.get("trust_check", "last" if v < (0, 18, 0) else "fit")
    filled.pop("trust_tolerance", None)
    filled.pop("trust_check", None)
    plain = filled.get("ensemble", 4) == 1  # one simulator either way: trust changed nothing
    if isinstance(tolerance, (int, float)) and tolerance <= 0:
        filled["trust_misfit"] = 0.0  # the rule was off
    elif check != "fit" and not plain:
        why = _KEYS[("exploration", "trust_check")].why
        _refuse_recorded(where, "exploration", "trust_check", check, why)


def upgrade_recorded(
    recorded: dict[str, Any], filled: dict[str, Any], version: str | None, where: str
) -> dict[str, Any]:
    """A recorded configuration's sections with the retired keys read as today's settings.

    A retired key at its kept value (or one that changed nothing, such as a trust rule
    that was off, or any trust rule over an ensemble of one simulator) is dropped; the
    trust rule becomes ``trust_misfit`` (0 where it was off).

    Args:
        recorded: the sections as recorded (not changed).
        filled: the same with the defaults of the eea that recorded them filled in
            (`eea.config.presets.with_legacy`; not changed).
        version: that eea's version (None: today's).
        where: what recorded them, for the message (``run 'DIR'``).

    Raises:
        RetiredError: where the recording used a retired setting.
    """
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in filled.items()}
    exp, named = out.setdefault("exploration", {}), recorded.get("exploration", {})
    if isinstance(exp, dict) and isinstance(named, dict):
        _trust(named, exp, version, where)
    for (section, key), retired in _KEYS.items():
        table = out.get(section)
        if not isinstance(table, dict) or key not in table:
            continue
        value = table.pop(key)
        if retired.kept is not None and value != retired.kept:
            _refuse_recorded(where, section, key, value, retired.why)
    for (section, key), values in RETIRED_CHOICES.items():
        table = out.get(section)
        value = table.get(key) if isinstance(table, dict) else None
        if isinstance(value, str) and value in values:
            _refuse_recorded(where, section, key, value, values[value])
    return out
