"""Condition keys and the names and descriptions that conditions get from their settings.

A condition without a ``name`` is named after what sets it apart from the paper's
defaults: ``age<B>`` (or ``body<B>_act<A>``), then ``_alpha<a>``, ``_lr<l>``,
``_<preset>``, a suffix per task switch and growth (:func:`switch_suffix`), the
exploration method's label (:func:`exploration_suffix`) and ``_<field><value>`` for any
other setting (:func:`settings_suffix`). Reports describe the same switches in words
(:func:`describe_switches`).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from infantroll.env.config import RollConfig
from infantroll.train.config import PPOConfig, ppo_preset

#: Task switches, off by default; each gets a default-name suffix.
SWITCH_KEYS: tuple[str, ...] = ("task", "start", "motor_delay_ms", "sensor_delay_ms", "touch",
                                "incline_deg", "incline_axis")
#: Exploration settings (study conditions); the default name gets the method's label.
EXPLORATION_KEYS: tuple[str, ...] = ("noise_beta", "noise_schedule", "noise_beta_to",
                                     "use_sde", "sde_sample_freq", "intrinsic",
                                     "intrinsic_coef")
#: The short condition keys of spec files and the dotted run setting each stands for.
#: Any dotted path of :func:`infantroll.train.config.setting_paths` under ``env.``,
#: ``ppo.`` or ``growth.`` is a condition key as well.
CONDITION_ALIASES: Mapping[str, str] = MappingProxyType({
    "body_age": "env.body_age", "actuation_age": "env.actuation_age", "alpha": "env.alpha",
    "lr": "ppo.learning_rate",
    **{key: f"env.{key}" for key in SWITCH_KEYS},
    **{key: f"ppo.{key}" for key in EXPLORATION_KEYS},
})
#: Effort-penalty weight of a condition that sets none (the paper's 0.02).
DEFAULT_ALPHA: float = RollConfig.alpha


def describe_switches(switches: dict[str, Any], growth: dict[str, Any]) -> str:
    """Human-readable list of switches, e.g. "prone start, motor delay 50 ms"."""
    parts = []
    if "task" in switches:
        parts.append(f"task {switches['task']}")
    if "start" in switches:
        parts.append(f"{switches['start']} start")
    for key, label in (("motor_delay_ms", "motor delay"), ("sensor_delay_ms", "sensor delay")):
        if key in switches:
            parts.append(f"{label} {switches[key]:g} ms")
    if "touch" in switches:
        parts.append(f"touch {switches['touch']}")
    if "incline_deg" in switches or "incline_axis" in switches:
        deg = switches.get("incline_deg", 0.0)
        parts.append(f"incline {deg:g} deg {switches.get('incline_axis', 'lateral')}")
    if growth:
        text = f"growth body {growth['body_from']:g}->{growth['body_to']:g} mo"
        if (growth["actuation_from"], growth["actuation_to"]) != (growth["body_from"],
                                                                   growth["body_to"]):
            text += f", actuation {growth['actuation_from']:g}->{growth['actuation_to']:g} mo"
        parts.append(text)
    parts += [f"{k} {value_text(v)}" for k, v in switches.items() if k not in SWITCH_KEYS]
    return ", ".join(parts)


def value_text(value: Any) -> str:
    """A setting's value as it appears in names and descriptions (``true``, ``0.5``, ``1-2``)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "-".join(value_text(v) for v in value)
    return str(value)


def exploration_suffix(settings: tuple[tuple[str, Any], ...]) -> str:
    """``_<method>`` for the exploration settings among ``settings`` ("" for white noise)."""
    exploration = {k: v for k, v in settings if k in EXPLORATION_KEYS}
    if not exploration:
        return ""
    label = PPOConfig(**exploration).exploration
    return "" if label == "white" else "_" + label.replace("+", "_")


def settings_suffix(*settings: tuple[tuple[str, Any], ...]) -> str:
    """``_<field><value>`` for every setting without a suffix of its own."""
    return "".join(f"_{k}{value_text(v)}" for group in settings for k, v in group
                   if k not in SWITCH_KEYS and k not in EXPLORATION_KEYS)


def default_name(body: float, act: float, alpha: float, lr: float, preset: str,
                 spec_preset: str, switches: tuple[tuple[str, Any], ...] = (),
                 growth: tuple[tuple[str, Any], ...] = ()) -> str:
    """The name of a condition that gives none, less its exploration and other suffixes."""
    name = f"age{body:g}" if body == act else f"body{body:g}_act{act:g}"
    if alpha != DEFAULT_ALPHA:
        name += f"_alpha{alpha:g}"
    if lr != ppo_preset(preset).learning_rate:
        name += f"_lr{lr:g}"
    if preset != spec_preset:
        name += f"_{preset}"
    return name + switch_suffix(dict(switches), dict(growth))


def switch_suffix(switches: dict[str, Any], growth: dict[str, Any]) -> str:
    """Name suffix of every switch, so that conditions differing only there differ."""
    out = ""
    if "task" in switches:
        out += f"_{switches['task']}"
    if "start" in switches:
        out += f"_{switches['start']}"
    if "motor_delay_ms" in switches:
        out += f"_motor{switches['motor_delay_ms']:g}ms"
    if "sensor_delay_ms" in switches:
        out += f"_sensor{switches['sensor_delay_ms']:g}ms"
    if "touch" in switches:
        out += f"_touch{'' if switches['touch'] == 'segments' else '-' + switches['touch']}"
    if "incline_deg" in switches or "incline_axis" in switches:
        out += f"_incline{switches.get('incline_deg', 0.0):g}"
        out += switches.get("incline_axis", "")
    if growth:
        out += f"_grow{growth['body_from']:g}-{growth['body_to']:g}"
        if (growth["actuation_from"], growth["actuation_to"]) != (growth["body_from"],
                                                                   growth["body_to"]):
            out += f"_act{growth['actuation_from']:g}-{growth['actuation_to']:g}"
    return out
