"""embr serve over loopback (ephemeral ports): the original's TCP lines (elements split anywhere,
rejected alone, long and partial lines), UDP key-pose datagrams in the original's format, the
WebSocket API's ops, acks and gap-free events, its errors, and what keeps it safe."""

import json
import random
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from embr_kernel import Config, Kernel
from embr_kernel.engine import Engine

from .conftest import run_embr

network = pytest.importorskip("embr_frontend_network", reason="embr-frontend-network is not installed")
pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")
from embr_frontend_network.server import Background  # noqa: E402
from embr_frontend_network.settings import Settings  # noqa: E402
from websockets.exceptions import ConnectionClosed, InvalidStatus  # noqa: E402

QUIET = [(f"behaviours.{n}.enabled", False, "test") for n in ("breathing", "idle", "saccades", "gaze", "blinking")]
FRAME = 1 / 60 + 1e-6


def _key(n: int, at: int, morph: str = "ExpSmileOpen") -> str:
    return (
        f"BEGIN K_POSE_SEQUENCE\n  CHARACTER:Amber\n  START:+0\n  BEGIN K_POSE\n    TIME_POINT:+{at}\n"
        f"    BEGIN MORPH_TARGET\n      MORPH_KEY:{morph}\n      MORPH_VALUE:0.{n + 1}\n      FEEDBACK_ID:k{n}\n"
        "    END\n  END\nEND\n"
    )


SCRIPT = _key(0, 300) + "TIME_RESET\n" + _key(1, 500, "ModBlinkLeft") + _key(2, 200)


def _engine() -> Engine:
    return Engine(Kernel(Config.load(use_working_directory=False, environ={}, overrides=QUIET)))


def _serve(**settings):
    return Background(_engine(), Settings(ws_port=0, tcp_port=0, clock="offline", **settings))


def _tcp(server, pieces, rng: random.Random | None = None, most: float = 0.0) -> None:
    """Send (with random pauses of up to ``most`` s between pieces), then wait until the server has
    read it all and closed (or closed on us: refused)."""
    with socket.create_connection(server.addresses["tcp"], timeout=10) as connection:
        try:
            for piece in pieces:
                connection.sendall(piece.encode() if isinstance(piece, str) else piece)
                if rng is not None:
                    time.sleep(rng.uniform(0, most))
            connection.shutdown(socket.SHUT_WR)
            while connection.recv(65536):
                pass
        except OSError:  # the server closed the connection first (a refused AUTH)
            pass


def _client(server, **options):
    return network.Client(f"ws://{server.addresses['ws'][0]}:{server.addresses['ws'][1]}/v1", **options)


def _baked(server) -> np.ndarray:
    with _client(server) as client:
        client.advance(1500)
    return server.engine.bake(0.1, 60)["Amber"].morph_weights


def test_tcp_elements_take_effect_at_their_end_however_the_bytes_arrive():
    with _serve() as whole:
        _tcp(whole, [SCRIPT])
        expected = _baked(whole)
    assert expected.max() > 0.2
    data = SCRIPT.encode()
    cuts = sorted(random.Random(7).sample(range(1, len(data)), 40))
    ways = {
        "lines": SCRIPT.splitlines(keepends=True),
        "bytes": [data[a:b] for a, b in zip([0, *cuts], [*cuts, len(data)], strict=True)],  # mid-token, mid-line
        "crlf": [SCRIPT.replace("\n", "\r\n")],
    }
    for name, pieces in ways.items():
        with _serve() as server:
            _tcp(server, pieces)
            assert np.array_equal(_baked(server), expected), name


def test_tcp_rejects_a_bad_element_alone_and_says_so_with_replies():
    long_line = "# " + "x" * 70_000 + "\n"
    text = _key(0, 300).replace("Amber", "Nobody") + _key(1, 300)[:40] + long_line + _key(1, 300)[40:] + _key(2, 300)
    with _serve(tcp_replies=True) as server:
        with socket.create_connection(server.addresses["tcp"], timeout=10) as connection:
            connection.sendall(text.encode() + b"# 60 KiB of comment " + b"y" * 60_000 + b"\n" + b"# no newline")
            connection.shutdown(socket.SHUT_WR)
            replies = b""
            while chunk := connection.recv(65536):
                replies += chunk
        acks = [json.loads(line) for line in replies.splitlines() if line]
    errors = [e["message"] for a in acks for e in a["errors"]]
    assert any("unknown character 'Nobody'" in e for e in errors)
    assert any("line longer than 65,536 characters" in e for e in errors)  # its element (k1) rejected
    accepted = [a for ack in acks for a in ack["accepted"]]
    assert len(accepted) == 1 and accepted[0]["character"] == "Amber"  # k2 only
    assert any(w["code"] == "partial_line" for a in acks for w in a["warnings"])


