"""The paper's ablation (Table 1) and VOCA-vs-GDPnet comparison (Table 2) on one corpus.

    python -m gdp_train.table1 --corpus ../data/corpus-mediapipe --out ../data/tables-mediapipe \
        --mgcn ../data/mgcn-mediapipe.pt --noise gaussian:20,gaussian:10,gaussian:0,babble:10,outliers:8

Trains every variant that has no model in --out yet (same config, data and seed; only the switches
differ), evaluates each on the val and test subjects and prints both tables as Markdown. Variants, as we
read the paper's Table 1 (each adds one thing):

    (a) VOCA's architecture: no dense connections, no attention, no constraint (our VOCA baseline)
    (b) + dense connections (eq. 1)
    (c) + squeeze-excitation attention in the decoder (eq. 2-3), without dense connections
    (d) dense + attention
    (e) dense + attention + Huber constraint to the MGCN code
    (f) dense + attention + HSIC constraint to the MGCN code = GDPnet
"""

from __future__ import annotations

import argparse
import copy
import json
import tomllib
from pathlib import Path

from .evaluate import evaluate
from .train import train
from .whisper_models import WHISPER_MODELS

VARIANTS = {
    "a": {"dense": False, "attention": False, "constraint": "none"},
    "b": {"dense": True, "attention": False, "constraint": "none"},
    "c": {"dense": False, "attention": True, "constraint": "none"},
    "d": {"dense": True, "attention": True, "constraint": "none"},
    "e": {"dense": True, "attention": True, "constraint": "huber"},
    "f": {"dense": True, "attention": True, "constraint": "hsic"},
}
BASELINE, GDPNET = "a", "f"


def variant_config(base: dict, variant: str, mgcn: Path | None) -> dict:
    cfg = copy.deepcopy(base)
    cfg["model"].update(VARIANTS[variant])
    if cfg["model"]["constraint"] != "none":
        if mgcn is None:
            raise SystemExit(f"variant ({variant}) needs a trained MGCN: pass --mgcn (python -m gdp_train.mgcn ...)")
        cfg["model"]["mgcn"] = str(mgcn.resolve())
    return cfg


def run_variant(corpus: Path, base: dict, variant: str, out: Path, mgcn: Path | None, region: str) -> dict:
    """Trains (unless already done) and evaluates one variant; returns its training report + rows."""
    model, report_path = out / f"{variant}.safetensors", out / f"{variant}.json"
    if not (model.exists() and report_path.exists()):
        print(f"== variant ({variant}): {VARIANTS[variant]}", flush=True)
        cfg = variant_config(base, variant, mgcn)
        cfg["data"]["region"] = region
        train(corpus, cfg, model, report_path)
    report = json.loads(report_path.read_text())
    if "rows" not in report:
        window = base["data"].get("encoder_window")
        report["rows"] = evaluate(model, corpus, region=region, encoder_window=tuple(window) if window else None)
        report_path.write_text(json.dumps(report, indent=1))
    return report


def noise_rows(corpus: Path, out: Path, variant: str, noises: list[str], region: str) -> list[dict]:
    """Test-subject rows of one variant under each noise, cached in --out."""
    path = out / f"{variant}-noise.json"
    cached = json.loads(path.read_text()) if path.exists() else []
    done = {r["noise"] for r in cached}
    for noise in noises:
        if noise not in done:
            cached += evaluate(out / f"{variant}.safetensors", corpus, ("test",), noise, region)
            path.write_text(json.dumps(cached, indent=1))
    return [r for r in cached if r["noise"] in noises]


def split_mean(rows: list[dict], split: str, key: str) -> float:
    """Frame-weighted mean of `key` over the split's subjects (NaN for a split without subjects)."""
    mine = [r for r in rows if r["split"] == split]
    frames = sum(r["frames"] for r in mine)
    return sum(r[key] * r["frames"] for r in mine) / frames if frames else float("nan")


