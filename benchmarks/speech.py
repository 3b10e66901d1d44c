"""What speech costs: the voice process's start, planning per second of speech (espeak-ng's
phonemes, marks and audio), the lip-sync curves per second of speech, a BML speech from ``submit``
to its first posed frame, an EMBRScript SPEECH's submit and the frames while it speaks. Targets
(the speech issue): planning well under real time; the lip-sync actuator (which samples the
viseme curves every frame) ≤ 20 µs per character-frame; a live SPEECH's first audible sample
within one frame of its END (a stream pulling blocks in real time stands in for the device).

Run: ``python benchmarks/speech.py``
"""

from __future__ import annotations

import statistics
import time

from embr_kernel import Kernel, Pose
from embr_kernel.contracts.actuator import ActuatorRequest, KeyTarget
from embr_kernel.contracts.speech import SpeechRequest
from embr_kernel.core import description as d
from embr_kernel.engine import Engine

SENTENCES = [
    "Hello, I am your virtual guide.",
    "Today we will look at the paintings of the northern gallery, one by one.",
    "Please follow me, and mind the step on your left.",
    "The weather tomorrow will be mostly sunny, with a light breeze from the west.",
    "If you have any questions, just raise your hand and I will come to you.",
]


def main() -> None:
    import embr_lipsync
    from embr_speech_espeak import EspeakPlanner

    planner = EspeakPlanner()
    kernel = Kernel()
    character, lipsync = kernel.character(), kernel.actuators.get("lipsync")
    pose = Pose.rest(character.layout)
    start = time.perf_counter()
    planner.plan(SpeechRequest("Ready.", voice="en-us"))
    print(f"voice process start and first plan: {1000 * (time.perf_counter() - start):.0f} ms")
    per_second, curve_per_second, frame_sample = [], [], []
    for round_ in range(3):
        for text in SENTENCES:
            request = SpeechRequest(f"{text} {round_}", voice="en-us")  # a new request: not cached
            t = time.perf_counter()
            plan = planner.plan(request)
            per_second.append((time.perf_counter() - t) / plan.duration)
            t = time.perf_counter()
            curves = embr_lipsync.dominance(plan, "en-us")
            curve_per_second.append((time.perf_counter() - t) / plan.duration)
            (sampler,) = lipsync.create(ActuatorRequest(character, (KeyTarget(1.0, (d.Lipsync(curves),)),)))
            sampler.begin(pose)
            t = time.perf_counter()
            for k in range(600):
                sampler.sample(k / 600, pose)
            frame_sample.append((time.perf_counter() - t) / 600)
    long = (" ".join(SENTENCES) * 30)[:10_000]  # the most one SPEECH says
    t = time.perf_counter()
    plan = planner.plan(SpeechRequest(long, voice="en-us"))
    planned = time.perf_counter() - t
    t = time.perf_counter()
    embr_lipsync.dominance(plan, "en-us")
    print(
        f"10,000 characters ({plan.duration:.0f} s of speech): planned in {planned:.2f} s, "
        f"curves in {time.perf_counter() - t:.2f} s (linear: targets reach 3 s)"
    )
    plan_ms, curve_ms = 1000 * statistics.median(per_second), 1000 * statistics.median(curve_per_second)
    print(f"espeak-ng plan: {plan_ms:.1f} ms per second of speech (real-time factor {plan_ms / 1000:.3f})")
    print(f"dominance curves: {curve_ms:.2f} ms per second of speech")
    print(f"lip-sync actuator: {1e6 * statistics.median(frame_sample):.1f} µs per character-frame (target ≤ 20 µs)")
    engine = Engine(kernel)
    from embr_frontend_bml import BMLRealizer

    realizer = BMLRealizer(engine)
    times = []
    for n in range(5):
        text = SENTENCES[n % len(SENTENCES)].replace(",", f" <sync id='m{n}'/>,")
        block = f'<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b{n}" composition="APPEND">'
        block += f'<speech id="s"><text>{text} {n}</text></speech></bml>'
        t = time.perf_counter()
        realizer.submit(block)
        engine.advance(engine.time + 1 / 60)
        times.append(time.perf_counter() - t)
    print(f"BML speech, submit → first posed frame: {1000 * statistics.median(times):.0f} ms (median of 5)")
    times, frames = [], []
    for n in range(5):
        script = f"BEGIN SPEECH\n  SPEECH_ID:s{n} CHARACTER:Amber VOICE:en-us INTERRUPT:true\n"
        script += f"  TEXT:{SENTENCES[n % len(SENTENCES)]} {n}\nEND\n"
        t = time.perf_counter()
        engine.submit(script, f"s{n}.embr")  # planned at END: the voice, the mouth, the sound
        times.append(time.perf_counter() - t)
        t = time.perf_counter()
        for _ in range(60):
            engine.advance(engine.time + 1 / 60)
        frames.append((time.perf_counter() - t) / 60)
    print(f"EMBRScript SPEECH, submit (plan, mouth, sound): {1000 * statistics.median(times):.0f} ms (median of 5)")
    print(f"a frame while speaking: {1000 * statistics.median(frames):.2f} ms")
    latencies = [first_sound_latency(f"Ah, there {n}.") for n in range(9)]
    print(
        f"live SPEECH, END → first audible sample: {1000 * statistics.median(latencies):.0f} ms median, "
        f"{1000 * max(latencies):.0f} ms the most of 9 (target ≤ one frame, 17 ms)"
    )


def first_sound_latency(text: str = "Ah, there.") -> float:
    """Seconds from a live SPEECH's submit (its END read) until the stream first carries its voice:
    a stream pulling 512-frame blocks in real time on its own thread, as a device would."""
    import threading

    import numpy as np

    from embr_kernel.output.speaker import open_speaker

    heard: list[float] = []

    class RealTimeStream:
        latency = 0.0

        def __init__(self, rate, block, callback):
            self.running = True

            def pull():
                out = np.zeros((block, 1), np.int16)
                while self.running:
                    callback(out, block, None, None)
                    if out.any() and not heard:
                        heard.append(time.perf_counter())
                    time.sleep(block / rate)

            threading.Thread(target=pull, daemon=True).start()

        def close(self):
            self.running = False

    engine = Engine(Kernel())
    engine.kernel.speech_planner()(SpeechRequest("Warm up.", voice="en-us"))  # the voice process started
    speaker = open_speaker(engine, RealTimeStream)
    time.sleep(0.5)
    engine.advance(speaker.clock())  # a live run's frame, at the stream's clock
    start = time.perf_counter()
    engine.submit(f"BEGIN SPEECH\n  SPEECH_ID:s CHARACTER:Amber VOICE:en-us START:asap\n  TEXT:{text}\nEND\n")
    while not heard and time.perf_counter() - start < 5:
        time.sleep(0.001)
    speaker.close()
    return heard[0] - start if heard else float("nan")


if __name__ == "__main__":
    main()