def test_udp_sends_one_original_datagram_per_feedback_key_when_reached():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as listener:
        listener.bind(("127.0.0.1", 0))
        listener.settimeout(5)
        with _serve(udp_feedback=listener.getsockname()) as server:
            _tcp(server, [_key(0, 300) + _key(1, 500, "ModBlinkLeft")])
            with _client(server) as client:
                client.advance(1000)
            got = sorted(listener.recvfrom(4096)[0] for _ in range(2))
            listener.settimeout(0.3)
            with pytest.raises(TimeoutError):
                listener.recvfrom(4096)  # exactly once each
    assert got == [b"\n\nk0\ntime: 300\nerror value: 0", b"\n\nk1\ntime: 500\nerror value: 0"]


def test_websocket_ops_acks_in_order_and_gap_free_events():
    with _serve() as server, _client(server, name="test") as client:
        assert client.welcome["type"] == "welcome" and client.welcome["characters"] == ["Amber"]
        assert "embrscript" in client.welcome["languages"]
        script = _key(0, 300)
        first, second, third = script[:50], script[50:120], script[120:]
        acks = [client.submit(part) for part in (first, second, third)]  # one element in three messages
        assert [a["open"] for a in acks] == [True, True, False] and acks[2]["accepted"][0]["end_ms"] == 300.0
        rejected = client.submit(_key(1, 100).replace("Amber", "Nobody"))
        assert rejected["errors"][0]["line"] == 13 and "Nobody" in rejected["errors"][0]["message"]  # its line
        assert client.submit(_key(2, 600))["accepted"][0]["ref"] == 1  # the next one is fine
        state = client.state()
        assert [p["ref"] for p in state["characters"]["Amber"]["pending"]] == [0, 1]
        assert client.request("ping")["type"] == "pong"
        client.advance(1000)
        events = client.events(0.3)
        assert [e["seq"] for e in events] == list(range(1, len(events) + 1))
        reached = [e for e in events if e["type"] == "keypose_reached"]
        assert [e["feedback_id"] for e in reached] == ["k0", "k2"]
        assert all(0 <= e["actual_ms"] - e["scheduled_ms"] <= 1000 * FRAME for e in events)
        ack = client.submit(_key(3, 5000))
        assert client.cancel(ack["accepted"][0]["ref"])["refs"] == [2]
        client.advance(100)
        (end,) = [e for e in client.events(0.3) if e["type"] == "sequence_end"]
        assert end["reason"] == "cancelled"


@pytest.mark.parametrize(
    "message, code",
    [
        ("[" * 100_000, "bad_json"),
        ('{"op": "submit", "text": 1' + "1" * 5000 + "}", "bad_json"),  # json refuses 5,000 digits
        ("not json", "bad_json"),
        ('["a list"]', "bad_request"),
        ('{"op": "frobnicate"}', "unknown_op"),
        ('{"op": "submit", "text": "x", "lang": "klingon"}', "unknown_language"),
        ('{"op": "cancel"}', "bad_request"),
        ('{"op": "advance", "ms": -5}', "bad_request"),
        ('{"op": "bake"}', "bad_request"),
        (b"\x00\xff binary", "bad_request"),
    ],
)
def test_malformed_requests_get_an_error_code_and_the_connection_stays(message, code):
    with _serve() as server, _client(server) as client:
        client._ws.send(message)
        reply = client._receive(time.monotonic() + 5)
        assert reply["type"] == "error" and reply["code"] == code, reply
        assert client.request("ping")["type"] == "pong"


def test_a_client_leaving_mid_element_changes_nothing_and_others_go_on():
    with _serve() as server, _client(server) as steady:
        leaving = _client(server)
        leaving.submit(_key(0, 300)[:80])  # half an element
        leaving._ws.send(b"\x00" * 10)
        leaving.close()
        time.sleep(0.2)
        assert steady.state()["characters"]["Amber"]["pending"] == []
        steady.submit(_key(1, 200))
        steady.advance(500)
        assert [e["feedback_id"] for e in steady.events(0.3) if e["type"] == "keypose_reached"] == ["k1"]