def table1_markdown(reports: dict[str, dict]) -> str:
    lines = [
        "| variant | dense | attention | constraint | val: best style / as S00 (mm) | test: best style / as S00 (mm) | test lip, best style (mm) | best epoch | time to best val (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for v, rep in reports.items():
        sw, rows = VARIANTS[v], rep["rows"]
        best_epoch = min(rep["history"], key=lambda h: h["val_mm"])["epoch"]
        cells = [f"({v})", "yes" if sw["dense"] else "no", "yes" if sw["attention"] else "no", sw["constraint"]]
        for split in ("val", "test"):
            cells.append(
                f"{split_mean(rows, split, 'best_mean_vertex_mm'):.3f} / {split_mean(rows, split, 'mean_vertex_mm'):.3f}"
            )
        cells += [
            f"{split_mean(rows, 'test', 'best_lip_vertex_mm'):.3f}",
            f"{best_epoch}/{len(rep['history'])}",
            f"{rep['secs_to_best']:.0f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def real_speech_rows(reports: dict[str, dict], out: Path, real_speech: Path) -> dict[str, dict]:
    """Each variant's error on the real recordings (gdp_train.corpus.real_speech), cached in its report."""
    rows = {}
    for v, rep in reports.items():
        if "real_rows" not in rep:
            rep["real_rows"] = evaluate(out / f"{v}.safetensors", real_speech, ("real",))
            (out / f"{v}.json").write_text(json.dumps(rep, indent=1))
        rows[v] = rep["real_rows"]
    return rows


def real_speech_markdown(rows: dict[str, list[dict]], front_end: str) -> str:
    lines = [
        "| variant | front-end | frames | as S00: mean / lip (mm) | best style: mean / lip (mm) | still face: mean / lip (mm) |",
        "|---|---|---|---|---|---|",
    ]
    for v, rs in rows.items():
        frames = sum(r["frames"] for r in rs)
        cells = [f"({v})", front_end, str(frames)]
        for key in ("", "best_", "still_"):
            cells.append(
                f"{split_mean(rs, 'real', key + 'mean_vertex_mm'):.3f} / {split_mean(rs, 'real', key + 'lip_vertex_mm'):.3f}"
            )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def table2_markdown(baseline: list[dict], gdpnet: list[dict]) -> str:
    """Per subject (and per noise): mean / lip vertex error of VOCA (a) and GDPnet (f), as S00 and
    under the best style."""
    lines = [
        "| split | subject | noise | VOCA (a) as S00: mean / lip | GDPnet (f) as S00: mean / lip | VOCA (a) best style: mean / lip | GDPnet (f) best style: mean / lip |",
        "|---|---|---|---|---|---|---|",
    ]
    for a, f in zip(baseline, gdpnet):
        assert (a["split"], a["subject"], a["noise"]) == (f["split"], f["subject"], f["noise"])
        cells = [a["split"], a["subject"], a["noise"]]
        for key in ("", "best_"):
            for r in (a, f):
                cells.append(f"{r[key + 'mean_vertex_mm']:.3f} / {r[key + 'lip_vertex_mm']:.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def front_end_name(text: str) -> str:
    """A front-end `gdp features` computes."""
    if text in (*WHISPER_MODELS, "mfcc"):
        return text
    raise argparse.ArgumentTypeError(f"{text!r}: use {', '.join(WHISPER_MODELS)} or mfcc")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True, help="folder for the variants' models and reports")
    ap.add_argument("--config", type=Path, default=Path(__file__).resolve().parents[1] / "configs/default.toml")
    ap.add_argument("--variants", default="a,b,c,d,e,f")
    ap.add_argument("--mgcn", type=Path, help="trained MGCN (gdp_train.mgcn) for the constrained variants e, f")
    ap.add_argument("--region", default="mouth", choices=["mouth", "face"], help="vertices of an ICT corpus")
    ap.add_argument("--epochs", type=int, help="override [train] epochs")
    ap.add_argument("--threads", type=int, help="override [train] threads (1 per job when two jobs share 2 cores)")
    ap.add_argument(
        "--front-end", type=front_end_name, help="override [data] front_end: whisper-tiny.en, whisper-base or mfcc"
    )
    ap.add_argument(
        "--window-future-frames",
        type=int,
        help="animation frames GdpNet's window reads ahead (sets [model] window_future_frames; default W/2 - 1)",
    )
    ap.add_argument(
        "--encoder-window",
        type=lambda t: [float(x) for x in t.split(",")],
        help="window_s,overlap_s of the Whisper encoder in training (sets [data] encoder_window)",
    )
    ap.add_argument(
        "--real-speech", type=Path, help="real-speech corpus (gdp_train.corpus.real_speech) to score the variants on"
    )
    ap.add_argument("--noise", default="", help="comma-separated gdp --noise specs for Table 2's noise rows")
    args = ap.parse_args()
    base = tomllib.loads(args.config.read_text())
    if args.epochs is not None:
        base["train"]["epochs"] = args.epochs
    if args.threads is not None:
        base["train"]["threads"] = args.threads
    if args.front_end is not None:
        base["data"]["front_end"] = args.front_end
    if args.encoder_window is not None:
        base["data"]["encoder_window"] = args.encoder_window
    if args.window_future_frames is not None:
        base["model"]["window_future_frames"] = args.window_future_frames
    args.out.mkdir(parents=True, exist_ok=True)
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        raise SystemExit(f"unknown variant(s) {unknown}: choose from {', '.join(VARIANTS)}")
    reports = {v: run_variant(args.corpus, base, v, args.out, args.mgcn, args.region) for v in variants}
    print("\nTable 1\n\n" + table1_markdown(reports))
    if BASELINE in reports and GDPNET in reports:
        noises = [n for n in args.noise.split(",") if n]
        a, f = (
            reports[v]["rows"] + noise_rows(args.corpus, args.out, v, noises, args.region) for v in (BASELINE, GDPNET)
        )
        print("\nTable 2\n\n" + table2_markdown(a, f))
    if args.real_speech:
        rows = real_speech_rows(reports, args.out, args.real_speech)
        print("\nReal speech\n\n" + real_speech_markdown(rows, base["data"]["front_end"]))


if __name__ == "__main__":
    main()
