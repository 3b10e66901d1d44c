"""What ``embr serve`` listens on and how far it lets clients go, checked before anything opens:
loopback unless told otherwise, and never beyond it without a token."""

from __future__ import annotations

import ipaddress

import attrs

from embr_kernel.core.errors import ConfigError

LOOPBACK_NAMES = ("localhost",)


def is_loopback(host: str) -> bool:
    """Whether ``host`` (an address or ``localhost``) is this machine's loopback."""
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def endpoint(text: str, default_host: str = "127.0.0.1") -> tuple[str, int]:
    """``[HOST:]PORT`` → (host, port)."""
    host, _, port = text.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        raise ConfigError(f"expected [HOST:]PORT, got {text!r}") from None
    if not 0 < number < 65536:
        raise ConfigError(f"port {number} is not 1 … 65535")
    return host or default_host, number


@attrs.frozen
class Limits:
    """What one client may send and keep waiting (each hit: one error naming the limit)."""

    message_bytes: int = 1 << 20  # one WebSocket message
    line_chars: int = 1 << 16  # one TCP/EMBRScript line
    clients: int = 64
    queued_events: int = 10_000  # outbound, per client: beyond, the client is too slow (close 4009)
    messages_per_second: float = 50.0
    burst: int = 200
    pending_elements: int = 1_000  # per client, not yet ended
    hello_seconds: float = 5.0  # a client that must authenticate does so within this


@attrs.frozen
class Settings:
    host: str = "127.0.0.1"
    ws_port: int | None = 5557
    tcp_port: int | None = 5555
    udp_feedback: tuple[str, int] | None = None
    allow_remote: bool = False
    tcp_remote: bool = False
    token: str | None = None
    insecure_no_auth: bool = False
    clock: str = "realtime"
    fps: float = 60.0
    seed: int = 0
    tcp_replies: bool = False
    tcp_shared_state: bool = False
    deny_time_reset: bool = False
    drain_timeout: float = 5.0
    media_dir: str | None = None
    record: str | None = None  # OUT.npz | OUT.mp4 | OUT.gif (.recording)
    limits: Limits = Limits()

    def check(self) -> None:
        """Refuse what would expose the realizer: a non-loopback address without ``allow_remote``,
        ``allow_remote`` without a token (unless ``insecure_no_auth``), a remote UDP destination."""
        if self.clock not in ("realtime", "offline"):
            raise ConfigError(f"--clock must be realtime or offline, not {self.clock!r}")
        if not self.fps > 0:
            raise ConfigError(f"--fps must be positive, got {self.fps:g}")
        if not is_loopback(self.host) and not self.allow_remote:
            raise ConfigError(
                f"--host {self.host} listens beyond this machine: add --allow-remote (and a token) to mean it"
            )
        if self.allow_remote and not self.token and not self.insecure_no_auth:
            raise ConfigError("--allow-remote needs a token (--token-file or EMBR_SERVE_TOKEN)")
        if self.udp_feedback is not None and not is_loopback(self.udp_feedback[0]) and not self.allow_remote:
            raise ConfigError(f"--udp-feedback {self.udp_feedback[0]} is not this machine: add --allow-remote")
        if self.ws_port is None and self.tcp_port is None:
            raise ConfigError("nothing to listen on: give a WebSocket or a TCP port")

    @property
    def tcp_host(self) -> str:
        """TCP (no Origin, no handshake) stays on loopback unless ``tcp_remote``."""
        return self.host if self.tcp_remote or is_loopback(self.host) else "127.0.0.1"