def test_listens_on_loopback_only_and_needs_a_token_beyond_it(tmp_path):
    with _serve() as server:
        assert server.addresses["ws"][0] == "127.0.0.1" and server.addresses["tcp"][0] == "127.0.0.1"
    result = run_embr("serve", "--host", "0.0.0.0")
    assert result.returncode == 2 and "--allow-remote" in result.stderr
    result = run_embr("serve", "--host", "0.0.0.0", "--allow-remote")
    assert result.returncode == 2 and "needs a token" in result.stderr


def test_a_bad_token_or_a_foreign_origin_is_refused_and_applies_nothing():
    from websockets.sync.client import connect

    with _serve(token="s3cret") as server:
        url = f"ws://127.0.0.1:{server.addresses['ws'][1]}/v1"
        with connect(url) as raw:
            raw.send(json.dumps({"op": "hello", "token": "wrong"}))
            assert json.loads(raw.recv(timeout=5))["code"] == "unauthorized"
            with pytest.raises(ConnectionClosed):
                raw.recv(timeout=5)
            assert raw.close_code == 4001
        with pytest.raises(InvalidStatus) as refused:
            connect(url, additional_headers={"Authorization": "Bearer nope"})
        assert refused.value.response.status_code == 401
        with pytest.raises(InvalidStatus) as refused:
            connect(url, origin="http://evil.example")
        assert refused.value.response.status_code == 403
        with _client(server, token="s3cret") as good:
            assert good.state()["characters"]["Amber"]["pending"] == []  # nothing of the bad client's
        _tcp(server, ["AUTH:wrong\n", _key(0, 100)])
        _tcp(server, [_key(1, 100)])  # no AUTH line at all
        assert server.engine.sequences() == 0
        _tcp(server, ["AUTH:s3cret\n", _key(2, 100)])
        assert server.engine.sequences() == 1


def test_embr_send_prints_errors_in_the_files_own_lines_and_waits(tmp_path):
    script = tmp_path / "s.embr"
    script.write_text(_key(0, 300) * 2 + _key(1, 300).replace("Amber", "Nobody"))
    line = script.read_text().splitlines().index("  CHARACTER:Nobody")  # its BEGIN, as embr bake says
    with Background(_engine(), Settings(ws_port=0, tcp_port=None)) as server:
        url = f"ws://127.0.0.1:{server.addresses['ws'][1]}/v1"
        for chunk in ((), ("--chunk-lines", "5")):
            result = run_embr("send", str(script), "--url", url, *chunk)
            assert result.returncode == 1, result.stderr
            assert f"{script}:{line}:1: error: unknown character 'Nobody'" in result.stderr, result.stderr
        script.write_text(_key(0, 300))
        result = run_embr("send", str(script), "--url", url, "--wait")
        assert result.returncode == 0, result.stderr
        assert json.loads(result.stdout.splitlines()[-1])["type"] == "sequence_end"
    result = run_embr("send", str(script), "--url", url)
    assert result.returncode == 1 and "cannot reach the server" in result.stderr


