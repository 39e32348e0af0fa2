"""speak: says a text: always in the log, and aloud where a text-to-speech engine exists.

Nothing a behavior writes can reach the engine as an option or make it write elsewhere: the
text goes on the engine's standard input (`--stdin`), never on its command line; the voice is
a plain voice name; a WAV file is a plain file name, written into the speech folder
($ROSCO_HOME/speech/) through a temporary file there, renamed when the engine succeeded.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import AfterValidator, Field

from executive.blocks import Block, BlockContext, register
from executive.confine import speech_dir
from executive.params import Param

ENGINES = ("espeak-ng", "espeak")
VOICE_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_+-]{0,39}$"          # espeak-ng keeps 40 bytes of it
WAV_PATTERN = r"^$|^[A-Za-z0-9][A-Za-z0-9_-]*(\.[A-Za-z0-9_-]+)*\.wav$"
WAV_NAME_MAX = 64


def voice_problem(voice: str) -> str | None:
    if re.match(VOICE_PATTERN, voice):
        return None
    return (f"'{voice}' is not a voice name: letters, digits, '_', '-' and '+', starting with a letter or "
            "digit, at most 40 (e.g. en, en-us, en+f3; `espeak-ng --voices` lists them)")


def wav_problem(name: str) -> str | None:
    """Why `name` cannot be the WAV file's name; None if it can ("" is: no file)."""
    if len(name) <= WAV_NAME_MAX and re.match(WAV_PATTERN, name):
        return None
    where = f"speech files are written into $ROSCO_HOME/speech/ (here {speech_dir()})"
    if "/" in name or "\\" in name or name in (".", ".."):
        return f"'{name}' is a path: give a plain file name such as hello.wav; {where}"
    if name.startswith("-"):
        return f"'{name}' starts with '-': give a plain file name such as hello.wav; {where}"
    return (f"'{name}' is not a usable file name: letters, digits, '_', '-' and '.', ending in .wav, at most "
            f"{WAV_NAME_MAX} characters, e.g. hello.wav; {where}")


def _no_rule(_value: str) -> str | None:
    return None


@dataclass(frozen=True)
class RuledText(Param):
    """A text parameter with a rule of its own, checked when the behavior is validated."""

    rule: Callable[[str], str | None] = _no_rule
    pattern: str = ""      # the rule as a regular expression, for the JSON Schema

    def annotation(self, owner: str) -> Any:
        return Annotated[super().annotation(owner), AfterValidator(self._ruled),
                         Field(json_schema_extra={"pattern": self.pattern} if self.pattern else None)]

    def _ruled(self, text: str) -> str:
        problem = self.rule(text)
        if problem:
            raise ValueError(problem)
        return text


def speech_command(engine: str, voice: str, wav_target: str = "") -> list[str]:
    """The engine's command line: options only, the text goes on its standard input.

    `wav_target` is a file name in the working folder the engine is started in."""
    problem = voice_problem(voice)
    if problem:
        raise ValueError(problem)
    if wav_target and ("/" in wav_target or wav_target.startswith("-")):
        raise ValueError(f"'{wav_target}' is not a plain file name")
    return [engine, "--stdin", "-v", voice, *(["-w", wav_target] if wav_target else [])]


@register
class Speak(Block):
    name = "speak"
    doc = ("Says a text (logged; spoken with espeak-ng where it is installed, or written to a WAV file in "
           "$ROSCO_HOME/speech/).")
    params = (Param("text", "str", "what to say", "hello world"),
              RuledText("voice", "str", "espeak voice name, e.g. en, en-us, en+f3", "en", rule=voice_problem,
                        pattern=VOICE_PATTERN),
              RuledText("wav_file", "str", "write the speech to this WAV file in $ROSCO_HOME/speech/ instead of "
                        "playing it (a plain file name, e.g. hello.wav)", "", rule=wav_problem, pattern=WAV_PATTERN))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        engine = next((e for e in ENGINES if shutil.which(e)), None)
        ctx.report(f'said "{params["text"]}"' + ("" if engine else " (no speech engine installed: text only)"))
        if engine is None:
            return "succeeded"
        wav = params["wav_file"]
        problem = wav_problem(wav)
        if problem:
            return ctx.abort(problem)
        folder = speech_dir() if wav else None
        partial = f".{wav}.{uuid.uuid4().hex[:8]}.part" if wav else ""
        try:
            cmd = speech_command(engine, params["voice"], partial)
        except ValueError as err:
            return ctx.abort(str(err))
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
        speaking = subprocess.Popen(cmd, cwd=folder, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.PIPE)
        try:
            speaking.stdin.write(params["text"].encode())
            speaking.stdin.close()
        except BrokenPipeError:
            pass   # it ended already: its exit status says why
        while speaking.poll() is None:
            if not ctx.sleep(0.05):
                speaking.terminate()
                speaking.wait()
                _discard(folder, partial)
                return "preempted"
        if speaking.returncode != 0:
            _discard(folder, partial)
            return ctx.abort(f"{engine} failed: {speaking.stderr.read().decode(errors='replace').strip()}")
        if folder is not None:
            os.replace(folder / partial, folder / wav)   # a link named `wav` is replaced, not written through
        return "succeeded"


def _discard(folder: Path | None, partial: str) -> None:
    if folder is not None:
        (folder / partial).unlink(missing_ok=True)
