"""The kernel's hooks: every extension point a plugin can implement.

A plugin is a module with functions decorated ``@embr_kernel.hookimpl`` and
named like the specs below, listed under the ``embr`` entry-point group of its
distribution. Registration hooks are called **once**, when a kernel starts,
for each plugin on its own (a plugin that raises is reported, never fatal);
nothing here is called per frame or per joint. Each receives a ``register``
callback: call it once per implementation. An implementation is any object
with a ``name`` (and optionally ``aliases`` and ``options``, the defaults of its
``[<kind>s.<name>]`` table in embr.toml); the contract of each kind lives in the
module named in its spec.
"""

import pluggy

hookspec = pluggy.HookspecMarker("embr")
hookimpl = pluggy.HookimplMarker("embr")


@hookspec
def register_actuators(register):
    """Register :class:`embr_kernel.contracts.actuator.ActuatorType` objects: what drives
    joints, morph weights, shader or autonomous parameters for a constraint kind."""


@hookspec
def register_blend_policies(register):
    """Register :class:`embr_kernel.contracts.blending.BlendPolicy` objects: how concurrent
    contributions to one pose channel combine (``[blending]`` picks them)."""


@hookspec
def register_renderers(register):
    """Register :class:`embr_kernel.output.renderer.RendererType` objects (``renderer =``
    in embr.toml or ``--renderer`` picks one)."""


@hookspec
def register_frontends(register):
    """Register :class:`embr_kernel.contracts.frontend.Frontend` objects: input languages
    that turn text into the kernel's motion description."""


@hookspec
def register_behaviours(register):
    """Register :class:`embr_kernel.contracts.behaviour.BehaviourType` objects: autonomous
    behaviours (breathing, blinking, …) with their declared parameters."""


@hookspec
def register_characters(register):
    """Register :class:`embr_kernel.core.character.CharacterPackage` objects: named
    characters (``character =`` in embr.toml or ``--character`` picks one)."""


@hookspec
def register_commands(cli):
    """Add ``embr`` subcommands: ``cli`` is a :class:`click.Group`; call
    ``cli.command()`` or ``cli.add_command``. Called once when the CLI starts."""


@hookspec
def register_feedback_listeners(register):
    """Register :class:`embr_kernel.engine.feedback.FeedbackListener` objects: told of every
    feedback event of every engine (sequence and key pose reached, scripts rejected, …)."""


@hookspec
def register_speech_planners(register):
    """Register :class:`embr_kernel.contracts.speech.SpeechPlanner` objects: text → word, mark and viseme
    timing (and audio) before a speech is scheduled; without one, ``speech.estimate`` is used."""


@hookspec
def register_lipsync_models(register):
    """Register :class:`embr_kernel.contracts.speech.LipsyncModel` objects: a plan's phonemes →
    viseme curves (coarticulation), for plans of any planner; the first, or ``dominance``, is used."""


@hookspec
def register_frontend_extensions(register):
    """Register extensions of a front-end's language: objects whose ``frontend`` names it; what
    else they carry is that front-end's contract (BML: handlers of namespaced elements, lexicon
    files — ``embr_frontend_bml.extensions``)."""
