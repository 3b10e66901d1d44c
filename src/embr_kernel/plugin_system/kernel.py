"""The kernel: plugins loaded under one configuration, and what they registered.

``Kernel(config)`` loads the plugins ``config`` allows, asks each to register
its implementations (one registry per kind, :mod:`embr_kernel.plugin_system.kinds`) and
keeps the result. Everything that picks an implementation by name (renderer,
character, blend policies, actuators for constraint kinds) asks the kernel.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import attrs
import click

from embr_kernel.contracts.actuator import ActuatorType
from embr_kernel.contracts.behaviour import BehaviourType
from embr_kernel.contracts.blending import BlendPolicy
from embr_kernel.contracts.frontend import Frontend
from embr_kernel.contracts.speech import PAUSE, SpeechPlan, Voiced, estimate
from embr_kernel.core.character import CharacterPackage
from embr_kernel.core.errors import ConfigError, EmbrError, did_you_mean
from embr_kernel.core.pose import Channel
from embr_kernel.core.speech import Recording
from embr_kernel.output.renderer import RendererType
from embr_kernel.plugin_system.config import Config, Setting
from embr_kernel.plugin_system.kinds import BY_KEY, BY_TABLE, KINDS, KNOWN_DISTRIBUTIONS
from embr_kernel.plugin_system.plugins import LoadedPlugins, PluginInfo, load_plugins, plugin_code
from embr_kernel.plugin_system.registry import Registry


class Kernel:
    def __init__(self, config: Config | None = None):
        """``config`` defaults to the kernel's defaults plus the environment
        (``EMBR_LOAD_PLUGINS``, …); pass ``Config.load(path)`` to read a file."""
        self.config = config if config is not None else Config.load(use_working_directory=False)
        self.plugins: LoadedPlugins = load_plugins(
            only=self.config["plugins.load"],
            disable=self.config["plugins.disable"],
            strict=self.config["plugins.strict"],
        )
        #: Remarks for ``embr plugins`` (left-out commands, …).
        self.notes: list[str] = []
        #: ``embr`` subcommand -> the plugin that added it.
        self.command_owners: dict[str, str] = {}
        self._options_checked = False
        self.registries: dict[str, Registry[Any]] = {
            kind.key: Registry(
                kind,
                self.config.choices(kind.key),
                {n: d for (k, n), d in KNOWN_DISTRIBUTIONS.items() if k == kind.kind},
            )
            for kind in KINDS
        }
        for kind in KINDS:
            self.call_each(kind.hook, _registration(self.registries[kind.key]))

    # -- registries ---------------------------------------------------------
    @property
    def actuators(self) -> Registry[ActuatorType]:
        return self.registries["actuator"]

    @property
    def blend_policies(self) -> Registry[BlendPolicy]:
        return self.registries["blend_policy"]

    @property
    def renderers(self) -> Registry[RendererType]:
        return self.registries["renderer"]

    @property
    def frontends(self) -> Registry[Frontend]:
        return self.registries["frontend"]

    @property
    def behaviours(self) -> Registry[BehaviourType]:
        return self.registries["behaviour"]

    @property
    def characters(self) -> Registry[CharacterPackage]:
        return self.registries["character"]

    @property
    def feedback_listeners(self) -> Registry:
        return self.registries["feedback_listener"]

    @property
    def speech_planners(self) -> Registry:
        return self.registries["speech_planner"]

    @property
    def lipsync_models(self) -> Registry:
        return self.registries["lipsync_model"]

    def speech_planner(self, name: str | None = None):
        """What front-ends plan speech with: the planner ``name`` (an error naming the installed
        ones), by default the first installed (else the text estimate), its plans given viseme
        curves by the lip-sync model (``dominance`` where installed)."""
        planners = list(self.speech_planners.implementations().values())
        if name is not None:
            planners = [self.speech_planners.get(name)]
        return Voiced(planners[0].plan if planners else estimate, self._phoneme_model())

    def _phoneme_model(self):
        """The lip-sync model that turns phonemes into visemes: ``dominance``, else another
        installed one (not ``amplitude``, which hears the sound only), else None."""
        models = self.lipsync_models.implementations()
        return models.get("dominance") or next((m for n, m in models.items() if n != "amplitude"), None)

    def recorded(self, recording: Recording, language: str | None = None) -> tuple[SpeechPlan, list[str]]:
        """A recording's plan with viseme curves — from its phonemes by the lip-sync model (an
        error where more than 5 % of them have no viseme), else from its loudness (amplitude) —
        and the warnings to give."""
        plan, models = recording.plan, self.lipsync_models.implementations()
        source, model = recording.phonemes or recording.audio, self._phoneme_model()
        if plan.phonemes and model is not None:
            unknown: tuple[int, ...] = model.unknown(plan, language) if hasattr(model, "unknown") else ()
            spoken = sum(p.symbol != PAUSE for p in plan.phonemes)
            if len(unknown) > 0.05 * spoken:
                first = plan.phonemes[unknown[0]]
                raise EmbrError(
                    f"{source}: {len(unknown)} of its {spoken} phonemes have no viseme in phone set "
                    f"'{plan.phone_set}' (the first: '{first.symbol}' at {first.start:.3f} s), more than 5 %: "
                    "PHONE_SET names the file's own (ipa, x-sampa, arpabet)"
                )
            return attrs.evolve(plan, curves=model.curves(plan, language)), []
        if plan.audio is not None and "amplitude" in models:
            warning = f"{source} has no phoneme timings: the jaw follows its loudness (PHONEMES gives it its shapes)"
            return attrs.evolve(plan, curves=models["amplitude"].curves(plan, language)), [warning]
        return plan, [f"no lip-sync model is installed: {source} moves no mouth (pip install embr-lipsync)"]

    @property
    def frontend_extensions(self) -> Registry:
        return self.registries["frontend_extension"]

    def extensions_of(self, frontend: str) -> list:
        """The registered extensions of one front-end's language."""
        return [e for e in self.frontend_extensions.implementations().values() if e.frontend == frontend]

    def blend_policy_for(self) -> dict[Channel, BlendPolicy]:
        """The configured blend policy of every pose channel."""
        return {c: self.blend_policies.get(self.config[f"blending.{c.value}"]) for c in Channel}

    def renderer(self) -> RendererType:
        """The configured renderer."""
        return self.renderers.get(self.config["renderer"])

    def character(self, name: str | None = None):
        """The character ``name`` (default: the configured one), loaded with its options."""
        package = self.characters.get(name or self.config["character"])
        return package.load(self.options("character", package.name))

    def options(self, kind_key: str, name: str) -> dict[str, Any]:
        """An implementation's declared option defaults, overridden by embr.toml
        (``name`` may be an alias: the options are the implementation's)."""
        kind = BY_KEY[kind_key]
        implementation = self.registries[kind_key].get(name)
        declared = _declared_options(kind_key, implementation)
        declared.update({o: s.value for o, s in self.config.options(kind.table, implementation.name).items()})
        return declared

    # -- plugins ------------------------------------------------------------
    def call_each(self, hook: str, kwargs_for: Callable[[PluginInfo], Mapping[str, Any]]) -> list[PluginInfo]:
        """Call ``hook`` on each plugin implementing it, alone; a plugin that
        raises is failed and everything it registered is withdrawn. Returns
        the plugins whose call succeeded."""
        by_name = {p.name: p for p in self.plugins.loaded}
        succeeded = []
        for impl in getattr(self.plugins.manager.hook, hook).get_hookimpls():  # registration order
            plugin = by_name[impl.plugin_name]
            kwargs = kwargs_for(plugin)
            try:
                with plugin_code():  # a plugin's sys.exit() too
                    impl.function(**{arg: kwargs[arg] for arg in impl.argnames})
            except Exception as error:  # a broken plugin is reported, never fatal
                for registry in self.registries.values():
                    registry.withdraw(plugin.name)
                self.plugins.fail(plugin, hook, error)
            else:
                succeeded.append(plugin)
        return succeeded

    def add_commands(self, cli: click.Group) -> None:
        """Let every plugin add its ``embr`` subcommands to ``cli``; a command
        whose name is taken is left out and noted."""
        staging: dict[str, click.Group] = {}
        for plugin in self.call_each(
            "register_commands", lambda p: {"cli": staging.setdefault(p.name, click.Group(p.name))}
        ):
            for name, command in staging[plugin.name].commands.items():
                if name in cli.commands:
                    self.notes.append(f"command '{name}' of {plugin.distribution} is left out: the name is taken")
                else:
                    cli.add_command(command, name)
                    self.command_owners[name] = plugin.name

    # -- configuration ------------------------------------------------------
    def check_config(self) -> None:
        """Raise a ConfigError, located in embr.toml or on the command line, for
        a name no installed plugin answers to or an option no implementation declares."""
        from embr_kernel.assets.loader import is_configuration

        named = [
            ("renderer", "renderer"),
            ("character", "character"),
            *((f"blending.{c.value}", "blend_policy") for c in Channel),
        ]
        for key, kind_key in named:
            value, source = self.config[key], self.config.source(key)
            if source == "default" and value not in self.registries[kind_key]:
                continue  # an uninstalled default is reported when it is used
            if key == "character" and is_configuration(value):
                continue  # a character configuration file: read when the scene is made
            try:
                self.registries[kind_key].resolve(value)
            except EmbrError as error:
                raise ConfigError(f"{source}: {key}: {error}") from None
        self.check_options()

    def check_options(self) -> None:
        """Raise a ConfigError, located, for an option of an installed implementation that it does
        not declare or whose value has the wrong type (``enabled = "no"``); checked once, as an
        engine is made, so the API refuses what every command refuses."""
        if self._options_checked:
            return
        for table, name in sorted(self.config.option_tables()):
            kind = BY_TABLE[table]
            if name in self.registries[kind.key]:
                declared = _declared_options(kind.key, self.registries[kind.key].get(name))
                for option, setting in self.config.options(table, name).items():
                    _check_option(kind.kind, name, option, setting, declared)
        self._options_checked = True

    def option_defaults(self) -> list[tuple[str, Any, str]]:
        """``(key, default, source)`` of every option the implementations in
        use declare and embr.toml leaves unset, for ``embr config``."""
        rows = []
        for registry in self.registries.values():
            for name in registry.names():
                try:
                    entry = registry.resolve(name)
                except EmbrError:
                    continue  # a conflict; reported when the name is used
                if entry.alias:
                    continue
                configured = self.config.options(registry.kind.table, name)
                rows += [
                    (f"{registry.kind.table}.{name}.{option}", default, f"default of {entry.distribution}")
                    for option, default in _declared_options(registry.kind.key, entry.value).items()
                    if option not in configured
                ]
        return rows

    def ignored_option_tables(self) -> list[str]:
        """``[<table>.<name>]`` tables for implementations that are not installed."""
        return [f"{t}.{n}" for t, n in sorted(self.config.option_tables()) if n not in self.registries[BY_TABLE[t].key]]

    # -- listing ------------------------------------------------------------
    def report(self) -> dict[str, Any]:
        """What ``embr plugins --json`` prints."""
        registered: dict[str, dict[str, list[str]]] = {}
        for registry in self.registries.values():
            for entry in registry.entries():
                label = entry.name + (" (alias)" if entry.alias else "")
                registered.setdefault(entry.plugin, {}).setdefault(registry.kind.kind, []).append(label)
        commands: dict[str, list[str]] = {}
        for command, plugin_name in self.command_owners.items():
            commands.setdefault(plugin_name, []).append(command)

        def describe(p: PluginInfo) -> dict[str, Any]:
            return {
                "name": p.name,
                "distribution": p.distribution,
                "version": p.version,
                "license": p.license,
                "module": p.module,
                "builtin": p.builtin,
            }

        notes = [n for r in self.registries.values() for n in r.notes()] + self.notes
        return {
            "plugins": [
                describe(p)
                | {
                    "hooks": self.plugins.hooks_of(p),
                    "registered": registered.get(p.name, {}),
                    "commands": sorted(commands.get(p.name, [])),
                }
                for p in self.plugins.loaded
            ],
            "failed": [describe(f.plugin) | {"stage": f.stage, "error": f.error} for f in self.plugins.failed],
            "skipped": [
                {"name": s.name, "distribution": s.distribution, "reason": s.reason} for s in self.plugins.skipped
            ],
            "not_found": self.plugins.not_found,
            "notes": notes,
        }


