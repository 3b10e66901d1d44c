"""Plugin loading: entry points of group ``embr``, each on its own.

A plugin that fails to import, implements a hook the kernel does not know, or
raises while registering is recorded in :attr:`LoadedPlugins.failed` (name,
distribution, what failed) and left out; it never stops the CLI or the engine
unless ``plugins.strict`` is set. That includes a plugin calling ``sys.exit()``
or raising ``KeyboardInterrupt`` itself (:func:`plugin_code`); the user's own
Ctrl-C still stops the program. The built-ins (:data:`DEFAULT_PLUGINS`) go
through the same hooks, so a third party can replace any of them by name.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import importlib.metadata
import signal
import threading
import traceback
from collections.abc import Callable, Collection, Iterable, Iterator
from types import FrameType
from typing import Any

import attrs
import pluggy

from embr_kernel.core.errors import EmbrError
from embr_kernel.core.version import __version__
from embr_kernel.plugin_system import hookspecs

ENTRY_POINT_GROUP = "embr"
KERNEL_DISTRIBUTION = "embr-kernel"
DEFAULT_PLUGINS = (
    "embr_kernel.plugin_system.blend_policies",
    "embr_kernel.cli.character_commands",
    "embr_kernel.cli.render_commands",
    "embr_kernel.cli.track_commands",
    "embr_kernel.cli.script_commands",
    "embr_kernel.cli.engine_commands",
    "embr_kernel.cli.speech_commands",
)


KERNEL_LICENSE = "MIT"


def _license(dist) -> str:
    metadata = dist.metadata if dist else None
    return (metadata.get("License-Expression") or metadata.get("License") or "?") if metadata else "?"


@attrs.frozen
class PluginInfo:
    name: str
    distribution: str
    version: str
    module: str
    builtin: bool
    license: str = "?"  # the distribution's licence (SPDX expression where it states one)


@attrs.frozen
class PluginFailure:
    plugin: PluginInfo
    stage: str  # "import", "hooks" or the hook that raised
    error: str
    traceback: str = attrs.field(repr=False, default="")


@attrs.frozen
class SkippedPlugin:
    name: str
    distribution: str
    reason: str


@attrs.define
class LoadedPlugins:
    manager: pluggy.PluginManager
    loaded: list[PluginInfo] = attrs.Factory(list)
    failed: list[PluginFailure] = attrs.Factory(list)
    skipped: list[SkippedPlugin] = attrs.Factory(list)
    #: Names asked for in ``plugins.load`` that no distribution provides.
    not_found: list[str] = attrs.Factory(list)
    strict: bool = False

    def hooks_of(self, plugin: PluginInfo) -> list[str]:
        module = self.manager.get_plugin(plugin.name)
        callers = (self.manager.get_hookcallers(module) or []) if module is not None else []
        return sorted(caller.name for caller in callers)

    def fail(self, plugin: PluginInfo, stage: str, error: BaseException) -> None:
        """Record ``plugin`` as failed and unregister it."""
        if isinstance(error, PluginExit) and error.__cause__ is not None:  # always set by plugin_code
            error = error.__cause__
        described = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
        failure = PluginFailure(plugin, stage, described, traceback.format_exc())
        if self.strict:
            raise EmbrError(
                f"plugin {plugin.name} ({plugin.distribution}) failed at {stage}: {failure.error}"
            ) from error
        self.failed.append(failure)
        if plugin in self.loaded:
            self.loaded.remove(plugin)
        module = self.manager.get_plugin(plugin.name)
        if module is not None:
            self.manager.unregister(module)


def load_plugins(
    only: Collection[str] | None = None, disable: Collection[str] = (), strict: bool = False
) -> LoadedPlugins:
    """The built-ins, then every ``embr`` entry point allowed by ``only``
    (``None``: all) and not in ``disable``."""
    manager = pluggy.PluginManager("embr")
    manager.add_hookspecs(hookspecs)
    plugins = LoadedPlugins(manager, strict=strict)
    for module_name in DEFAULT_PLUGINS:
        info = PluginInfo(module_name, KERNEL_DISTRIBUTION, __version__, module_name, True, KERNEL_LICENSE)
        _register(plugins, info, functools.partial(importlib.import_module, module_name))
    seen: set[str] = set()
    for entry_point in sorted(_entry_points(), key=lambda ep: ep.name):
        dist = entry_point.dist
        info = PluginInfo(
            entry_point.name,
            dist.name if dist else "?",
            dist.version if dist else "?",
            entry_point.value,
            False,
            _license(dist),
        )
        if only is not None and entry_point.name not in only:
            plugins.skipped.append(SkippedPlugin(info.name, info.distribution, "not in plugins.load"))
        elif entry_point.name in disable:
            plugins.skipped.append(SkippedPlugin(info.name, info.distribution, "in plugins.disable"))
        elif entry_point.name in seen:
            plugins.skipped.append(
                SkippedPlugin(info.name, info.distribution, "another distribution has a plugin of that name")
            )
        else:
            seen.add(entry_point.name)
            _register(plugins, info, entry_point.load)
    plugins.not_found = sorted(set(only or ()) - seen)
    return plugins


def _entry_points() -> Iterable[importlib.metadata.EntryPoint]:
    return importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)


class PluginExit(Exception):
    """A plugin's own ``SystemExit`` or ``KeyboardInterrupt`` (its ``__cause__``), turned into
    an ordinary failure of that plugin by :func:`plugin_code`."""


@contextlib.contextmanager
def plugin_code() -> Iterator[None]:
    """Around a plugin's own code while it loads (its import, its registration hooks): a
    ``SystemExit`` or ``KeyboardInterrupt`` it raises becomes :class:`PluginExit`, failed like
    any error. A real Ctrl-C meanwhile still stops the program: on the main thread (the only one
    Python delivers SIGINT to) a handler installed for the while notes it, then does what the
    one before it does."""
    interrupted: list[int] = []
    previous = signal.getsignal(signal.SIGINT) if threading.current_thread() is threading.main_thread() else None
    noting = previous is not None  # None also where a handler not set from Python is there: left alone

    def note(signum: int, frame: FrameType | None) -> None:
        if previous == signal.SIG_IGN:
            return
        interrupted.append(signum)
        if callable(previous):
            return previous(signum, frame)  # Python's own handler raises KeyboardInterrupt
        raise KeyboardInterrupt  # SIG_DFL: the process would end

    if noting:
        signal.signal(signal.SIGINT, note)
    try:
        yield
    except (SystemExit, KeyboardInterrupt) as error:
        if interrupted:
            raise
        raise PluginExit(type(error).__name__) from error
    finally:
        if noting:
            signal.signal(signal.SIGINT, previous)


def owner_of(implementation: object) -> str:
    """The plugin whose code ``implementation`` (a behaviour, actuator, blend policy …) is, as
    ``embr plugins`` lists it, for messages that blame it: the entry point whose package holds
    its class, else the class's module."""
    module = type(implementation).__module__
    package = module.partition(".")[0]
    if package == "embr_kernel":
        return f"{KERNEL_DISTRIBUTION} (built-in)"
    for entry_point in _entry_points():
        if entry_point.module.partition(".")[0] == package:
            dist = entry_point.dist
            return (
                f"plugin '{entry_point.name}' ({dist.name} {dist.version})" if dist else f"plugin '{entry_point.name}'"
            )
    return f"module '{module}'"


def _register(plugins: LoadedPlugins, info: PluginInfo, load: Callable[[], Any]) -> None:
    try:
        with plugin_code():
            module = load()
    except Exception as error:
        plugins.fail(info, "import", error)
        return
    try:
        with plugin_code():
            plugins.manager.register(module, name=info.name)
        unknown = [caller.name for caller in plugins.manager.get_hookcallers(module) or [] if caller.spec is None]
        if unknown:
            known = ", ".join(sorted(n for n, c in vars(plugins.manager.hook).items() if c.spec))
            raise pluggy.PluginValidationError(
                module, f"implements unknown hook {', '.join(unknown)}; known hooks: {known}"
            )
    except Exception as error:  # includes pluggy's validation of hook signatures
        plugins.loaded.append(info)
        plugins.fail(info, "hooks", error)
        return
    plugins.loaded.append(info)
