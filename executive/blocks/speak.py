"""speak: says a text: always in the log, and aloud where a text-to-speech engine exists."""
from __future__ import annotations

import shutil
import subprocess
from typing import Any

from executive.blocks import Block, BlockContext, register
from executive.params import Param

ENGINES = ("espeak-ng", "espeak")


@register
class Speak(Block):
    name = "speak"
    doc = "Says a text (logged; spoken with espeak-ng where it is installed, or written to a WAV file)."
    params = (Param("text", "str", "what to say", "hello world"),
              Param("voice", "str", "espeak voice name", "en"),
              Param("wav_file", "str", "write the speech to this WAV file instead of playing it", ""))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        ctx.log.info("%s says: %s", ctx.path, params["text"])
        engine = next((e for e in ENGINES if shutil.which(e)), None)
        if engine is None:
            return "succeeded"  # the log is the speech when no engine is installed
        cmd = [engine, "-v", params["voice"], params["text"]]
        if params["wav_file"]:
            cmd[1:1] = ["-w", params["wav_file"]]
        speaking = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        while speaking.poll() is None:
            if not ctx.sleep(0.05):
                speaking.terminate()
                speaking.wait()
                return "preempted"
        if speaking.returncode != 0:
            return ctx.abort(f"{engine} failed: {speaking.stderr.read().decode(errors='replace').strip()}")
        return "succeeded"