def _registration(registry: Registry[Any]) -> Callable[[PluginInfo], Mapping[str, Any]]:
    """The ``register_*`` hook's arguments for each plugin: a ``register`` that files under it."""

    def kwargs_for(plugin: PluginInfo) -> Mapping[str, Any]:
        def register(implementation: Any) -> None:
            registry.add(implementation, plugin.name, plugin.distribution, plugin.builtin)

        return {"register": register}

    return kwargs_for


def _check_option(kind: str, name: str, option: str, setting: Setting, declared: Mapping[str, Any]) -> None:
    if option not in declared:
        valid = ", ".join(sorted(declared)) or "none (it takes no options)"
        raise ConfigError(
            f"{setting.source}: unknown option '{option}' for {kind} '{name}'"
            f"{did_you_mean(option, declared)}; valid options: {valid}"
        )
    default = declared[option]
    expected = float if isinstance(default, float) else type(default)
    value = setting.value
    ok = isinstance(value, expected) and not (isinstance(value, bool) and expected is not bool)
    if expected is float and isinstance(value, int) and not isinstance(value, bool):
        ok = True
    if default is not None and not ok:
        raise ConfigError(
            f"{setting.source}: option '{option}' of {kind} '{name}' must be {expected.__name__}, got {value!r}"
        )


def _declared_options(kind_key: str, implementation: object) -> dict[str, Any]:
    """The options an implementation declares; every behaviour also has ``enabled``."""
    declared = dict(getattr(implementation, "options", {}))
    if kind_key == "behaviour":
        declared = {"enabled": True, **declared}
    return declared
