"""The README's install-dependent instructions run as written: the RecordVideo example
(the ``video`` extra) and the rl-zoo3 commands (the ``zoo`` extra)."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import yaml

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()


def fenced_block(heading: str, language: str) -> str:
    """The first ``language`` code block after ``heading`` in the README."""
    section = README[README.index(heading) :]
    return re.search(rf"```{language}\n(.*?)```", section, re.S).group(1)


def commands(block: str, program: str) -> list[list[str]]:
    """The ``program`` command lines of a bash block (continuations joined, comments cut)."""
    joined = block.replace("\\\n", " ")
    lines = [line.split("  #")[0] for line in joined.splitlines()]
    return [shlex.split(line) for line in lines if line.startswith(program)]


def test_the_record_video_example_writes_an_mp4(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(fenced_block("### Recording a video", "python"), {})
    (video,) = (tmp_path / "videos").glob("dpcrane-episode-0.mp4")
    frames = iio.imread(video)
    assert frames.shape[0] == 101  # the reset frame and 100 steps
    assert frames.std() > 0.0  # not a blank picture


def test_the_rl_zoo3_commands_name_a_conf_file_with_this_envs_entry():
    zoo = commands(fenced_block("**With rl-zoo3**", "bash"), "python -m rl_zoo3.train")
    assert len(zoo) == 2
    for argv in zoo:
        conf = REPO / argv[argv.index("--conf-file") + 1]
        entry = yaml.safe_load(conf.read_text())[argv[argv.index("--env") + 1]]
        assert {"normalize", "env_wrapper", "env_kwargs", "n_envs"} <= set(entry)


def test_the_rl_zoo3_train_and_enjoy_commands_run(tmp_path):
    """The README's train command (cut to 300 steps) and its enjoy command on the result."""
    block = fenced_block("**With rl-zoo3**", "bash")
    logs = str(tmp_path / "logs")

    def run(program, *extra):
        argv = [logs if a == "logs/" else a for a in commands(block, program)[0]]
        proc = subprocess.run(
            [sys.executable, *argv[1:], *extra],
            capture_output=True, text=True, cwd=REPO, timeout=300,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr[-2000:]
        return proc.stdout

    run("python -m rl_zoo3.train", "-n", "300", "--seed", "0")
    assert (tmp_path / "logs" / "sac" / "DPCraneResidual-v0_1" / "DPCraneResidual-v0.zip").is_file()
    out = run("python -m rl_zoo3.enjoy", "-n", "200")  # the last -n wins
    assert "Episode Length 200" in out  # the yml's 50 ms agent step: 10 s in 200 steps
