"""Data-parallel training: two CPU processes under torchrun (gloo) on the smoke corpus follow the
single-process run — the same batches split between them, gradients averaged — to float rounding."""

import json
import subprocess
import sys
import tomllib

import numpy as np
from safetensors.numpy import load_file

from gdp_train.features import ROOT


def write_config(path, epochs: int = 2) -> None:
    text = (ROOT / "training/configs/default.toml").read_text()
    cfg = tomllib.loads(text)
    lines = []
    for line in text.splitlines():
        key = line.split("=")[0].strip()
        if key == "epochs":
            line = f"epochs = {epochs}"
        elif key == "threads":
            line = "threads = 1"
        elif key == "device":
            line = 'device = "cpu"'
        lines.append(line)
    path.write_text("\n".join(lines) + "\n")
    assert tomllib.loads(path.read_text())["train"]["epochs"] == epochs and cfg["train"]["batch_pairs"] > 1


def test_two_processes_follow_one(smoke, tmp_path):
    config = tmp_path / "cfg.toml"
    write_config(config)
    common = ["--corpus", str(smoke), "--config", str(config)]
    one, two = tmp_path / "one.safetensors", tmp_path / "two.safetensors"
    subprocess.run(
        [sys.executable, "-m", "gdp_train.train", *common, "--out", str(one), "--report", str(tmp_path / "one.json")],
        cwd=ROOT / "training",
        check=True,
        capture_output=True,
    )
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "torch.distributed.run",
            "--standalone",
            "--nproc_per_node",
            "2",
            "-m",
            "gdp_train.train",
            *common,
            "--out",
            str(two),
            "--report",
            str(tmp_path / "two.json"),
        ],
        cwd=ROOT / "training",
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    a, b = load_file(str(one)), load_file(str(two))
    assert a.keys() == b.keys()
    worst = max(float(np.abs(a[k] - b[k]).max() / (np.abs(a[k]).max() + 1e-12)) for k in a)
    logs = [json.loads((tmp_path / f"{n}.json").read_text()) for n in ("one", "two")]
    assert logs[1]["processes"] == 2
    print(
        f"largest relative weight difference {worst:.2e}; val {logs[0]['best_val_mm']:.5f} vs {logs[1]['best_val_mm']:.5f} mm"
    )
    assert worst < 5e-3, worst  # unsynced batch norm statistics give 0.4
    assert abs(logs[0]["best_val_mm"] - logs[1]["best_val_mm"]) < 1e-3
