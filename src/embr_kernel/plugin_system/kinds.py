"""The kinds of implementation plugins register, one registry each.

``members`` are what the registry checks every implementation has (the
contracts are in the modules named); ``table`` is where embr.toml keeps each
implementation's options (``[renderers.moderngl]``).
"""

from embr_kernel.plugin_system.registry import RegistryKind

KINDS = (
    RegistryKind(
        "actuator", "register_actuators", ("name", "channel", "constraint_kinds", "create"), "actuators"
    ),  # embr_kernel.contracts.actuator
    RegistryKind(
        "blend policy", "register_blend_policies", ("name", "blend"), "blend_policies"
    ),  # embr_kernel.contracts.blending
    RegistryKind(
        "renderer", "register_renderers", ("name", "capabilities", "open"), "renderers"
    ),  # embr_kernel.output.renderer
    RegistryKind(
        "frontend", "register_frontends", ("name", "extensions", "claims", "parse"), "frontends"
    ),  # embr_kernel.contracts.frontend
    RegistryKind(
        "behaviour", "register_behaviours", ("name", "parameters", "create"), "behaviours"
    ),  # embr_kernel.contracts.behaviour
    RegistryKind(
        "character", "register_characters", ("name", "aliases", "load"), "characters"
    ),  # embr_kernel.core.character
    RegistryKind(
        "feedback listener", "register_feedback_listeners", ("name", "receive"), "feedback_listeners"
    ),  # embr_kernel.engine.feedback
    RegistryKind(
        "speech planner", "register_speech_planners", ("name", "plan", "voices"), "speech_planners"
    ),  # embr_kernel.contracts.speech
    RegistryKind("lipsync model", "register_lipsync_models", ("name", "curves"), "lipsync_models"),  # the same
    RegistryKind(
        "frontend extension", "register_frontend_extensions", ("name", "frontend"), "frontend_extensions"
    ),  # the front-end's own contract (BML: embr_frontend_bml.extensions)
)

BY_KEY = {kind.key: kind for kind in KINDS}
BY_TABLE = {kind.table: kind for kind in KINDS}

#: Distributions of this repository that provide a name, for "install it with" hints.
KNOWN_DISTRIBUTIONS = {
    ("actuator", "morph"): "embr-actuator-morph",
    ("actuator", "shader"): "embr-actuator-shader",
    ("actuator", "autonomous-parameter"): "embr-actuator-autonomous-parameter",
    ("actuator", "skeletal"): "embr-actuator-skeletal",
    ("actuator", "clip"): "embr-actuator-clip",
    ("actuator", "root"): "embr-actuator-skeletal",
    ("behaviour", "blinking"): "embr-autonomous-blinking",
    ("behaviour", "breathing"): "embr-autonomous-breathing",
    ("behaviour", "saccades"): "embr-autonomous-saccades",
    ("behaviour", "gaze"): "embr-autonomous-gaze",
    ("behaviour", "idle"): "embr-autonomous-idle",
    ("renderer", "moderngl"): "embr-renderer-moderngl",
    ("renderer", "pyvista"): "embr-renderer-pyvista",
    ("character", "default"): "embr-character-default",
    ("character", "Amber"): "embr-character-default",
    ("character", "Alfonse"): "embr-character-default",
}

#: Which of this repository's actuators realises each constraint kind (for "install it with" hints).
ACTUATOR_OF_KIND = {
    "POSITION_CONSTRAINT": "skeletal",
    "ORIENTATION_CONSTRAINT": "skeletal",
    "SWIVEL_CONSTRAINT": "skeletal",
    "LOOK_AT_CONSTRAINT": "skeletal",
    "POSE_TARGET": "skeletal",
    "ANIMATION": "clip",
    "MORPH_TARGET": "morph",
    "SHADER": "shader",
    "AUTONOMOUS_BEHAVIOR": "autonomous-parameter",
    "ROOT_CONSTRAINT": "root",
}