def test_embr_serve_starts_says_where_and_stops_on_sigterm(tmp_path):
    import imageio_ffmpeg

    from embr_kernel.output.track import PoseTrack

    from .conftest import embr_env

    serve = [sys.executable, "-m", "embr_kernel", "serve", "--ws-port", "0", "--tcp-port", "0", "--drain-timeout", "3"]
    process = subprocess.Popen(
        [*serve, "--fps", "30", "--record", str(tmp_path / "take.mp4")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=embr_env(),
    )
    try:
        lines = [process.stdout.readline() for _ in range(2)]
        assert lines[0].startswith("embr serve: WebSocket API on ws://127.0.0.1:") and "tcp://127.0.0.1:" in lines[1]
        port = int(lines[0].rsplit(":", 1)[1].split("/")[0])
        with network.Client(f"ws://127.0.0.1:{port}/v1") as client:
            (accepted,) = client.submit(_key(0, 2000))["accepted"]  # a 2 s sequence, then SIGTERM
            process.terminate()
            stopped = time.monotonic()
            seen = []
            with pytest.raises(ConnectionClosed):
                while True:
                    seen.append(json.loads(client._ws.recv(timeout=10)))
            assert client._ws.close_code == 1001
        assert seen[0]["type"] == "bye" and seen[0]["drain_ms"] == 3000
        (end,) = [e for e in seen if e["type"] == "sequence_end"]  # the sequence played out in the drain
        assert end["ref"] == accepted["ref"] and end["reason"] == "ended"
        assert process.wait(timeout=30) == 0 and time.monotonic() - stopped <= 3 + 1 + 10  # drain, then the render
        for line in process.stderr.read().splitlines():
            json.loads(line)  # every log line parses
        assert process.stdout.read().strip().endswith(f"recorded {tmp_path / 'take.mp4'}")
        track = PoseTrack.load(tmp_path / "take.npz")
        assert 2.0 * 30 <= track.frames and (tmp_path / "take.jsonl").read_text().count('"kind": "key"') == 1
        probe = [imageio_ffmpeg.get_ffmpeg_exe(), "-i", str(tmp_path / "take.mp4"), "-f", "null", "-"]
        shown = subprocess.run(probe, capture_output=True, text=True).stderr.rsplit("frame=", 1)[1].split()[0]
        assert int(shown) == track.frames  # the MP4 plays, every frame
    finally:
        process.kill()


def test_the_pose_stream_decodes_to_the_engines_pose_at_the_asked_rate():
    with _serve() as server, _client(server) as client:
        made = client.subscribe_poses("Amber", fps=30)
        character = server.engine.instance("Amber").character
        assert made["joints"] == list(character.layout.joint_names) and made["fps"] == 30
        assert made["floats"] == 4 * len(made["joints"]) + 3 + len(made["morphs"]) + len(made["shaders"])
        client.submit(_key(0, 300))
        client.advance(1000)
        frames = client.poses(0.5)
        assert 28 <= len(frames) <= 33 and [f["frame"] for f in frames] == list(range(len(frames)))
        assert np.allclose(np.diff([f["time"] for f in frames]), 1 / 30, atol=1 / 60 + 1e-9)
        last = frames[-1]
        pose = server.engine.pose("Amber")
        assert last["time"] == pytest.approx(server.engine.time)
        assert np.array_equal(last["rotation"], pose.rotation.astype(np.float32))
        assert np.array_equal(last["morph"], pose.morph.astype(np.float32))
        assert client.state()["clients"][0]["dropped_pose_frames"] >= 0


def _feedback_script() -> str:
    return "".join(_key(n, 200 + 100 * n) for n in range(4))


def test_one_client_misbehaving_leaves_another_whole():
    from websockets.sync.client import connect

    with _serve() as alone, _client(alone) as b:
        for part in (_feedback_script()[:300], _feedback_script()[300:]):
            b.submit(part)
        expected = b.advance(1000) and alone.engine.bake(0.2, 60)["Amber"].morph_weights
    with _serve() as server, _client(server) as b:
        url = f"ws://127.0.0.1:{server.addresses['ws'][1]}/v1"
        a = _client(server)
        refs = [a["ref"] for a in b.submit(_feedback_script()[:300])["accepted"]]
        a.submit(_key(9, 100)[:120])  # half a sequence
        a._ws.send("]]]garbage{{{")
        with connect(url) as big:
            big.send(json.dumps({"op": "submit", "text": "#" * (2 << 20)}))  # over the 1 MiB limit
            with pytest.raises(ConnectionClosed):
                big.recv(timeout=5)
            assert big.close_code == 1009
        a.close()  # mid-element
        refs += [a["ref"] for a in b.submit(_feedback_script()[300:])["accepted"]]
        assert [p["ref"] for p in b.state()["characters"]["Amber"]["pending"]] == refs == [0, 1, 2, 3]  # B's only
        b.advance(1000)
        events = b.events(0.3)
        assert [e["feedback_id"] for e in events if e["type"] == "keypose_reached"] == ["k0", "k1", "k2", "k3"]
        assert np.array_equal(server.engine.bake(0.2, 60)["Amber"].morph_weights, expected)


def test_a_thousand_malformed_messages_break_nothing():
    # fuzz/network.py: bad JSON, '[' × 100,000, 5,000-digit integers, wrong types, unknown ops, binary
    # frames, over-limit frames, random TCP bytes — while a control client's sequence runs
    from fuzz.network import SCRIPT as FUZZ_SCRIPT
    from fuzz.network import run

    assert run(1000, 11, [FUZZ_SCRIPT, SCRIPT, _feedback_script()]) == []


@pytest.mark.parametrize("name", ["leno-1.embr", "testInverseKinematics.embr", "testLookAt.embr", "tripleclap.embr"])
def test_a_corpus_script_streamed_line_by_line_bakes_as_embr_bake_does(shared, tmp_path, name):
    # all 24 of Amber/ are equal (the note); four here, one of each kind, to keep the suite short
    from embr_kernel.output.track import PoseTrack

    path = shared / "corpus/embr/scripts/Amber" / name
    result = run_embr("bake", str(path), "--seed", "7", "--fps", "60", "-o", str(tmp_path / "ref.npz"), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    engine = Engine(Kernel(Config.load(use_working_directory=False, environ={})), seed=7)
    settings = Settings(ws_port=0, tcp_port=0, clock="offline", seed=7, media_dir=str(tmp_path / "served"))
    with Background(engine, settings) as server:
        rng = random.Random(7)
        lines = path.read_text(errors="replace").splitlines(keepends=True)
        _tcp(server, lines, rng, 0.005 if len(lines) <= 300 else 0.0005)  # random pauses between lines
        with _client(server) as client:
            baked = client.bake(fps=60, name="take")
    reference, served = PoseTrack.load(tmp_path / "ref.npz"), PoseTrack.load(baked["tracks"]["Amber"])
    for field in ("time", "local_rotation", "local_translation", "morph_weights", "shader_values", "audio"):
        assert np.array_equal(getattr(reference, field), getattr(served, field)), field


def test_under_load_no_event_is_lost():
    # benchmarks/network_load.py at CI's size (10 clients × 50 scripts); its figures are in the note
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "network_load.py"
    spec = importlib.util.spec_from_file_location("network_load", path)
    load = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(load)
    assert load.main(["--clients", "10", "--scripts", "500", "--rounds", "1", "--instances", "2", "--rate", "10"]) == 0
    with pytest.raises(SystemExit, match="loopback only"):
        load.main(["--url", "ws://192.0.2.1:5557/v1"])


def test_cancel_on_disconnect_stops_what_a_client_left_behind():
    with _serve() as server, _client(server) as watcher:
        leaving = _client(server)
        leaving.request("hello", cancel_on_disconnect=True)
        leaving.submit(_key(0, 5000))
        staying = _client(server)
        staying.submit(_key(1, 5000))
        leaving.close()
        time.sleep(0.3)
        pending = {p["ref"] for p in watcher.state()["characters"]["Amber"]["pending"]}
        assert pending == {1}  # the leaver's sequence (0) is gone, the other's plays on
        staying.close()


def test_network_scripts_name_files_only_inside_the_media_folder(tmp_path):
    speech = "BEGIN SPEECH\n  SPEECH_ID:s CHARACTER:Amber AUDIO:{}\nEND\n"
    with _serve() as server, _client(server) as client:
        (error,) = client.submit(speech.format("x.wav"))["errors"]
        assert "may name no files" in error["message"] and "--media-dir" in error["message"]
    (tmp_path / "media").mkdir()
    with _serve(media_dir=str(tmp_path / "media")) as server, _client(server) as client:
        (error,) = client.submit(speech.format("../../etc/passwd"))["errors"]
        assert "is not beside the script or below it" in error["message"]
        (error,) = client.submit(speech.format("/etc/passwd"))["errors"]
        assert "is not beside the script or below it" in error["message"]
        (error,) = client.submit(speech.format("none.wav"))["errors"]  # inside: looked for, not there
        assert "none.wav" in error["message"] and "not beside" not in error["message"]


def test_the_pose_header_names_the_avatar_which_the_server_serves():
    import urllib.request

    with _serve() as server, _client(server) as client:
        made = client.subscribe_poses("Amber")
        assert made["avatar"] == "/v1/avatar/Amber.glb"
        port = server.addresses["ws"][1]
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{made['avatar']}", timeout=10) as answer:
            body = answer.read()
        assert body[:4] == b"glTF" and answer.headers["Content-Type"] == "model/gltf-binary"
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(f"http://127.0.0.1:{port}/v1/avatar/Nobody.glb", timeout=10)
    with _serve(token="t0k") as server:
        with pytest.raises(urllib.error.HTTPError, match="401"):
            urllib.request.urlopen(f"http://127.0.0.1:{server.addresses['ws'][1]}/v1/avatar/Amber.glb", timeout=10)


def test_the_offline_clock_adds_up_advances_shorter_than_a_frame():
    with _serve() as server, _client(server) as client:
        client.submit(_key(0, 100))
        times = [client.advance(5)["time_ms"] for _ in range(40)]  # 5 ms at a time, 60 fps
        assert times[-1] == pytest.approx(200.0)
        assert server.engine.time == pytest.approx(12 / 60)  # the frames it passed: 0, 1/60 … 12/60
        assert [e["feedback_id"] for e in client.events(0.3) if e["type"] == "keypose_reached"] == ["k0"]
